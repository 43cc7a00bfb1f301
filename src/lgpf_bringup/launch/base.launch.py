"""The base host of a deployed swarm (docs/DEPLOYMENT.md): the synth node, the formation node
(/lgpf/completion from the tracked poses), the pose relay (each robot's robot_<i>/neighbours, what its
bridge reads) and, with simulate:=true, the sim node standing in for the
robots and the tracking system, as lgpf_bringup.deployment.base_host_nodes describes them. Each robot's host
runs robot.launch.py. Each argument says what it takes (`--show-args`).

    ros2 launch lgpf_bringup base.launch.py robots:=10 simulate:=true mode:=cmd_vel
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a circle'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_ros.launch_support import (Arg, Boolean, Choice, Directory, Integer, LaunchArgumentError, Namespace, Number,
                                     launch_description, swarm_namespace)
from lgpf_bringup.deployment import base_host_nodes
from lgpf_bringup.options import BRIDGE_MODES
from lgpf_ros.parameter_files import SWARM_FILE, read_parameters

ARGUMENTS = {
    'robots': Arg(Integer(1), 'K robots of the swarm', empty='config_dir/swarm.yaml'),
    'simulate': Arg(Boolean(), 'true: a sim node stands in for the robots and the tracker; false: real robots',
                    default='false', empty=None),
    'mode': Arg(Choice(*BRIDGE_MODES), 'what the robots take from their bridges', default='target_position',
                empty=None),
    'loss_timeout': Arg(Number(0.0, unit='s'), 'silence after which the synth node re-plans without a robot '
                                               '(0 = never)', empty='synth.yaml'),
    'namespace': Arg(Namespace(), 'the swarm namespace', empty='none'),
    'config_dir': Arg(Directory(SWARM_FILE), 'directory of swarm.yaml, synth.yaml, sim.yaml and bridge.yaml',
                      default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'), empty=None),
}


def base(arg):
    robots = arg['robots'] or int(read_parameters(os.path.join(arg['config_dir'], SWARM_FILE)).get('robots', 10))
    synth = {'loss_timeout': arg['loss_timeout']} if arg['loss_timeout'] is not None else None
    try:
        nodes = base_host_nodes(robots, arg['config_dir'], arg['mode'], arg['simulate'], synth)
    except ValueError as error:
        raise LaunchArgumentError(f'base.launch.py: {error}') from None
    ns, _ = swarm_namespace(arg['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen', namespace=ns or '/',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def generate_launch_description():
    return launch_description(ARGUMENTS, base)
