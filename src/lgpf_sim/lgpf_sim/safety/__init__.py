"""The safety layer both back ends run (the sim node and the robot bridge): the collision shield, the
finishing assist, and the one pipeline that composes them (ROS-free)."""
