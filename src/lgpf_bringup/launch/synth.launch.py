"""Starts synth_node with config/swarm.yaml and config/synth.yaml; `backend:=openai robots:=30 ...`
override single values, each taking what the node's parameter takes (`--show-args`); an empty argument
leaves the files' value (robots: the running swarm's).

    ros2 launch lgpf_bringup synth.launch.py backend:=openai base_url:=http://127.0.0.1:8080/v1
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_pattern_synth.synth_node import parameter_table
from lgpf_ros.launch_support import Arg, Boolean, Directory, Namespace, launch_description, parameter_arguments, swarm_namespace

OVERRIDES = ("backend", "base_url", "model", "llm_mode", "robots", "half_width", "radius", "completion_threshold",
             "hold_time")


ARGUMENTS = {
    "config_dir": Arg(Directory("swarm.yaml", "synth.yaml"), "the parameter files",
                      default=os.path.join(get_package_share_directory("lgpf_bringup"), "config"), empty=None),
    "namespace": Arg(Namespace(), "the swarm namespace", empty="none"),
    "use_sim_time": Arg(Boolean(), "true beside a simulator", default="false", empty=None),
    **parameter_arguments(parameter_table(), OVERRIDES),
}
ARGUMENTS["robots"] = Arg(ARGUMENTS["robots"].kind, ARGUMENTS["robots"].text, empty="the running swarm's")


def _synth_node(values):
    overrides = {"use_sim_time": values["use_sim_time"],
                 **{name: values[name] for name in OVERRIDES if values[name] is not None}}
    # K is the running swarm's (the bridge or sim node reports it) unless robots:= says otherwise, so
    # a synth node beside a bridge for 6 robots makes 6 goals whatever swarm.yaml says
    overrides.setdefault("robots", 0)
    config_dir = values["config_dir"]
    files = [os.path.join(config_dir, f) for f in ("swarm.yaml", "synth.yaml")] if config_dir else []
    ns, remaps = swarm_namespace(values["namespace"])
    return [Node(package="lgpf_pattern_synth", executable="synth_node", output="screen", namespace=ns or "/",
                 parameters=[*files, overrides], remappings=remaps)]


def generate_launch_description():
    return launch_description(ARGUMENTS, _synth_node)
