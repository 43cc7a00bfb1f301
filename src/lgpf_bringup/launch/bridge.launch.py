"""The robot bridge for real position-controlled (or cmd_vel) differential-drive robots, tracked by a
motion-capture system publishing robot_<i>/pose. Start the policies and the synth node beside it:

    ros2 launch lgpf_bringup bridge.launch.py robots:=10 mode:=target_position
    ros2 launch lgpf_bringup policies.launch.py robots:=10
    ros2 launch lgpf_bringup synth.launch.py

Every bridge parameter (lgpf_robot_bridge.parameters) is an argument of the same name, taking what the
parameter takes (`ros2 launch lgpf_bringup bridge.launch.py --show-args`); an empty one leaves the
parameter files' value. `assist` takes true, false or a patience in s; `checkpoint` names the actor the
policies run, so the bridge computes the observation it reads.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_robot_bridge.core import MODES
from lgpf_robot_bridge.parameters import parameter_table
from lgpf_bringup.options import checkpoint_world
from lgpf_ros.launch_support import (ASSIST, Arg, Boolean, Checked, Choice, Directory, Integer, LaunchArgumentError,
                                     Namespace, assist_parameters, launch_description, parameter_arguments,
                                     swarm_namespace)
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE

PARAMETERS = parameter_table()
HANDLED = ('robots', 'mode', 'assist')   # their own arguments below
ARGUMENTS = {
    'robots': Arg(Integer(1), 'K robots', empty='swarm.yaml'),
    'mode': Arg(Choice(*MODES), 'what the robots take from the bridge', empty='bridge.yaml'),
    'assist': ASSIST,
    'checkpoint': Arg(Checked('a shipped checkpoint name or an .npz path', checkpoint_world),
                      'the actor the policies run: the bridge computes the observation it reads',
                      empty="the parameter files' observation"),
    **parameter_arguments(PARAMETERS, [n for n in PARAMETERS if n not in HANDLED]),
    'use_sim_time': Arg(Boolean(), 'true when a simulator publishes the clock', default='false', empty=None),
    'namespace': Arg(Namespace(), 'the swarm namespace (robots at /<namespace>/robot_<i>)', empty='none'),
    'config_dir': Arg(Directory(SWARM_FILE, NODE_FILES['bridge_node']), 'the parameter files',
                      default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'), empty=None),
}


def bridge_parameters(values: dict) -> dict:
    """The bridge node's parameter overrides from the parsed arguments (the checkpoint's observation
    unless observation:= says otherwise, which must then agree with it)."""
    out = {'use_sim_time': values['use_sim_time'], **assist_parameters(values['assist'])}
    out.update({name: values[name] for name in PARAMETERS if name in values and values[name] is not None
                and name != 'assist'})
    for name, value in checkpoint_world(values['checkpoint']).items():
        if name in out and out[name] != value:
            raise LaunchArgumentError(f"launch argument {name}:={out[name]!r} disagrees with checkpoint:="
                                      f"{values['checkpoint']!r}, whose actor reads {name} {value!r}")
        out[name] = value
    return out


def bridge(values):
    files = [os.path.join(values['config_dir'], f) for f in (SWARM_FILE, NODE_FILES['bridge_node'])]
    ns, remaps = swarm_namespace(values['namespace'])
    return [Node(package='lgpf_robot_bridge', executable='bridge_node', output='screen',
                 namespace=ns or '/', parameters=[*files, bridge_parameters(values)], remappings=remaps)]


def generate_launch_description():
    return launch_description(ARGUMENTS, bridge)
