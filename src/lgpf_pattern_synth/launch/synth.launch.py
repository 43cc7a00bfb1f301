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

from lgpf_ros.launch_support import swarm_namespace

# launch argument -> how to read it
OVERRIDES = {"backend": str, "base_url": str, "model": str, "llm_mode": str, "robots": int, "half_width": float,
             "radius": float, "completion_threshold": float, "hold_time": float}


def _default_config_dir():
    """The swarm's parameter files, installed with lgpf_sim ('' where it is not installed: node defaults)."""
    try:
        return os.path.join(get_package_share_directory("lgpf_sim"), "config")
    except Exception:  # PackageNotFoundError: only this package is built
        return ""


def _synth_node(context):
    overrides = {"use_sim_time": LaunchConfiguration("use_sim_time").perform(context).lower() == "true"}
    for name, kind in OVERRIDES.items():
        value = LaunchConfiguration(name).perform(context)
        if value != "":
            try:
                overrides[name] = kind(value)
            except ValueError:
                raise RuntimeError(f"launch argument {name}:={value!r} is not a {kind.__name__}") from None
    # K is the running swarm's (the bridge or sim node reports it) unless robots:= says otherwise, so
    # a synth node beside a bridge for 6 robots makes 6 goals whatever swarm.yaml says
    overrides.setdefault("robots", 0)
    config_dir = LaunchConfiguration("config_dir").perform(context)
    files = [os.path.join(config_dir, f) for f in ("swarm.yaml", "synth.yaml")] if config_dir else []
    missing = [f for f in files if not os.path.isfile(f)]
    if missing:
        raise RuntimeError(f"config_dir:={config_dir}: no {', '.join(map(os.path.basename, missing))} there")
    ns, remaps = swarm_namespace(LaunchConfiguration("namespace").perform(context))
    return [Node(package="lgpf_pattern_synth", executable="synth_node", output="screen", namespace=ns or "/",
                 parameters=[*files, overrides], remappings=remaps)]


def generate_launch_description():
    args = [DeclareLaunchArgument("config_dir", default_value=_default_config_dir(),
                                  description="swarm.yaml and synth.yaml ('' = the node's defaults)"),
            DeclareLaunchArgument("namespace", default_value="", description="the swarm namespace"),
            DeclareLaunchArgument("use_sim_time", default_value="false", description="true beside a simulator")]
    args += [DeclareLaunchArgument(name, default_value="", description=f"{name} (empty: from the files; "
                                   f"robots: the running swarm's)") for name in OVERRIDES]
    return LaunchDescription(args + [OpaqueFunction(function=_synth_node)])
