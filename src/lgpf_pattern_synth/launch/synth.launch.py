"""Starts synth_node with config/swarm.yaml and config/synth.yaml; `backend:=openai robots:=30 ...`
override single values (an empty argument leaves the files' value).

    ros2 launch lgpf_pattern_synth synth.launch.py backend:=openai base_url:=http://127.0.0.1:8080/v1
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# launch argument -> how to read it
OVERRIDES = {"backend": str, "base_url": str, "model": str, "llm_mode": str, "robots": int, "half_width": float,
             "radius": float, "completion_threshold": float, "hold_time": float}


def _synth_node(context):
    overrides = {"use_sim_time": LaunchConfiguration("use_sim_time").perform(context).lower() == "true"}
    for name, kind in OVERRIDES.items():
        value = LaunchConfiguration(name).perform(context)
        if value != "":
            try:
                overrides[name] = kind(value)
            except ValueError:
                raise RuntimeError(f"launch argument {name}:={value!r} is not a {kind.__name__}") from None
    config_dir = LaunchConfiguration("config_dir").perform(context)
    files = [os.path.join(config_dir, f) for f in ("swarm.yaml", "synth.yaml")]
    ns = LaunchConfiguration("namespace").perform(context).strip("/")
    return [Node(package="lgpf_pattern_synth", executable="synth_node", output="screen", namespace="/" + ns,
                 parameters=[*files, overrides])]


def generate_launch_description():
    args = [DeclareLaunchArgument("config_dir", default_value=os.path.join(
                get_package_share_directory("lgpf_sim"), "config"), description="swarm.yaml and synth.yaml"),
            DeclareLaunchArgument("namespace", default_value="", description="the swarm namespace"),
            DeclareLaunchArgument("use_sim_time", default_value="false", description="true beside a simulator")]
    args += [DeclareLaunchArgument(name, default_value="", description=f"{name} (empty: from the files)")
             for name in OVERRIDES]
    return LaunchDescription(args + [OpaqueFunction(function=_synth_node)])
