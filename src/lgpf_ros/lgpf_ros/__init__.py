"""The ROS plumbing every LGPF node shares: parameters declared from one table (node_params) and the
node life cycle (node_runner). No world model, no other lgpf package."""
