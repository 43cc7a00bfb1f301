"""The whole simulated LGPF graph on a ROS 2 host: synth node, sim node, policy nodes, and (with
dynamics:=diff_drive) the robot bridge, as lgpf_bringup.graph.GraphPlan describes it (lgpf-up starts the
same processes with the same parameters).

    ros2 launch lgpf_bringup sim.launch.py robots:=20
    ros2 launch lgpf_bringup sim.launch.py robots:=10 dynamics:=diff_drive processes:=per-robot rate_factor:=2.0
    ros2 launch lgpf_bringup sim.launch.py namespace:=swarm_a      # a second swarm beside the first
    ros2 launch lgpf_bringup sim.launch.py web:=true               # with the live view on http://127.0.0.1:8088/
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a heart'"

From large_swarm_from robots on (default lgpf_bringup.dds_profile.LARGE_SWARM_ROBOTS) the swarm-wide nodes load
config/fastdds_large_swarm.xml, as under lgpf-up, when the RMW is Fast DDS, ROS_AUTOMATIC_DISCOVERY_RANGE is
LOCALHOST and no profile of the user's is set; the launch log says which profile the graph uses.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import LogInfo
from launch_ros.actions import Node

from lgpf_bringup import dds_profile
from lgpf_bringup.graph import GraphPlan
from lgpf_bringup.options import GRAPH_OPTIONS
from lgpf_ros.launch_support import Arg, Directory, LaunchArgumentError, Namespace, launch_description, swarm_namespace
from lgpf_ros.parameter_files import SWARM_FILE, read_parameters
from lgpf_sim.world.config import ROBOTS

ARGUMENTS = {   # an empty argument leaves the parameter files' value
    **GRAPH_OPTIONS,
    'namespace': Arg(Namespace(), 'push the whole graph into this namespace (robots at /<namespace>/robot_<i>)',
                     empty='none'),
    'config_dir': Arg(Directory(SWARM_FILE), 'directory of swarm.yaml, sim.yaml, synth.yaml, policy.yaml, bridge.yaml',
                      default=os.path.join(get_package_share_directory('lgpf_bringup'), 'config'), empty=None),
}


def graph(arg):
    config_dir = arg['config_dir']
    swarm = read_parameters(os.path.join(config_dir, SWARM_FILE))
    try:
        plan = GraphPlan(
            robots=arg['robots'] or int(swarm.get('robots', ROBOTS)),
            dynamics=arg['dynamics'], processes=arg['processes'], bridge_mode=arg['mode'],
            rate_factor=arg['rate_factor'], checkpoint=arg['checkpoint'], action=arg['action'], seed=arg['seed'],
            shield=arg['shield'],
            sim_overrides={'start_seed': arg['start_seed']} if arg['start_seed'] is not None else {},
            assist=arg['assist'], web=arg['web'], half_width=arg['half_width'])
    except ValueError as error:
        raise LaunchArgumentError(str(error)) from None
    graph_ns, remaps = swarm_namespace(arg['namespace'])
    dds = dds_profile.choose(plan.robots, os.path.join(get_package_share_directory('lgpf_bringup'), 'config'),
                             threshold=arg['large_swarm_from'])
    return [LogInfo(msg=f'lgpf_bringup sim.launch.py: {plan.robots} robots; {dds.describe()}'),
            *(Node(package=n.package, executable=n.executable, output='screen',
                   namespace=f'{graph_ns}/{n.namespace}'.rstrip('/') or '/',
                   parameters=[*map(str, n.files), n.parameters], remappings=remaps,
                   additional_env=dds.environment() if dds_profile.swarm_wide(n.executable) else None)
              for n in plan.nodes(config_dir))]


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
