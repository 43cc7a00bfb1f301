"""The robot bridge for real position-controlled (or cmd_vel) differential-drive robots, tracked by a
motion-capture system publishing robot_<i>/pose. Start the policies and the synth node beside it:

    ros2 launch lgpf_robot_bridge bridge.launch.py robots:=10 mode:=target_position
    ros2 launch lgpf_policy policies.launch.py robots:=10
    ros2 launch lgpf_pattern_synth synth.launch.py
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from lgpf_ros.launch_support import swarm_namespace
from lgpf_sim.system.graph import NODE_FILES, SWARM_FILE

ARGUMENTS = {   # name -> (default, description); '' leaves the parameter files' value
    'robots': ('', 'K robots (default: swarm.yaml)'),
    'mode': ('', 'target_position | cmd_vel (default: bridge.yaml)'),
    'shield': ('', 'true | false: filter each offset through the collision shield (default: bridge.yaml)'),
    'assist': ('', 'finishing assist patience in s (default: bridge.yaml)'),
    'use_sim_time': ('false', 'true when a simulator publishes the clock'),
    'namespace': ('', 'the swarm namespace (robots at /<namespace>/robot_<i>)'),
    'config_dir': (os.path.join(get_package_share_directory('lgpf_sim'), 'config'), 'swarm.yaml and bridge.yaml'),
}
KINDS = {'robots': int, 'assist': float}


def bridge(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    values = {'use_sim_time': arg['use_sim_time'].lower() == 'true'}
    for name in ('robots', 'mode', 'shield', 'assist'):
        text = arg[name]
        if text == '':
            continue
        if name == 'shield':
            if text.lower() not in ('true', 'false'):
                raise RuntimeError(f'launch argument shield:={text!r} must be true or false')
            values['shield'] = text.lower() == 'true'
            continue
        try:
            values[name] = KINDS.get(name, str)(text)
        except ValueError:
            raise RuntimeError(f'launch argument {name}:={text!r} is not a {KINDS[name].__name__}') from None
    if 'assist' in values:
        values['assist_patience'], values['assist'] = values['assist'], True
    files = [os.path.join(arg['config_dir'], f) for f in (SWARM_FILE, NODE_FILES['bridge_node'])]
    ns, remaps = swarm_namespace(arg['namespace'])
    return [Node(package='lgpf_robot_bridge', executable='bridge_node', output='screen',
                 namespace=ns or '/', parameters=[*files, values], remappings=remaps)]


def generate_launch_description():
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=bridge)])
