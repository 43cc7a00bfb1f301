"""The whole simulated LGPF graph on a ROS 2 host: synth node, sim node, policy nodes, and (with
dynamics:=diff_drive) the robot bridge. The same executables and parameter files as `lgpf-up`.

    ros2 launch lgpf_sim sim.launch.py robots:=20
    ros2 launch lgpf_sim sim.launch.py robots:=10 dynamics:=diff_drive processes:=per-robot rate_factor:=2.0
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a heart'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PARAMETER_FILES = ('swarm.yaml', 'synth.yaml', 'sim.yaml', 'policy.yaml', 'bridge.yaml')


def parameter_files(config_dir):
    return [os.path.join(config_dir, f) for f in PARAMETER_FILES if os.path.isfile(os.path.join(config_dir, f))]


def graph(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    robots = int(arg('robots'))
    dynamics, processes = arg('dynamics'), arg('processes')
    if dynamics not in ('holonomic', 'diff_drive'):
        raise RuntimeError(f"dynamics must be holonomic or diff_drive, got {dynamics!r}")
    if processes not in ('container', 'per-robot'):
        raise RuntimeError(f"processes must be container or per-robot, got {processes!r}")
    files = parameter_files(arg('config_dir'))
    everyone = {'robots': robots}
    if arg('checkpoint'):
        everyone['checkpoint'] = arg('checkpoint')
    sim_time = {'use_sim_time': True}    # the sim node publishes /clock
    nodes = [
        Node(package='lgpf_pattern_synth', executable='synth_node', name='synth_node', output='screen',
             parameters=[*files, everyone, sim_time]),
        Node(package='lgpf_sim', executable='sim_node', name='sim_node', output='screen',
             parameters=[*files, everyone, {'dynamics': dynamics, 'rate_factor': float(arg('rate_factor'))}]),
    ]
    if processes == 'container':
        nodes.append(Node(package='lgpf_policy', executable='policy_container', name='policy_container',
                          output='screen', parameters=[*files, everyone]))
    else:
        nodes += [Node(package='lgpf_policy', executable='policy_node', name=f'policy_{i}', output='screen',
                       parameters=[*files, everyone, {'robot_id': i}]) for i in range(robots)]
    if dynamics == 'diff_drive':
        nodes.append(Node(package='lgpf_robot_bridge', executable='bridge_node', name='bridge_node',
                          output='screen', parameters=[*files, everyone, sim_time]))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('robots', default_value='10', description='K robots'),
        DeclareLaunchArgument('dynamics', default_value='holonomic', description='holonomic | diff_drive'),
        DeclareLaunchArgument('processes', default_value='container',
                              description='container (K policy nodes in one process) | per-robot'),
        DeclareLaunchArgument('rate_factor', default_value='1.0', description='simulated s per wall s'),
        DeclareLaunchArgument('checkpoint', default_value='', description='actor checkpoint name or .npz'),
        DeclareLaunchArgument('config_dir', default_value=os.path.join(get_package_share_directory('lgpf_sim'), 'config'),
                              description='directory of swarm.yaml, sim.yaml, ...'),
        OpaqueFunction(function=graph),
    ])
