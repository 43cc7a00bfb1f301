"""One robot's own host (docs/DEPLOYMENT.md): its policy node and its one-robot bridge (its poses from the
base's pose relay: poses_from:=tracker reads every robot_<j>/pose instead), in /robot_<i>, on the host's
wall clock, as lgpf_bringup.deployment.robot_host_nodes describes them. The base host runs
base.launch.py; nothing central drives this robot.

    ros2 launch lgpf_bringup robot.launch.py robot_id:=3 robots:=10 mode:=cmd_vel base_address:=10.0.0.1
    ros2 launch lgpf_bringup robot.launch.py robot_id:=3 mode:=cmd_vel wheel_base:=0.16 max_wheel_speed:=0.22

Every bridge parameter (lgpf_robot_bridge.parameters) is an argument of the same name for this robot's
bridge, and checkpoint / action / seed are its policy's (`--show-args` lists them with what each takes);
an empty argument leaves the parameter files' value. The world's parameters (half_width, radius, k_nearest,
observation, sensing_radius) go to both nodes, and a checkpoint brings its own observation to both.

Discovery (lgpf_bringup.deployment.discovery_mode): where DDS leaves this host (ROS_AUTOMATIC_DISCOVERY_RANGE
SUBNET, Jazzy's default) both nodes are clients of the base's discovery server, at base_address (or at
ROS_DISCOVERY_SERVER where that is set); with neither the launch is refused, saying so. discovery:=simple
for multicast discovery (the base's discovery:=simple too).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import LogInfo, SetEnvironmentVariable, UnsetEnvironmentVariable
from launch_ros.actions import Node

from lgpf_policy.policy_node import action_table
from lgpf_robot_bridge.parameters import parameter_table
from lgpf_ros.launch_support import (ASSIST, Arg, Checked, Choice, Directory, Integer, Kind, LaunchArgumentError,
                                     Namespace, assist_parameters, launch_description, parameter_arguments,
                                     swarm_namespace)
from lgpf_bringup.deployment import (DISCOVERY_MODES, client_environment, discovery_mode, robot_host_nodes,
                                     server_locator)
from lgpf_bringup.options import BRIDGE_MODES, checkpoint_world
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE, read_parameters

BRIDGE = parameter_table()
WORLD = ('half_width', 'radius', 'k_nearest', 'observation', 'sensing_radius')   # the swarm's world: both nodes
POLICY = action_table()                      # action, seed
HANDLED = ('robots', 'robot_id', 'mode', 'assist')


class Address(Kind):
    """The base's discovery server: an IPv4 address or a host name, with an optional :port."""

    accepts = 'address[:port]'

    def parse(self, text):
        return server_locator(text)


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
    'discovery': Arg(Choice(*DISCOVERY_MODES), "server: both nodes are clients of the base's discovery server; "
                     'simple: multicast discovery (the base too)',
                     empty='server, simple where ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST or OFF'),
    'base_address': Arg(Address(), "the base host's address, where its discovery server listens (port 11811 if none)",
                        empty='ROS_DISCOVERY_SERVER of the environment; with neither, discovery:=server is refused'),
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
    return discovery(given.get('discovery'), given.get('base_address')) + [Node(package=n.package, executable=n.executable, output='screen', namespace=f'{ns}/{n.namespace}',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def discovery(requested, base_address):
    """Both nodes clients of the base's discovery server (discovery: server), or simple discovery."""
    mode = requested or ('server' if base_address else discovery_mode(None))   # an address given: its client
    if mode == 'simple':
        return [UnsetEnvironmentVariable('ROS_DISCOVERY_SERVER'),
                LogInfo(msg='discovery: simple (multicast)' + (f'; base_address:={base_address} unused' if base_address
                                                               else ''))]
    locator = base_address or os.environ.get('ROS_DISCOVERY_SERVER', '').strip()
    if not locator:
        raise LaunchArgumentError(
            "robot.launch.py: discovery:=server (the default where DDS leaves this host) needs the base's discovery "
            "server: base_address:=<the base host's address> (or ROS_DISCOVERY_SERVER set); without it this robot "
            "would discover no one. discovery:=simple for multicast discovery, with the base's discovery:=simple")
    return [*(SetEnvironmentVariable(name, value) for name, value in client_environment(locator).items()),
            LogInfo(msg=f"discovery: client of the base's discovery server at {locator}. The ros2 CLI sees the whole "
                        f"graph as a super client: export ROS_DISCOVERY_SERVER={locator} ROS_SUPER_CLIENT=true, then "
                        f"ros2 daemon stop")]


def generate_launch_description():
    return launch_description(ARGUMENTS, robot)
