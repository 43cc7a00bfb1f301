"""Starts synth_node with config/synth.yaml; `backend:=openai robots:=30 ...` override single values."""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# launch argument -> how to read it; an empty argument leaves the parameter file's value.
OVERRIDES = {"backend": str, "base_url": str, "model": str, "robots": int, "half_width": float,
             "radius": float, "completion_threshold": float, "hold_time": float}


def _default_params_file():
    installed = os.path.join(get_package_share_directory("lgpf_pattern_synth"), "config", "synth.yaml")
    if os.path.exists(installed):
        return installed
    # A source checkout: the workspace's config/ folder.
    here = os.path.dirname(os.path.realpath(__file__))
    return os.path.normpath(os.path.join(here, "..", "..", "..", "config", "synth.yaml"))


def _synth_node(context):
    overrides = {}
    for name, kind in OVERRIDES.items():
        value = LaunchConfiguration(name).perform(context)
        if value != "":
            overrides[name] = kind(value)
    params_file = LaunchConfiguration("params_file").perform(context)
    return [Node(package="lgpf_pattern_synth", executable="synth_node", name="synth_node",
                 output="screen", parameters=[params_file, overrides])]


def generate_launch_description():
    args = [DeclareLaunchArgument("params_file", default_value=_default_params_file(),
                                  description="ros__parameters file for synth_node")]
    args += [DeclareLaunchArgument(name, default_value="", description=f"{name} (empty: from params_file)")
             for name in OVERRIDES]
    return LaunchDescription(args + [OpaqueFunction(function=_synth_node)])
