"""One robot's own host (docs/DEPLOYMENT.md): its policy node and its one-robot bridge (its poses from the
base's pose relay: poses_from:=tracker reads every robot_<j>/pose instead), in /robot_<i>, on the host's
wall clock, as lgpf_bringup.deployment.robot_host_nodes describes them. The base host runs
base.launch.py; nothing central drives this robot.

    ros2 launch lgpf_bringup robot.launch.py robot_id:=3 robots:=10 mode:=cmd_vel
    ros2 launch lgpf_bringup robot.launch.py robot_id:=3 mode:=cmd_vel wheel_base:=0.16 max_wheel_speed:=0.22

Every bridge parameter (lgpf_robot_bridge.parameters) is an argument of the same name for this robot's
bridge, and checkpoint / action / seed are its policy's (`--show-args` lists them with what each takes);
an empty argument leaves the parameter files' value. The world's parameters (half_width, radius, k_nearest,
observation, sensing_radius) go to both nodes, and a checkpoint brings its own observation to both.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_policy.policy_node import action_table
from lgpf_robot_bridge.parameters import parameter_table
from lgpf_ros.launch_support import (ASSIST, Arg, Checked, Choice, Directory, Integer, LaunchArgumentError, Namespace,
                                     assist_parameters, launch_description, parameter_arguments, swarm_namespace)
from lgpf_bringup.deployment import robot_host_nodes
from lgpf_bringup.options import BRIDGE_MODES, checkpoint_world
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE, read_parameters

BRIDGE = parameter_table()
WORLD = ('half_width', 'radius', 'k_nearest', 'observation', 'sensing_radius')   # the swarm's world: both nodes
POLICY = action_table()                      # action, seed
HANDLED = ('robots', 'robot_id', 'mode', 'assist')
ARGUMENTS = {
    'robot_id': Arg(Integer(0), 'this robot: robot_<robot_id>', empty=None),
    'robots': Arg(Integer(1), 'K robots of the swarm', empty='config_dir/swarm.yaml'),
    'mode': Arg(Choice(*BRIDGE_MODES), 'the bridge sends target_position or cmd_vel to the robot',
                default='target_position', empty=None),
    'checkpoint': Arg(Checked('a shipped checkpoint name or an .npz path', checkpoint_world),
                      "the actor this robot's policy runs (its observation goes to both nodes)",
                      empty='policy.yaml'),
    **parameter_arguments(POLICY, POLICY),
    'assist': ASSIST,
    **parameter_arguments(BRIDGE, [n for n in BRIDGE if n not in HANDLED]),
    'namespace': Arg(Namespace(), 'the swarm namespace (this robot at /<namespace>/robot_<i>)', empty='none'),
    'config_dir': Arg(Directory(SWARM_FILE, NODE_FILES['policy_node'], NODE_FILES['bridge_node']),
                      'the parameter files', default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'),
                      empty=None),
}


def robot(values):
    given = {name: value for name, value in values.items() if value is not None}
    world = {name: given[name] for name in WORLD if name in given}
    for name, value in checkpoint_world(given.get('checkpoint')).items():
        if name in world and world[name] != value:
            raise LaunchArgumentError(f"launch argument {name}:={world[name]!r} disagrees with checkpoint:="
                                      f"{given['checkpoint']!r}, whose actor reads {name} {value!r}")
        world[name] = value
    policy = {**world, **{name: given[name] for name in ('checkpoint', *POLICY) if name in given}}
    bridge = {**world, **assist_parameters(given.get('assist')),
              **{name: given[name] for name in BRIDGE if name in given and name not in (*HANDLED, *WORLD)}}
    config_dir = values['config_dir']
    robots = given.get('robots') or int(read_parameters(os.path.join(config_dir, SWARM_FILE)).get('robots', 10))
    try:
        nodes = robot_host_nodes(values['robot_id'], robots, config_dir, values['mode'], policy=policy, bridge=bridge)
    except ValueError as error:
        raise LaunchArgumentError(f'robot.launch.py: {error}') from None
    ns, _ = swarm_namespace(values['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen', namespace=f'{ns}/{n.namespace}',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def generate_launch_description():
    return launch_description(ARGUMENTS, robot)
