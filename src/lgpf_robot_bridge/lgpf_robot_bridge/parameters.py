"""The bridge node's parameters, one table (lgpf_ros.node_params.Param): the swarm's robots and observation
world (lgpf_sim.node.swarm_parameters, fixed at start), BridgeConfig's own fields, which change live (the
core is reconfigured), and the node's own, fixed at start. The node declares them and bridge.launch.py /
robot.launch.py take each as a launch argument (lgpf_ros.launch_support), so the launch files offer every
parameter with the parameter's own range. No rclpy node here."""
from __future__ import annotations

from dataclasses import fields

from lgpf_robot_bridge.core import MODES, BridgeConfig
from lgpf_ros.node_params import Param, field_docs
from lgpf_sim.node.swarm_parameters import OBSERVATION_WORLD, swarm_table, world_config

SWARM = ('robots', *OBSERVATION_WORLD)
"""The swarm parameters the bridge reads: its robots and the world it computes observations in."""
OWN = tuple(f.name for f in fields(BridgeConfig) if f.name not in ('robots', 'world'))
"""BridgeConfig's fields that are the bridge's alone."""
# fixed at start: mode (a velocity base switched to position targets mid-motion would keep its last
# cmd_vel) and robot_id (which robots the bridge drives); the swarm's are fixed too
FIXED = ('robot_id', 'mode')
POSE_SOURCES = ('tracker', 'relay')
"""Where a bridge's poses come from (parameter poses_from)."""
BOUNDS = {'robot_id': dict(low=-1), 'halt_after': dict(low=0.0), 'assist_patience': dict(low=0.0),
          'goal_hold': dict(low=0.0), 'clearance': dict(low=0.0), 'velocity_smoothing': dict(low=0.0, low_open=True, high=1.0),
          'mode': dict(choices=MODES)}
POSITIVE = dict(low=0.0, low_open=True)


def parameter_table() -> dict[str, Param]:
    """Every parameter of the bridge node: name -> Param (default, description, range, dynamic)."""
    defaults, doc = BridgeConfig(), field_docs(BridgeConfig)
    table = swarm_table(*SWARM)
    for name in OWN:
        default = getattr(defaults, name)
        limits = BOUNDS.get(name, POSITIVE if isinstance(default, float) else {})
        table[name] = Param(default, doc[name], dynamic=name not in FIXED, **limits)
    table.update({
        'control_rate': Param(10.0, 'Hz of observations and completion (the policy step)', **POSITIVE),
        'tick_rate': Param(100.0, 'Hz of halts, watchdog and cmd_vel updates', **POSITIVE),
        'diagnostics_period': Param(1.0, 'wall s between health reports on /diagnostics', **POSITIVE),
        'frame_id': Param('world', 'the fixed frame (REP 105: map or world, x forward/east, y left/north, '
                                   'metres) of the tracked poses and the position targets; a pose in another '
                                   'frame is dropped'),
        'enable_stamped_cmd_vel': Param(True, 'cmd_vel as geometry_msgs/TwistStamped (true: ros2_control '
                                              'diff_drive_controller in Jazzy, the sim node) or Twist (false: '
                                              'Nav2 Jazzy\'s default, turtlebot3_node)'),
        'poses_from': Param('tracker', "where a one-robot bridge gets the swarm's poses: tracker (every "
                                       'robot_<j>/pose and robot_<j>/velocity_offset) or relay (robot_<i>/neighbours '
                                       "from the base's pose_relay: its own pose and the robots it senses, one "
                                       'message a frame; docs/DEPLOYMENT.md, the bandwidth budget)',
                            choices=POSE_SOURCES),
        'stamp_tolerance': Param(1.0, 's: a pose stamp within this of the bridge\'s clock dates the pose (its age '
                                      'is measured from it); one further off (another clock, or none) is dated '
                                      'by its arrival; 0 = always by arrival', low=0.0),
    })
    return table


def bridge_config(values: dict) -> BridgeConfig:
    """The BridgeConfig of the node's parameter values (its world: swarm_parameters.world_config); ValueError
    says what is wrong."""
    return BridgeConfig(robots=values['robots'], world=world_config(values), **{name: values[name] for name in OWN})
