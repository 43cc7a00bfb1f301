"""The base host of a deployed swarm (docs/DEPLOYMENT.md): the synth node, the formation node
(/lgpf/completion from the tracked poses) and, with simulate:=true, the sim node standing in for the
robots and the tracking system, as lgpf_sim.system.deployment.base_host_nodes describes them. Each robot's host
runs robot.launch.py.

    ros2 launch lgpf_sim base.launch.py robots:=10 simulate:=true mode:=cmd_vel
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a circle'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from lgpf_ros.launch_support import swarm_namespace
from lgpf_sim.system.deployment import base_host_nodes
from lgpf_sim.system.graph import SWARM_FILE, read_parameters

ARGUMENTS = {   # name -> (default, description); '' leaves the parameter files' value
    'robots': ('', 'K robots of the swarm (default: config_dir/swarm.yaml)'),
    'simulate': ('false', 'true: a sim node stands in for the robots and the tracker; false: real robots'),
    'mode': ('target_position', 'what the robots take from their bridges: target_position | cmd_vel'),
    'loss_timeout': ('', 's of silence after which the synth node re-plans without a robot (default: synth.yaml)'),
    'namespace': ('', 'the swarm namespace'),
    'config_dir': (os.path.join(get_package_share_directory('lgpf_sim'), 'config'),
                   'directory of swarm.yaml, synth.yaml, sim.yaml and bridge.yaml'),
}


def base(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    try:
        if arg['simulate'].lower() not in ('true', 'false'):
            raise ValueError(f"simulate:={arg['simulate']!r} must be true or false")
        robots = int(arg['robots'] or read_parameters(os.path.join(arg['config_dir'], SWARM_FILE)).get('robots', 10))
        synth = {'loss_timeout': float(arg['loss_timeout'])} if arg['loss_timeout'] else None
        nodes = base_host_nodes(robots, arg['config_dir'], arg['mode'], arg['simulate'].lower() == 'true', synth)
    except ValueError as error:
        raise RuntimeError(f'base.launch.py: {error}') from None
    ns, _ = swarm_namespace(arg['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen', namespace=ns or '/',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def generate_launch_description():
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=base)])
