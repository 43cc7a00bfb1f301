"""ROS 2 sim node: steps the lgpf_sim world at a fixed rate and speaks the robots' topics.

holonomic: /robot_<i>/velocity_offset in; /robot_<i>/observation, /robot_<i>/pose, /lgpf/completion out.
diff_drive: /robot_<i>/target_position (or cmd_vel) in; /robot_<i>/pose out (as a motion-capture
system would), so the bridge builds observations and completion from tracked poses.
A robot's pose goes out while someone reads its topic.
Always: /lgpf/goals in; /clock (sim time), /lgpf/markers, /diagnostics (metrics) and, while someone listens,
/lgpf/poses (every robot's pose in one PoseArray, robot i's at i, with each step's poses) out; holonomic, while
someone listens: /lgpf/answered (std_msgs/UInt8MultiArray, each step: 1 at i where this node took a velocity
offset of robot i since the step before, one it drops as malformed not counted; the synth node's liveness) out.
The work is lgpf_sim.node.sim_world.SimWorld; this file translates messages and parameters.
"""
import array
import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PointStamped, PoseArray, PoseStamped, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import ColorRGBA, Float32, Float32MultiArray, MultiArrayDimension, UInt8MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from lgpf_sim.safety.assist import FinishingAssist
from lgpf_sim.safety.shield import SafetyShield
from lgpf_sim.world.diff_drive import DiffDriveParams
from lgpf_sim.world.goal_sets import goal_count_warning
from lgpf_sim.world.observation import observation_spec
from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters, field_docs
from lgpf_ros.node_runner import EXECUTOR_PARAM, run_nodes
from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE
from lgpf_sim.world.sampling import poisson_disc
from lgpf_sim.node.sim_world import DRIVE_INPUTS, DYNAMICS, DiffDriveConfig, SimWorld
from lgpf_sim.node.swarm_parameters import swarm_table, world_config
from lgpf_sim.node.wire import observation_payloads, pose_array_payload, pose_payloads, read_twist_linear_xy

DIFF_DRIVE_PARAMETERS = tuple(DiffDriveParams.__dataclass_fields__)


def sim_stamp(seconds: float) -> Time:
    sec = int(math.floor(seconds))
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def answered_message(answered: np.ndarray) -> UInt8MultiArray:
    """/lgpf/answered: one byte per robot, 1 where the world took its velocity offset since the last step
    (SimWorld.answered), else 0 (layout: one dimension labelled 'robots' of size K)."""
    flags = np.asarray(answered, bool).astype(np.uint8)
    msg = UInt8MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='robots', size=len(flags), stride=len(flags))]
    msg.data = array.array('B', flags.tobytes())
    return msg


def parameter_table() -> dict[str, Param]:
    """The sim node's parameters: the whole swarm table (config/swarm.yaml) and its own (config/sim.yaml)."""
    dd, dd_doc = DiffDriveConfig(), field_docs(DiffDriveConfig)
    robot, robot_doc = DiffDriveParams(), field_docs(DiffDriveParams)
    positive = dict(low=0.0, low_open=True)
    table = {
        **swarm_table(),
        'start_positions': Param(None, 'start positions [x0, y0, x1, y1, ...] (2 x robots numbers); '
                                       'unset: Poisson-disc from start_seed'),
        'start_seed': Param(0, 'seed of the Poisson-disc start positions', low=0),
        'dynamics': Param('holonomic', 'holonomic (MPE robots, velocity offsets) or diff_drive (bridge end to end)',
                          choices=DYNAMICS),
        'rate_factor': Param(1.0, 'simulated seconds per wall second (1 = real time)', low=0.0, low_open=True,
                             high=100.0, dynamic=True),
        'command_timeout': Param(0.25, 'simulated s; a robot without a newer command holds still',
                                 dynamic=True, **positive),
        'lockstep': Param(False, "holonomic: each step waits for every policy's answer"),
        'lockstep_timeout': Param(0.5, 'lockstep: longest wall-clock wait for the answers (s)',
                                  dynamic=True, **positive),
        'pose_period': Param(0.05, 'diff_drive: simulated s between pose messages', **positive),
        'publish_clock': Param(True, 'clock in simulated time (nodes on sim time follow it)'),
        'marker_period': Param(0.1, 'wall s between /lgpf/markers', **positive),
        'diagnostics_period': Param(1.0, 'wall s between metrics on /diagnostics', **positive),
        'frame_id': Param('world', 'frame of poses and markers'),
        'executor': EXECUTOR_PARAM,
        'shield': Param(False, 'holonomic: filter the offsets through lgpf_sim.safety.shield.SafetyShield', dynamic=True),
        'assist': Param(False, 'holonomic: pull robots stranded off every goal to the uncovered goals',
                        dynamic=True),
        'assist_patience': Param(10.0, 'simulated s off every goal before the assist takes a robot',
                                 low=0.0, dynamic=True),
        'diff_drive.substep': Param(dd.substep, dd_doc['substep'], **positive),
        'diff_drive.drive_input': Param(dd.drive_input, dd_doc['drive_input'], choices=DRIVE_INPUTS),
    }
    for name in DIFF_DRIVE_PARAMETERS:
        table['diff_drive.' + name] = Param(float(getattr(robot, name)), robot_doc[name],
                                            **positive)
    return table


class SimNode(Node):

    def __init__(self, **node_options):
        super().__init__('sim_node', **node_options)   # node_options: rclpy Node keywords (parameter_overrides)
        p = declare_parameters(self, parameter_table(), self.apply_parameters)
        self.parameters = p
        self.world = self.build_world(p)
        self.set_safety(p['shield'], p['assist'], p['assist_patience'])
        self.frame_id = p['frame_id']
        self.rate_factor = p['rate_factor']
        self.publish_clock = p['publish_clock']
        holonomic = self.world.dynamics == 'holonomic'
        self.pose_every = 1 if holonomic else max(1, round(p['pose_period'] / self.world.dd.substep))
        self.robot_topics()
        self.create_subscription(PoseArray, 'lgpf/goals', self.on_goals, LATCHED)
        self.completion_pub = self.create_publisher(Float32, 'lgpf/completion', RELIABLE) if holonomic else None
        self.clock_pub = self.create_publisher(ClockMsg, 'clock', RELIABLE)
        self.marker_pub = self.create_publisher(MarkerArray, 'lgpf/markers', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', RELIABLE)
        # every robot's pose in one message, for a watcher of the whole swarm (lgpf-up's monitor): at K = 1000 one
        # message a step instead of 1000 received (each pose is still on its robot's own topic)
        self.poses_pub = self.create_publisher(PoseArray, 'lgpf/poses', BEST_EFFORT)
        # which robots' offsets arrived, for the synth node's liveness: one message a step, so that each offset topic
        # has one reader (this node) and is sent to it alone (Fast DDS offers a message with two readers in one
        # process to every reader of that process: benchmarks/results/graph_k1000_profile.txt)
        self.answered_pub = self.create_publisher(UInt8MultiArray, 'lgpf/answered', BEST_EFFORT) if holonomic else None
        self.start_timers(p)
        driven = '' if holonomic else f' driven by {self.world.dd.drive_input}'
        driven += ' in lockstep with the policies' if self.lockstep else ''
        self.get_logger().info(
            f'simulating {p["robots"]} {self.world.dynamics} robots{driven} at {self.rate_factor:g}x real time '
            f'(step {self.world.step_dt:g} s), waiting for goals on /lgpf/goals')

    @classmethod
    def build_world(cls, p) -> SimWorld:
        """The SimWorld of the parameters: the world, the diff-drive robots, the start positions."""
        cfg = world_config(p)
        dd = DiffDriveConfig(p['diff_drive.substep'], p['diff_drive.drive_input'],
                             DiffDriveParams(**{name: p['diff_drive.' + name] for name in DIFF_DRIVE_PARAMETERS}))
        return SimWorld(cfg, cls.start_positions(p['robots'], cfg, p), p['dynamics'], p['command_timeout'], dd)

    def robot_topics(self) -> None:
        """Per robot: its pose out; holonomic: its observation out, its velocity offset in; diff-drive:
        its position target or cmd_vel in."""
        world = self.world
        self.pose_pubs, self.obs_pubs = [], []
        # the robots whose pose topic someone reads, kept by the publishers' matched events, not asked of K
        # publishers every step
        self.pose_readers: set[int] = set()
        for i in range(world.num_robots):
            ns = f'robot_{i}'
            self.pose_pubs.append(self.create_publisher(
                PoseStamped, ns + '/pose', BEST_EFFORT,
                event_callbacks=PublisherEventCallbacks(matched=lambda status, i=i: self.pose_matched(i, status))))
            if world.dynamics == 'holonomic':
                self.obs_pubs.append(self.create_publisher(Float32MultiArray, ns + '/observation', BEST_EFFORT))
                # serialized: the offset read from the message's bytes (lgpf_sim.node.wire), no message object
                self.create_subscription(TwistStamped, ns + '/velocity_offset',
                                         lambda data, i=i: world.set_offset(i, read_twist_linear_xy(data)),
                                         BEST_EFFORT, raw=True)
            elif world.dd.drive_input == 'target_position':
                self.create_subscription(PointStamped, ns + '/target_position',
                                         lambda m, i=i: world.set_target(i, (m.point.x, m.point.y)), RELIABLE)
            else:
                self.create_subscription(TwistStamped, ns + '/cmd_vel',
                                         lambda m, i=i: world.set_cmd_vel(i, m.twist.linear.x, m.twist.angular.z),
                                         RELIABLE)

    def pose_matched(self, i: int, status) -> None:
        """Robot i's pose publisher matched or lost a reader (rmw_matched_status_t): keeps pose_readers."""
        if status.current_count > 0:
            self.pose_readers.add(i)
        else:
            self.pose_readers.discard(i)

    def start_timers(self, p) -> None:
        """The step, marker and diagnostics timers, on the steady wall clock. Lockstep (holonomic): a
        step waits for every robot's answer to the last observation, at most lockstep_timeout wall
        seconds, so a loaded machine slows the sim instead of delaying commands."""
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall = wall
        self.lockstep = p['lockstep'] and self.world.dynamics == 'holonomic'
        self.lockstep_timeout = p['lockstep_timeout']
        self.step_period = self.world.step_dt / self.rate_factor
        self._last_step_ns = wall.now().nanoseconds
        self.step_timer = self.create_timer(self.step_period / (4 if self.lockstep else 1), self.on_step, clock=wall)
        self.create_timer(p['marker_period'], self.on_markers, clock=wall)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics, clock=wall)
        self._rate_window = (wall.now().nanoseconds, self.world.time)

    @staticmethod
    def start_positions(robots, cfg, p):
        flat = p['start_positions']
        if flat:
            if len(flat) != 2 * robots:
                raise ValueError(f'start_positions needs 2 x robots = {2 * robots} numbers [x0, y0, x1, y1, ...], '
                                 f'got {len(flat)}')
            return np.reshape(flat, (robots, 2))
        rng = np.random.default_rng(p['start_seed'])
        return poisson_disc(robots, cfg.start_spacing, cfg.half_width - cfg.radius, rng)

    def set_safety(self, shield: bool, assist: bool, patience: float) -> None:
        """Puts the shield and the assist in the holonomic offsets' path, or takes them out."""
        world = self.world
        if (shield or assist) and world.dynamics != 'holonomic':
            raise ValueError('shield and assist act on velocity offsets (holonomic mode); in diff_drive mode '
                             'set them on bridge_node, which filters the policy offsets')
        safety = world.safety
        if not shield:
            safety.shield = None
        elif safety.shield is None:
            safety.shield = SafetyShield(world.cfg)
        if not assist:
            safety.assist = None
        elif safety.assist is None or safety.assist.patience != patience:
            safety.assist = FinishingAssist(world.cfg, patience=patience)
            safety.assist.reset(world.time)

    def apply_parameters(self, changes: dict) -> None:
        """A `ros2 param set` of a dynamic parameter (node_params): takes effect now or raises ValueError."""
        p = {**self.parameters, **changes}
        if {'shield', 'assist', 'assist_patience'} & set(changes):
            self.set_safety(p['shield'], p['assist'], p['assist_patience'])
        self.world.command_timeout = p['command_timeout']
        self.lockstep_timeout = p['lockstep_timeout']
        if p['rate_factor'] != self.rate_factor:
            self.rate_factor = p['rate_factor']
            self.step_period = self.world.step_dt / self.rate_factor
            self.destroy_timer(self.step_timer)
            self.step_timer = self.create_timer(self.step_period / (4 if self.lockstep else 1), self.on_step,
                                                clock=self.wall)
        self.parameters = p

    def on_goals(self, msg):
        check = self.world.set_goals([(q.position.x, q.position.y) for q in msg.poses])
        check.log(self.get_logger(), len(msg.poses), len(self.world.goals))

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
        if self.answered_pub is not None and self.answered_pub.get_subscription_count():
            self.answered_pub.publish(answered_message(world.answered()))
        world.step()
        stamp = sim_stamp(world.time)
        if self.publish_clock:
            self.clock_pub.publish(ClockMsg(clock=stamp))
        # Observations first: they are what the policies answer, so at large K the containers work on them
        # while the poses go out.
        if self.obs_pubs and len(world.goals):
            self.publish_observations(world.observations())
        if world.steps % self.pose_every == 0:
            # each robot's pose where someone reads it (in the simulated holonomic graph no one does: the synth node
            # and the monitor read lgpf/poses)
            if self.pose_readers:
                poses = pose_payloads(stamp.sec, stamp.nanosec, self.frame_id, world.pos, world.yaw)
                for i in sorted(self.pose_readers):
                    self.pose_pubs[i].publish(poses[i])
            if self.poses_pub.get_subscription_count():
                self.poses_pub.publish(pose_array_payload(stamp.sec, stamp.nanosec, self.frame_id, world.pos, world.yaw))
        if self.obs_pubs and len(world.goals):
            self.completion_pub.publish(Float32(data=world.completion()))

    def publish_observations(self, observations: np.ndarray) -> None:
        """Robot i's row of observations [K, D] on /robot_<i>/observation, labelled with the observation spec
        (the label tells each policy which observation it gets); the K messages serialized at once
        (lgpf_sim.node.wire) and published as bytes."""
        for pub, data in zip(self.obs_pubs, observation_payloads(observations, observation_spec(self.world.cfg))):
            pub.publish(data)

    def on_markers(self):
        if self.marker_pub.get_subscription_count():   # nobody draws them (RViz, a bag): none built
            self.marker_pub.publish(self.marker_array())

    def marker_array(self) -> MarkerArray:
        """Goals and robots as one SPHERE_LIST marker each (robots red while colliding), collisions as a LINE_LIST."""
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

        def points(xy):   # plain floats, no per-field checks: a thousand points per marker, ten times a second
            return [Point(x=x, y=y, check_fields=False) for x, y in np.asarray(xy, float).reshape(-1, 2).tolist()]

        red, blue = ColorRGBA(r=0.9, g=0.1, b=0.1, a=1.0), ColorRGBA(r=0.2, g=0.4, b=0.9, a=1.0)
        goals = marker('goals', Marker.SPHERE_LIST, r, ColorRGBA(r=0.1, g=0.7, b=0.2, a=0.6))
        goals.points = points(world.goals)
        pairs = world.colliding_pairs()
        hit = np.zeros(world.num_robots, bool)
        hit[pairs.ravel()] = True
        robots = marker('robots', Marker.SPHERE_LIST, 2 * r, blue)
        robots.points = points(world.pos)
        robots.colors = [red if h else blue for h in hit.tolist()]
        lines = marker('collisions', Marker.LINE_LIST, 0.03, red)
        lines.points = points(world.pos[pairs.ravel()])
        return MarkerArray(markers=[goals, robots, lines])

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
        values.update(world.safety.stats())
        for key, v in world.metrics().items():
            values[key] = f'{v:.3f}' if isinstance(v, float) else 'nan' if v is None else v
        problems = []
        if real_time_factor < 0.8 * self.rate_factor:
            problems.append(f'running at {real_time_factor:.2f}x of requested {self.rate_factor:g}x')
        silent = world.silent() if world.dynamics == 'holonomic' else []
        values['silent_robots'] = ','.join(f'robot_{i}' for i in silent)
        if len(silent):
            names = ', '.join(f'robot_{i}' for i in silent[:8]) + (' ...' if len(silent) > 8 else '')
            problems.append(f'{len(silent)} of {world.num_robots} robots hold still: no velocity offset '
                            f'for over {max(1.0, world.command_timeout):g} s from {names}')
        mismatch = goal_count_warning(len(world.goals), world.num_robots)
        problems += [mismatch] if mismatch else []
        if world.goal_problem:
            problems.append(f'last goal set: {world.goal_problem}')
        message = ('; '.join(problems) if problems
                   else 'waiting for goals' if not len(world.goals) else 'following goals')
        status = diagnostics.status('lgpf_sim', diagnostics.WARN if problems else diagnostics.OK, message, values,
                                    hardware_id='sim_node')
        # stamped with the poses' time: one timeline in a bag
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [status], stamp=sim_stamp(world.time)))


def main(args=None):
    run_nodes('sim_node', lambda: [SimNode()], args=args, executor=lambda nodes: nodes[0].parameters['executor'])


if __name__ == '__main__':
    main()
