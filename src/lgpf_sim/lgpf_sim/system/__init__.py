"""The whole graph: its one description (graph.GraphPlan, used by lgpf-up and every launch file) and
lgpf-up (bringup), which starts it on a machine without the ROS CLI."""
