"""The whole simulated LGPF graph on a ROS 2 host: synth node, sim node, policy nodes, and (with
dynamics:=diff_drive) the robot bridge, as lgpf_sim.system.graph.GraphPlan describes it (lgpf-up starts the
same processes with the same parameters).

    ros2 launch lgpf_sim sim.launch.py robots:=20
    ros2 launch lgpf_sim sim.launch.py robots:=10 dynamics:=diff_drive processes:=per-robot rate_factor:=2.0
    ros2 launch lgpf_sim sim.launch.py namespace:=swarm_a      # a second swarm beside the first
    ros2 launch lgpf_sim sim.launch.py web:=8080               # with the live view on http://127.0.0.1:8080/
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a heart'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from lgpf_ros.launch_support import swarm_namespace
from lgpf_sim.system.graph import SWARM_FILE, GraphPlan, read_parameters
from lgpf_sim.world.config import ROBOTS

ARGUMENTS = {   # name -> (default, description); '' leaves the parameter files' value
    'robots': ('', 'K robots (default: robots in config_dir/swarm.yaml)'),
    'dynamics': ('holonomic', 'holonomic (MPE robots) | diff_drive (robots behind the bridge)'),
    'processes': ('container', 'container (K policy nodes in one process) | per-robot (one process each)'),
    'mode': ('target_position', 'diff_drive: the bridge sends target_position | cmd_vel'),
    'rate_factor': ('', 'simulated s per wall s (default: sim.yaml)'),
    'checkpoint': ('', 'actor checkpoint name or .npz (default: policy.yaml)'),
    'action': ('', 'sampled | deterministic (default: policy.yaml)'),
    'seed': ('', 'sampled policies: robot i draws from seed + i (default: policy.yaml)'),
    'start_seed': ('', 'seed of the Poisson-disc start positions (default: swarm.yaml)'),
    'shield': ('false', 'collision shield on the sim node (holonomic) or the bridge (diff_drive)'),
    'assist': ('', 'finishing assist on the sim node or the bridge: a patience in s, true, or false '
                   '("" = the files: on behind the bridge, off on the sim node)'),
    'web': ('false', 'the live web view on 127.0.0.1: true (web.yaml\'s port), false, or a port number'),
    'namespace': ('', 'push the whole graph into this namespace (robots at /<namespace>/robot_<i>)'),
    'config_dir': (os.path.join(get_package_share_directory('lgpf_sim'), 'config'),
                   'directory of swarm.yaml, sim.yaml, synth.yaml, policy.yaml, bridge.yaml'),
}


def _number(kind, name, text):
    try:
        return kind(text)
    except ValueError:
        raise RuntimeError(f'launch argument {name}:={text!r} is not a {kind.__name__}') from None


def _assist(text):
    if text.lower() in ('', 'true', 'false'):
        return {'': None, 'true': True, 'false': False}[text.lower()]
    return _number(float, 'assist', text)


def _web(text):
    if text.lower() in ('true', 'false'):
        return text.lower() == 'true'
    return _number(int, 'web', text)


def graph(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    config_dir = arg['config_dir']
    if not os.path.isfile(os.path.join(config_dir, SWARM_FILE)):
        raise RuntimeError(f'config_dir:={config_dir}: no {SWARM_FILE} there')
    swarm = read_parameters(os.path.join(config_dir, SWARM_FILE))
    if arg['shield'].lower() not in ('true', 'false'):
        raise RuntimeError(f"launch argument shield:={arg['shield']!r} must be true or false")
    try:
        plan = GraphPlan(
            robots=_number(int, 'robots', arg['robots']) if arg['robots'] else int(swarm.get('robots', ROBOTS)),
            dynamics=arg['dynamics'], processes=arg['processes'], bridge_mode=arg['mode'],
            rate_factor=_number(float, 'rate_factor', arg['rate_factor']) if arg['rate_factor'] else None,
            checkpoint=arg['checkpoint'] or None, action=arg['action'] or None,
            seed=_number(int, 'seed', arg['seed']) if arg['seed'] else None,
            shield=arg['shield'].lower() == 'true',
            sim_overrides={'start_seed': _number(int, 'start_seed', arg['start_seed'])} if arg['start_seed'] else {},
            assist=_assist(arg['assist']), web=_web(arg['web']))
    except ValueError as error:
        raise RuntimeError(str(error)) from None
    graph_ns, remaps = swarm_namespace(arg['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen',
                 namespace=f'{graph_ns}/{n.namespace}'.rstrip('/') or '/',
                 parameters=[*map(str, n.files), n.parameters], remappings=remaps)
            for n in plan.nodes(config_dir)]


def generate_launch_description():
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, (default, text) in ARGUMENTS.items()] + [OpaqueFunction(function=graph)])
