"""The sim node (rclpy) and SimWorld, the ROS-free simulated swarm it steps."""
