"""K policy nodes on a ROS 2 host: one process per robot (the deployment default) or one container.

    ros2 launch lgpf_policy policies.launch.py robots:=10
    ros2 launch lgpf_policy policies.launch.py robots:=10 processes:=container checkpoint:=/path/actor.npz
Use with the sim node (lgpf_sim sim.launch.py) or with the bridge on real robots (lgpf_robot_bridge bridge.launch.py).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def policies(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    robots = int(arg('robots'))
    config_dir = arg('config_dir')
    files = [os.path.join(config_dir, f) for f in ('swarm.yaml', 'policy.yaml')]
    everyone = {'robots': robots, 'use_sim_time': arg('use_sim_time').lower() == 'true'}
    if arg('checkpoint'):
        everyone['checkpoint'] = arg('checkpoint')
    if arg('processes') == 'container':
        return [Node(package='lgpf_policy', executable='policy_container', name='policy_container',
                     output='screen', parameters=[*files, everyone])]
    if arg('processes') != 'per-robot':
        raise RuntimeError(f"processes must be per-robot or container, got {arg('processes')!r}")
    return [Node(package='lgpf_policy', executable='policy_node', name=f'policy_{i}', output='screen',
                 parameters=[*files, everyone, {'robot_id': i}]) for i in range(robots)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('robots', default_value='10'),
        DeclareLaunchArgument('processes', default_value='per-robot', description='per-robot | container'),
        DeclareLaunchArgument('checkpoint', default_value=''),
        DeclareLaunchArgument('use_sim_time', default_value='false'),
        DeclareLaunchArgument('config_dir', default_value=os.path.join(get_package_share_directory('lgpf_sim'), 'config')),
        OpaqueFunction(function=policies),
    ])
