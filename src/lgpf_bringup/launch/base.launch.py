"""The base host of a deployed swarm (docs/DEPLOYMENT.md): the synth node, the formation node
(/lgpf/completion from the tracked poses), the pose relay (each robot's robot_<i>/neighbours, what its
bridge reads) and, with simulate:=true, the sim node standing in for the
robots and the tracking system, as lgpf_bringup.deployment.base_host_nodes describes them. Each robot's host
runs robot.launch.py. Each argument says what it takes (`--show-args`).

Discovery (lgpf_bringup.deployment.discovery_mode): where DDS leaves this host (ROS_AUTOMATIC_DISCOVERY_RANGE
SUBNET, Jazzy's default) the base runs a Fast DDS discovery server (lgpf_bringup.discovery_server) and its
nodes are its clients, each robot host's too (robot.launch.py base_address:=<this host>); discovery:=simple
turns it off (multicast discovery, on every host). Its startup log says how the ros2 CLI sees the graph.

    ros2 launch lgpf_bringup base.launch.py robots:=10 simulate:=true mode:=cmd_vel
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a circle'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import ExecuteProcess, LogInfo, SetEnvironmentVariable, UnsetEnvironmentVariable
from launch_ros.actions import Node

from lgpf_ros.launch_support import (Arg, Boolean, Choice, Directory, Integer, LaunchArgumentError, Namespace, Number,
                                     launch_description, swarm_namespace)
from lgpf_bringup.deployment import (DISCOVERY_MODES, DISCOVERY_PORT, base_host_nodes, client_environment,
                                     discovery_mode, discovery_server_command)
from lgpf_bringup.options import BRIDGE_MODES
from lgpf_ros.parameter_files import SWARM_FILE, read_parameters

ARGUMENTS = {
    'robots': Arg(Integer(1), 'K robots of the swarm', empty='config_dir/swarm.yaml'),
    'simulate': Arg(Boolean(), 'true: a sim node stands in for the robots and the tracker; false: real robots',
                    default='false', empty=None),
    'mode': Arg(Choice(*BRIDGE_MODES), 'what the robots take from their bridges', default='target_position',
                empty=None),
    'loss_timeout': Arg(Number(0.0, unit='s'), 'silence after which the synth node re-plans without a robot '
                                               '(0 = never)', empty='synth.yaml'),
    'discovery': Arg(Choice(*DISCOVERY_MODES), 'server: a Fast DDS discovery server on this host, every node of the '
                     'swarm its client; simple: multicast discovery on every host',
                     empty='server, simple where ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST or OFF'),
    'discovery_port': Arg(Integer(1, 65535), "the discovery server's UDP port", default=str(DISCOVERY_PORT), empty=None),
    'namespace': Arg(Namespace(), 'the swarm namespace', empty='none'),
    'config_dir': Arg(Directory(SWARM_FILE), 'directory of swarm.yaml, synth.yaml, sim.yaml and bridge.yaml',
                      default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'), empty=None),
}


def base(arg):
    robots = arg['robots'] or int(read_parameters(os.path.join(arg['config_dir'], SWARM_FILE)).get('robots', 10))
    synth = {'loss_timeout': arg['loss_timeout']} if arg['loss_timeout'] is not None else None
    try:
        nodes = base_host_nodes(robots, arg['config_dir'], arg['mode'], arg['simulate'], synth)
    except ValueError as error:
        raise LaunchArgumentError(f'base.launch.py: {error}') from None
    ns, _ = swarm_namespace(arg['namespace'])
    return discovery(arg['discovery'], arg['discovery_port']) + [Node(package=n.package, executable=n.executable, output='screen', namespace=ns or '/',
                 parameters=[*map(str, n.files), n.parameters]) for n in nodes]


def discovery(requested, port):
    """The discovery server and its clients' environment (discovery: server), or simple discovery."""
    if discovery_mode(requested) == 'simple':
        return [UnsetEnvironmentVariable('ROS_DISCOVERY_SERVER'),
                LogInfo(msg='discovery: simple (multicast); start each robot with robot.launch.py discovery:=simple')]
    try:
        server = discovery_server_command(port)
    except ValueError as error:
        raise LaunchArgumentError(f'base.launch.py: discovery:=server: {error}') from None
    local = f'127.0.0.1:{port}'
    return [*(SetEnvironmentVariable(name, value) for name, value in client_environment(local).items()),
            ExecuteProcess(cmd=server, name='discovery_server', output='screen'),
            LogInfo(msg=f'discovery: a Fast DDS discovery server on UDP port {port} of this host, every node its client; '
                        f'start each robot with robot.launch.py base_address:=<this host\'s address>[:{port}]. '
                        f'The ros2 CLI sees the whole graph as a super client: export ROS_DISCOVERY_SERVER={local} '
                        f'ROS_SUPER_CLIENT=true, then ros2 daemon stop')]


def generate_launch_description():
    return launch_description(ARGUMENTS, base)
