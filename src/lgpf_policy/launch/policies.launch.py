"""K policy nodes on a ROS 2 host (/robot_<i>/policy): one process per robot (the deployment default)
or one container process.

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

from lgpf_ros.launch_support import swarm_namespace
from lgpf_sim.system.graph import NODE_FILES, SWARM_FILE, read_parameters

ARGUMENTS = {   # name -> (default, description); '' leaves the parameter files' value
    'robots': ('', 'K robots (default: swarm.yaml)'),
    'processes': ('per-robot', 'per-robot | container'),
    'checkpoint': ('', 'actor checkpoint name or .npz (default: policy.yaml)'),
    'action': ('', 'sampled | deterministic (default: policy.yaml)'),
    'seed': ('', 'sampled: robot i draws from seed + i (default: policy.yaml)'),
    'use_sim_time': ('false', 'true when a simulator publishes the clock'),
    'namespace': ('', 'the swarm namespace (policies at /<namespace>/robot_<i>/policy)'),
    'config_dir': (os.path.join(get_package_share_directory('lgpf_sim'), 'config'), 'swarm.yaml and policy.yaml'),
}


def policies(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    files = [os.path.join(arg['config_dir'], f) for f in (SWARM_FILE, NODE_FILES['policy_node'])]
    try:
        robots = int(arg['robots'] or read_parameters(files[0])['robots'])
        values = {'robots': robots, 'use_sim_time': arg['use_sim_time'].lower() == 'true'}
        if arg['seed']:
            values['seed'] = int(arg['seed'])
    except (ValueError, KeyError, OSError) as error:
        raise RuntimeError(f'robots:={arg["robots"]!r} seed:={arg["seed"]!r}: {error}') from None
    for name in ('checkpoint', 'action'):
        if arg[name]:
            values[name] = arg[name]
    if robots < 1:
        raise RuntimeError(f'robots:={robots} must be >= 1')
    ns, remaps = swarm_namespace(arg['namespace'])
    if arg['processes'] == 'container':
        return [Node(package='lgpf_policy', executable='policy_container', output='screen', namespace=ns or '/',
                     parameters=[*files, values], remappings=remaps)]
    if arg['processes'] != 'per-robot':
        raise RuntimeError(f"processes must be per-robot or container, got {arg['processes']!r}")
    return [Node(package='lgpf_policy', executable='policy_node', output='screen', namespace=f'{ns}/robot_{i}',
                 parameters=[*files, values, {'robot_id': i}], remappings=remaps) for i in range(robots)]


def generate_launch_description():
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=policies)])
