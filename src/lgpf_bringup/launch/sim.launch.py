"""The whole simulated LGPF graph on a ROS 2 host: synth node, sim node, policy nodes, and (with
dynamics:=diff_drive) the robot bridge, as lgpf_bringup.graph.GraphPlan describes it (lgpf-up starts the
same processes with the same parameters).

    ros2 launch lgpf_bringup sim.launch.py robots:=20
    ros2 launch lgpf_bringup sim.launch.py robots:=10 dynamics:=diff_drive processes:=per-robot rate_factor:=2.0
    ros2 launch lgpf_bringup sim.launch.py namespace:=swarm_a      # a second swarm beside the first
    ros2 launch lgpf_bringup sim.launch.py web:=true               # with the live view on http://127.0.0.1:8088/
    ros2 topic pub --once /lgpf/prompt std_msgs/String "data: 'the letter R, then a heart'"
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch_ros.actions import Node

from lgpf_policy.policy_node import action_table
from lgpf_ros.launch_support import (ASSIST, Arg, Boolean, Checked, Choice, Directory, Either, Integer,
                                     LaunchArgumentError, Namespace, Number, launch_description, swarm_namespace)
from lgpf_bringup.graph import BRIDGE_MODES, DYNAMICS, PROCESSES, GraphPlan, checkpoint_world
from lgpf_ros.parameter_files import SWARM_FILE, read_parameters
from lgpf_sim.world.config import ROBOTS

ARGUMENTS = {   # an empty argument leaves the parameter files' value
    'robots': Arg(Integer(1), 'K robots', empty='robots in config_dir/swarm.yaml'),
    'dynamics': Arg(Choice(*DYNAMICS), 'holonomic (MPE robots) or diff_drive (robots behind the bridge)',
                    default='holonomic', empty=None),
    'processes': Arg(Choice(*PROCESSES), 'K policy nodes in one process, or one process each', default='container',
                     empty=None),
    'mode': Arg(Choice(*BRIDGE_MODES), 'diff_drive: what the bridge sends the robots', default='target_position',
                empty=None),
    'rate_factor': Arg(Number(0.0, low_open=True), 'simulated s per wall s', empty='sim.yaml'),
    'checkpoint': Arg(Checked('a shipped checkpoint name or an .npz path', checkpoint_world),
                      'the actor (its observation goes to every node that observes)', empty='policy.yaml'),
    'action': Arg(Choice(*action_table()['action'].choices), 'how the policies act', empty='policy.yaml'),
    'seed': Arg(Integer(0), 'sampled policies: robot i draws from seed + i', empty='policy.yaml'),
    'start_seed': Arg(Integer(0), 'seed of the Poisson-disc start positions', empty='swarm.yaml'),
    'shield': Arg(Boolean(), 'collision shield on the sim node (holonomic) or the bridge (diff_drive)',
                  default='false', empty=None),
    'assist': Arg(ASSIST.kind, ASSIST.text + ', on the sim node or the bridge',
                  empty='the files: on behind the bridge, off on the sim node'),
    'web': Arg(Either(Boolean(), Integer(1, 65535), hint="0 is no 'off' here: false turns the view off"),
               "the live web view on 127.0.0.1: true (web.yaml's port), false, or a port", default='false', empty=None),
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
            assist=arg['assist'], web=arg['web'])
    except ValueError as error:
        raise LaunchArgumentError(str(error)) from None
    graph_ns, remaps = swarm_namespace(arg['namespace'])
    return [Node(package=n.package, executable=n.executable, output='screen',
                 namespace=f'{graph_ns}/{n.namespace}'.rstrip('/') or '/',
                 parameters=[*map(str, n.files), n.parameters], remappings=remaps)
            for n in plan.nodes(config_dir)]


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
