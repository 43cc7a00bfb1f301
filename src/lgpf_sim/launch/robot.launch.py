"""One robot's own host (docs/DEPLOYMENT.md): its policy node and its one-robot bridge, in /robot_<i>, on
the host's wall clock, as lgpf_sim.system.deployment.robot_host_nodes describes them. The base host runs
base.launch.py; nothing central drives this robot.

    ros2 launch lgpf_sim robot.launch.py robot_id:=3 robots:=10 mode:=cmd_vel
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from lgpf_ros.launch_support import swarm_namespace
from lgpf_sim.system.deployment import robot_host_nodes
from lgpf_sim.system.graph import SWARM_FILE, read_parameters

ARGUMENTS = {   # name -> (default, description); '' leaves the parameter files' value
    'robot_id': ('', 'this robot: robot_<robot_id> (required)'),
    'robots': ('', 'K robots of the swarm (default: config_dir/swarm.yaml)'),
    'mode': ('target_position', 'the bridge sends target_position | cmd_vel to the robot'),
    'checkpoint': ('', 'actor checkpoint name or .npz (default: policy.yaml)'),
    'namespace': ('', 'the swarm namespace (this robot at /<namespace>/robot_<i>)'),
    'config_dir': (os.path.join(get_package_share_directory('lgpf_sim'), 'config'),
                   'directory of swarm.yaml, policy.yaml and bridge.yaml'),
}


def robot(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    try:
        if arg['robot_id'] == '':
            raise ValueError('robot_id:=<i> is required (this host drives robot_<i>)')
        robots = int(arg['robots'] or read_parameters(os.path.join(arg['config_dir'], SWARM_FILE)).get('robots', 10))
        nodes = robot_host_nodes(int(arg['robot_id']), robots, arg['config_dir'], arg['mode'],
                                 policy={'checkpoint': arg['checkpoint']} if arg['checkpoint'] else None)
    except ValueError as error:
        raise RuntimeError(f'robot.launch.py: {error}') from None
    ns, _ = swarm_namespace(arg['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen', namespace=f'{ns}/{n.namespace}',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def generate_launch_description():
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=robot)])
