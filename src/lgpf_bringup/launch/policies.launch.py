"""K policy nodes on a ROS 2 host (/robot_<i>/policy): one process per robot (the deployment default)
or one container process.

    ros2 launch lgpf_bringup policies.launch.py robots:=10
    ros2 launch lgpf_bringup policies.launch.py robots:=10 processes:=container checkpoint:=/path/actor.npz
Use with the sim node (lgpf_bringup sim.launch.py) or with the bridge on real robots (lgpf_bringup bridge.launch.py).
Each argument says what it takes (`--show-args`); an empty one leaves the parameter files' value.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_policy.policy_node import action_table, world_and_checkpoint_table
from lgpf_ros.launch_support import (Arg, Boolean, Checked, Choice, Directory, Integer, Namespace, launch_description,
                                     parameter_arguments, swarm_namespace)
from lgpf_bringup.options import PROCESSES, checkpoint_world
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
        return [Node(package='lgpf_policy', executable='policy_container', output='screen', namespace=ns or '/',
                     parameters=[*files, values], remappings=remaps)]
    return [Node(package='lgpf_policy', executable='policy_node', output='screen', namespace=f'{ns}/robot_{i}',
                 parameters=[*files, values, {'robot_id': i}], remappings=remaps) for i in range(robots)]


def generate_launch_description():
    return launch_description(ARGUMENTS, policies)
