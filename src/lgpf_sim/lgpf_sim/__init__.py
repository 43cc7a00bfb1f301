"""lgpf_sim in four layers, each importing only the ones before it:

- world:  the ROS-free world model shared by training, evaluation and the nodes;
- safety: the collision shield and the finishing assist, run by both back ends (sim node, robot bridge);
- node:   the sim node (rclpy) over SimWorld, its ROS-free core;
- system: the one description of the whole graph and lgpf-up, which starts it.
"""
