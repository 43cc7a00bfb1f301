"""K policy nodes on a ROS 2 host (/robot_<i>/policy): one process per robot (the deployment default)
or one container process.

    ros2 launch lgpf_bringup policies.launch.py robots:=10
    ros2 launch lgpf_bringup policies.launch.py robots:=10 processes:=container checkpoint:=/path/actor.npz
Use with the sim node (lgpf_bringup sim.launch.py) or with the bridge on real robots (lgpf_bringup bridge.launch.py).
Each argument says what it takes (`--show-args`); an empty one leaves the parameter files' value.
The container loads config/fastdds_large_swarm.xml as sim.launch.py's swarm-wide nodes do (lgpf_bringup.dds_profile:
from large_swarm_from robots on, with Fast DDS, LOCALHOST discovery and no profile of the user's).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import LogInfo
from launch_ros.actions import Node

from lgpf_bringup import dds_profile

from lgpf_policy.policy_node import action_table, world_and_checkpoint_table
from lgpf_ros.launch_support import (Arg, Boolean, Checked, Choice, Directory, Integer, Namespace, launch_description,
                                     parameter_arguments, swarm_namespace)
from lgpf_bringup.options import GRAPH_OPTIONS, PROCESSES, checkpoint_world
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE, read_parameters

POLICY = {**action_table(), **world_and_checkpoint_table()}
ARGUMENTS = {
    'robots': Arg(Integer(1), 'K robots', empty='swarm.yaml'),
    'processes': Arg(Choice(*PROCESSES), 'one process per robot or one container process', default='per-robot',
                     empty=None),
    'checkpoint': Arg(Checked('a shipped checkpoint name or an .npz path', checkpoint_world), 'the actor',
                      empty='policy.yaml'),
    **parameter_arguments(POLICY, ('action', 'seed', 'observation', 'sensing_radius')),
    'use_sim_time': Arg(Boolean(), 'true when a simulator publishes the clock', default='false', empty=None),
    'namespace': Arg(Namespace(), 'the swarm namespace (policies at /<namespace>/robot_<i>/policy)', empty='none'),
    'large_swarm_from': GRAPH_OPTIONS['large_swarm_from'],
    'config_dir': Arg(Directory(SWARM_FILE, NODE_FILES['policy_node']), 'swarm.yaml and policy.yaml',
                      default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'), empty=None),
}


def policies(arg):
    files = [os.path.join(arg['config_dir'], f) for f in (SWARM_FILE, NODE_FILES['policy_node'])]
    robots = arg['robots'] or int(read_parameters(files[0]).get('robots', 10))
    values = {'robots': robots, 'use_sim_time': arg['use_sim_time'],
              **{name: arg[name] for name in ('checkpoint', 'action', 'seed', 'observation', 'sensing_radius')
                 if arg[name] is not None}}
    ns, remaps = swarm_namespace(arg['namespace'])
    if arg['processes'] == 'container':
        dds = dds_profile.choose(robots, os.path.join(get_package_share_directory('lgpf_bringup'), 'config'),
                                 threshold=arg['large_swarm_from'])
        return [LogInfo(msg=f'lgpf_bringup policies.launch.py: {robots} robots in one container; {dds.describe()}'),
                Node(package='lgpf_policy', executable='policy_container', output='screen', namespace=ns or '/',
                     parameters=[*files, values], remappings=remaps, additional_env=dds.environment())]
    return [Node(package='lgpf_policy', executable='policy_node', output='screen', namespace=f'{ns}/robot_{i}',
                 parameters=[*files, values, {'robot_id': i}], remappings=remaps) for i in range(robots)]


def generate_launch_description():
    return launch_description(ARGUMENTS, policies)
