"""ROS 2 sim node: steps the lgpf_sim world at a fixed rate and speaks the robots' topics.

holonomic: /robot_<i>/velocity_offset in; /robot_<i>/observation, /robot_<i>/pose, /lgpf/completion out.
diff_drive: /robot_<i>/target_position (or cmd_vel) in; /robot_<i>/pose out (as a motion-capture
system would), so the bridge builds observations and completion from tracked poses.
Always: /lgpf/goals in; /clock (sim time), /lgpf/markers and /diagnostics (metrics) out.
The work is lgpf_sim.sim_world.SimWorld; this file translates messages and parameters.
"""
import array
import math

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, PoseArray, PoseStamped, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import ColorRGBA, Float32, Float32MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from lgpf_sim.config import WorldConfig
from lgpf_sim.node_runner import run_nodes
from lgpf_sim.sampling import poisson_disc
from lgpf_sim.diff_drive import DiffDriveParams
from lgpf_sim.sim_world import DiffDriveConfig, SimWorld

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
WORLD_PARAMETERS = ('half_width', 'radius', 'dt', 'damping', 'mass', 'sensitivity', 'k_nearest', 'contact_force')
DIFF_DRIVE_PARAMETERS = tuple(DiffDriveParams.__dataclass_fields__)


def sim_stamp(seconds: float) -> Time:
    sec = int(math.floor(seconds))
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


class SimNode(Node):

    def __init__(self, **node_options):
        super().__init__('sim_node', **node_options)   # node_options: rclpy Node keywords (parameter_overrides)
        world_defaults = WorldConfig()
        dd_defaults = DiffDriveConfig()
        robot_defaults = DiffDriveParams()
        self.declare_parameter('robots', 10)
        for name in WORLD_PARAMETERS:
            self.declare_parameter(name, getattr(world_defaults, name))
        self.declare_parameter('start_positions', Parameter.Type.DOUBLE_ARRAY)
        self.declare_parameter('start_seed', 0)
        self.declare_parameter('dynamics', 'holonomic')
        self.declare_parameter('rate_factor', 1.0)
        self.declare_parameter('command_timeout', 0.25)
        self.declare_parameter('lockstep', False)
        self.declare_parameter('lockstep_timeout', 0.5)
        self.declare_parameter('pose_period', 0.05)
        self.declare_parameter('publish_clock', True)
        self.declare_parameter('marker_period', 0.1)
        self.declare_parameter('diagnostics_period', 1.0)
        self.declare_parameter('frame_id', 'world')
        self.declare_parameter('shield', False)
        self.declare_parameter('assist', False)
        self.declare_parameter('assist_patience', 10.0)
        self.declare_parameter('diff_drive.substep', dd_defaults.substep)
        self.declare_parameter('diff_drive.drive_input', dd_defaults.drive_input)
        for name in DIFF_DRIVE_PARAMETERS:
            self.declare_parameter('diff_drive.' + name, getattr(robot_defaults, name))

        value = lambda name: self.get_parameter(name).value  # noqa: E731
        robots = value('robots')
        if robots < 1:
            raise ValueError(f'robots must be >= 1, got {robots}')
        cfg = WorldConfig(**{name: value(name) for name in WORLD_PARAMETERS})
        dd = DiffDriveConfig(value('diff_drive.substep'), value('diff_drive.drive_input'),
                             DiffDriveParams(**{name: value('diff_drive.' + name) for name in DIFF_DRIVE_PARAMETERS}))
        for name in ('rate_factor', 'pose_period', 'marker_period', 'diagnostics_period'):
            if not value(name) > 0:
                raise ValueError(f'{name} must be > 0, got {value(name)!r}')
        shield = None
        if value('shield') and value('dynamics') == 'holonomic':
            from lgpf_sim.shield import SafetyShield
            shield = SafetyShield(cfg)
        elif value('shield'):
            self.get_logger().warn('shield: the sim node filters velocity offsets (holonomic mode); in '
                                   'diff_drive mode set shield on bridge_node, which filters the policy offsets')
        assist = None
        if value('assist') and value('dynamics') == 'holonomic':
            from lgpf_sim.assist import FinishingAssist
            assist = FinishingAssist(cfg, patience=value('assist_patience'))
        elif value('assist'):
            self.get_logger().warn('assist: the sim node assists velocity offsets (holonomic mode); in '
                                   'diff_drive mode set assist on bridge_node, which assists the policy offsets')
        self.world = SimWorld(cfg, self.start_positions(robots, cfg), value('dynamics'),
                              value('command_timeout'), dd, shield=shield, assist=assist)
        self.frame_id = value('frame_id')
        self.rate_factor = value('rate_factor')
        self.publish_clock = value('publish_clock')
        holonomic = self.world.dynamics == 'holonomic'
        self.pose_every = 1 if holonomic else max(1, round(value('pose_period') / dd.substep))

        self.pose_pubs, self.obs_pubs = [], []
        for i in range(robots):
            ns = f'/robot_{i}'
            self.pose_pubs.append(self.create_publisher(PoseStamped, ns + '/pose', BEST_EFFORT))
            if holonomic:
                self.obs_pubs.append(self.create_publisher(Float32MultiArray, ns + '/observation', BEST_EFFORT))
                self.create_subscription(TwistStamped, ns + '/velocity_offset',
                                         lambda m, i=i: self.world.set_offset(i, (m.twist.linear.x, m.twist.linear.y)),
                                         BEST_EFFORT)
            elif dd.drive_input == 'target_position':
                self.create_subscription(PointStamped, ns + '/target_position',
                                         lambda m, i=i: self.world.set_target(i, (m.point.x, m.point.y)), RELIABLE)
            else:
                self.create_subscription(TwistStamped, ns + '/cmd_vel',
                                         lambda m, i=i: self.world.set_cmd_vel(i, m.twist.linear.x, m.twist.angular.z),
                                         RELIABLE)
        self.create_subscription(PoseArray, '/lgpf/goals', self.on_goals, LATCHED)
        self.completion_pub = self.create_publisher(Float32, '/lgpf/completion', RELIABLE) if holonomic else None
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', RELIABLE)
        self.marker_pub = self.create_publisher(MarkerArray, '/lgpf/markers', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall = wall
        # lockstep (holonomic): a step waits for every robot's answer to the last observation, at most
        # lockstep_timeout wall seconds, so a loaded machine slows the sim instead of delaying commands
        self.lockstep = value('lockstep') and holonomic
        self.lockstep_timeout = value('lockstep_timeout')
        self.step_period = self.world.step_dt / self.rate_factor
        self._last_step_ns = wall.now().nanoseconds
        self.create_timer(self.step_period / (4 if self.lockstep else 1), self.on_step, clock=wall)
        self.create_timer(value('marker_period'), self.on_markers, clock=wall)
        self.create_timer(value('diagnostics_period'), self.on_diagnostics, clock=wall)
        self._rate_window = (wall.now().nanoseconds, self.world.time)
        driven = '' if holonomic else f' driven by {dd.drive_input}'
        driven += ' in lockstep with the policies' if self.lockstep else ''
        self.get_logger().info(
            f'simulating {robots} {self.world.dynamics} robots{driven} at {self.rate_factor:g}x real time '
            f'(step {self.world.step_dt:g} s), waiting for goals on /lgpf/goals')

    def start_positions(self, robots, cfg):
        try:
            flat = list(self.get_parameter('start_positions').value)
        except rclpy.exceptions.ParameterUninitializedException:
            flat = []
        if flat:
            if len(flat) != 2 * robots:
                raise ValueError(f'start_positions needs 2 x robots = {2 * robots} numbers [x0, y0, x1, y1, ...], '
                                 f'got {len(flat)}')
            return np.reshape(flat, (robots, 2))
        rng = np.random.default_rng(self.get_parameter('start_seed').value)
        return poisson_disc(robots, cfg.start_spacing, cfg.half_width - cfg.radius, rng)

    def on_goals(self, msg):
        self.world.set_goals([(p.position.x, p.position.y) for p in msg.poses])
        self.get_logger().info(f'following {len(self.world.goals)} goals')

    def on_step(self):
        world = self.world
        if self.lockstep:
            now = self.wall.now().nanoseconds
            waited = (now - self._last_step_ns) * 1e-9
            if waited < self.step_period - 1e-4:
                return
            if len(world.goals) and not world.answered().all() and waited < self.step_period + self.lockstep_timeout:
                return
            self._last_step_ns = now
        world.step()
        stamp = sim_stamp(world.time)
        if self.publish_clock:
            self.clock_pub.publish(ClockMsg(clock=stamp))
        if world.steps % self.pose_every == 0:
            for i, pub in enumerate(self.pose_pubs):
                msg = PoseStamped()
                msg.header.stamp, msg.header.frame_id = stamp, self.frame_id
                msg.pose.position.x, msg.pose.position.y = float(world.pos[i, 0]), float(world.pos[i, 1])
                msg.pose.orientation.z = math.sin(world.yaw[i] / 2)
                msg.pose.orientation.w = math.cos(world.yaw[i] / 2)
                pub.publish(msg)
        if self.obs_pubs and len(world.goals):
            for pub, row in zip(self.obs_pubs, world.observations()):
                msg = Float32MultiArray()
                msg.layout.dim = [MultiArrayDimension(label='observation', size=len(row), stride=len(row))]
                msg.data = array.array('f', row.tobytes())
                pub.publish(msg)
            self.completion_pub.publish(Float32(data=world.completion()))

    def on_markers(self):
        world = self.world
        stamp = sim_stamp(world.time)
        r = world.cfg.radius

        def marker(ns, kind, scale, color):
            m = Marker(ns=ns, id=0, type=kind, action=Marker.ADD)
            m.header.stamp, m.header.frame_id = stamp, self.frame_id
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = scale
            m.color = color
            return m

        goals = marker('goals', Marker.SPHERE_LIST, r, ColorRGBA(r=0.1, g=0.7, b=0.2, a=0.6))
        goals.points = [Point(x=float(x), y=float(y)) for x, y in world.goals]
        pairs = world.colliding_pairs()
        hit = np.zeros(world.num_robots, bool)
        hit[pairs.ravel()] = True
        robots = marker('robots', Marker.SPHERE_LIST, 2 * r, ColorRGBA(r=0.2, g=0.4, b=0.9, a=1.0))
        robots.points = [Point(x=float(x), y=float(y)) for x, y in world.pos]
        robots.colors = [ColorRGBA(r=0.9, g=0.1, b=0.1, a=1.0) if h else ColorRGBA(r=0.2, g=0.4, b=0.9, a=1.0)
                         for h in hit]
        lines = marker('collisions', Marker.LINE_LIST, 0.03, ColorRGBA(r=0.9, g=0.1, b=0.1, a=1.0))
        lines.points = [Point(x=float(world.pos[k, 0]), y=float(world.pos[k, 1])) for pair in pairs for k in pair]
        self.marker_pub.publish(MarkerArray(markers=[goals, robots, lines]))

    def on_diagnostics(self):
        world = self.world
        now = self.wall.now().nanoseconds
        wall0, sim0 = self._rate_window
        real_time_factor = (world.time - sim0) / max((now - wall0) * 1e-9, 1e-9)
        self._rate_window = (now, world.time)
        values = {'sim_time': f'{world.time:.2f}', 'real_time_factor': f'{real_time_factor:.2f}',
                  'requested_rate_factor': f'{self.rate_factor:g}', 'robots': world.num_robots,
                  'goals': len(world.goals), 'fresh_commands': f'{world.fresh_fraction:.2f}',
                  'missed_cycles': world.missed_cycles, 'robot_steps': world.robot_steps}
        if world.shield is not None:
            values.update({f'shield_{k}': v for k, v in world.shield.stats.items()})
        if world.assist is not None:
            values.update({f'assist_{k}': v for k, v in world.assist.stats.items()})
        for key, v in world.metrics().items():
            values[key] = f'{v:.3f}' if isinstance(v, float) else v
        status = DiagnosticStatus(name='lgpf_sim', hardware_id='sim_node')
        slow = real_time_factor < 0.8 * self.rate_factor
        # any goal set is followed; completion is the share of goals covered (below 1 with more
        # goals than robots), so a set of another size than the swarm is worth a warning
        mismatch = len(world.goals) and len(world.goals) != world.num_robots
        status.level = DiagnosticStatus.WARN if slow or mismatch else DiagnosticStatus.OK
        status.message = (f'running at {real_time_factor:.2f}x of requested {self.rate_factor:g}x' if slow
                          else f'{len(world.goals)} goals for {world.num_robots} robots: completion is the share '
                               f'of goals covered' if mismatch
                          else 'waiting for goals' if not len(world.goals) else 'following goals')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)


def main(args=None):
    run_nodes('sim_node', lambda: [SimNode()], args=args)


if __name__ == '__main__':
    main()
