"""The robot bridge for real position-controlled (or cmd_vel) differential-drive robots, tracked by a
motion-capture system publishing /robot_<i>/pose. Start the policies and the synth node beside it:

    ros2 launch lgpf_robot_bridge bridge.launch.py robots:=10 mode:=target_position
    ros2 launch lgpf_policy policies.launch.py robots:=10
    ros2 run lgpf_pattern_synth synth_node --ros-args --params-file <config>/synth.yaml -p robots:=10
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def bridge(context):
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    config_dir = arg('config_dir')
    files = [os.path.join(config_dir, f) for f in ('swarm.yaml', 'bridge.yaml')]
    return [Node(package='lgpf_robot_bridge', executable='bridge_node', name='bridge_node', output='screen',
                 parameters=[*files, {'robots': int(arg('robots')), 'mode': arg('mode'),
                                      'use_sim_time': arg('use_sim_time').lower() == 'true'}])]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('robots', default_value='10'),
        DeclareLaunchArgument('mode', default_value='target_position', description='target_position | cmd_vel'),
        DeclareLaunchArgument('use_sim_time', default_value='false'),
        DeclareLaunchArgument('config_dir', default_value=os.path.join(get_package_share_directory('lgpf_sim'), 'config')),
        OpaqueFunction(function=bridge),
    ])
