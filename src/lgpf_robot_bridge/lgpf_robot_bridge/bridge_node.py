"""ROS 2 node of the robot bridge: tracked poses + policy velocity offsets -> position targets (or
cmd_vel) with the 0.1 s halt, observations and completion from the tracked poses.

With robot_id >= 0 (or started in a namespace robot_<i>) it is the bridge of that one robot, for the
robot's own host (docs/DEPLOYMENT.md): it runs in /<swarm>/robot_<i>, reads every robot's pose and the
swarm's goals from the swarm namespace, hears the others' velocity offsets (so its shield and finishing
assist know whose policy still speaks), and commands and observes its robot alone; /lgpf/completion is
then the base host's (lgpf_robot_bridge formation_node). With poses_from: relay (what robot.launch.py
starts) it reads instead robot_<i>/neighbours from the base's pose_relay: its own pose and those of the
robots it senses, with whose policy speaks, in one message a frame (the bandwidth budget).

Only message and parameter translation lives here; the work is lgpf_robot_bridge.core.BridgeCore.
"""
import array
import math
import re

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, Twist, TwistStamped
from rclpy.node import Node
from std_msgs.msg import Float32, Float32MultiArray, MultiArrayDimension

from lgpf_robot_bridge.core import BridgeCore, TargetCommand, pose_time
from lgpf_robot_bridge.parameters import bridge_config, parameter_table
from lgpf_robot_bridge.relay import LABEL, decode
from lgpf_sim.world.goal_sets import goal_count_warning
from lgpf_sim.world.observation import observation_spec
from lgpf_ros import diagnostics
from lgpf_ros.node_params import declare_parameters
from lgpf_ros.node_runner import run_nodes
from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE


CMD_VEL_TYPES = {True: (TwistStamped, 'geometry_msgs/msg/TwistStamped'), False: (Twist, 'geometry_msgs/msg/Twist')}


class PoseReader:
    """Turns robot_<i>/pose messages into (time, x, y, yaw) for the core: the frame checked (a pose in
    another frame is dropped, an empty frame taken as `frame_id`, each warned once per robot), dated by
    its stamp where the stamp lies on the node's clock (core.pose_time), by its arrival otherwise."""

    def __init__(self, node, frame_id: str, stamp_tolerance: float):
        self.node, self.frame_id, self.stamp_tolerance = node, frame_id, stamp_tolerance
        self.warned = set()
        self.wrong_frame = 0
        self.dated_by_arrival = 0

    def _warn_once(self, key, text):
        if key not in self.warned:
            self.warned.add(key)
            self.node.get_logger().warn(text)

    def read(self, i, msg, now: float):
        """(t, x, y, yaw), or None for a pose in another frame."""
        frame = msg.header.frame_id
        if frame and frame != self.frame_id:
            self.wrong_frame += 1
            self._warn_once((i, 'frame', frame), f'robot_{i}/pose in frame {frame!r} dropped: the bridge tracks '
                                                  f'poses in {self.frame_id!r} (parameter frame_id)')
            return None
        if not frame:
            self._warn_once((i, 'empty'), f'robot_{i}/pose has no frame_id: taken as {self.frame_id!r}')
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        t, from_stamp = pose_time(stamp, now, self.stamp_tolerance)
        if not from_stamp:
            self.dated_by_arrival += 1
            if stamp > 0 and self.stamp_tolerance > 0:
                self._warn_once((i, 'clock'), f'robot_{i}/pose stamps are {now - stamp:+.3f} s off the bridge\'s '
                                              f'clock (beyond stamp_tolerance {self.stamp_tolerance} s): its poses '
                                              'are dated by their arrival')
        p = msg.pose.position
        return t, p.x, p.y, yaw_of(msg.pose.orientation)


def yaw_of(q) -> float:
    """Heading of a planar orientation quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def robot_place(namespace: str, robot_id: int) -> tuple[int, str]:
    """(robot_id, swarm namespace) of a bridge started in namespace with the robot_id parameter: a
    namespace ending in robot_<i> implies one-robot mode for robot i (the swarm namespace is its parent);
    ValueError when it disagrees with robot_id."""
    head, _, last = namespace.rstrip('/').rpartition('/')
    match = re.fullmatch(r'robot_(\d+)', last)
    if not match:
        return robot_id, namespace.rstrip('/')
    implied = int(match.group(1))
    if robot_id >= 0 and robot_id != implied:
        raise ValueError(f'robot_id {robot_id} disagrees with the namespace {namespace} (robot {implied})')
    return implied, head


class BridgeNode(Node):

    def __init__(self, **node_options):
        super().__init__('bridge_node', **node_options)   # node_options: rclpy Node keywords (parameter_overrides)
        p = declare_parameters(self, parameter_table(), self.apply_parameters)
        robot_id, swarm = robot_place(self.get_namespace(), p['robot_id'])
        # one-robot mode: absolute names under the swarm namespace; else names relative to the node's namespace
        self.swarm_prefix = f'{swarm}/' if robot_id >= 0 else ''
        self.parameters = p = {**p, 'robot_id': robot_id}
        self.core = BridgeCore(bridge_config(p))
        self.frame_id = p['frame_id']
        self.poses = PoseReader(self, p['frame_id'], p['stamp_tolerance'])
        self.cmd_vel_type, self.cmd_vel_type_name = CMD_VEL_TYPES[p['enable_stamped_cmd_vel']]
        self.foreign_cmd_vel = {}   # robot -> the other types its cmd_vel topic is subscribed with
        self.reported_wrong_frame = 0
        cfg = self.core.cfg
        topic = self.swarm_topic

        self.target_pubs, self.cmd_pubs, self.obs_pubs = {}, {}, {}
        self.relayed = p['poses_from'] == 'relay'
        if self.relayed:   # the base's pose_relay: its own pose and the robots it senses, one message a frame
            if cfg.robot_id < 0:
                raise ValueError('poses_from relay is for a one-robot bridge (robot_id >= 0 or a robot_<i> '
                                 'namespace): the relay sends each robot its own neighbours')
            self.bad_tables = 0
            self.create_subscription(Float32MultiArray, topic(f'robot_{cfg.robot_id}/neighbours'), self.on_neighbours,
                                     BEST_EFFORT)
        else:
            self.subscribe_tracker(cfg.robots)
        for i in self.core.driven:
            ns = f'robot_{i}'
            self.create_subscription(TwistStamped, topic(ns + '/velocity_offset'),
                                     lambda m, i=i: self.on_offset(i, m), BEST_EFFORT)
            self.obs_pubs[i] = self.create_publisher(Float32MultiArray, topic(ns + '/observation'), BEST_EFFORT)
        self.create_command_publishers(cfg.mode)
        self.create_subscription(PoseArray, topic('lgpf/goals'), self.on_goals, LATCHED)
        # one robot's bridge sees the same poses as the base: completion is reported there, once
        self.completion_pub = (self.create_publisher(Float32, 'lgpf/completion', RELIABLE) if cfg.robot_id < 0
                               else None)
        self.diag_pub = self.create_publisher(DiagnosticArray, topic('diagnostics'), RELIABLE)
        self.create_timer(1.0 / p['control_rate'], self.on_control)
        self.create_timer(1.0 / p['tick_rate'], self.on_tick)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics)
        which = f'{cfg.robots} robots' if cfg.robot_id < 0 else f'robot_{cfg.robot_id} of {cfg.robots}'
        self.get_logger().info(
            f'bridging {which} in {cfg.mode} mode: gain {cfg.gain}, halt after {cfg.halt_after} s')

    def subscribe_tracker(self, robots: int) -> None:
        """poses_from tracker: every robot's pose and, in one-robot mode, the others' offsets (who still speaks)."""
        topic = self.swarm_topic
        for i in range(robots):
            self.create_subscription(PoseStamped, topic(f'robot_{i}/pose'), lambda m, i=i: self.on_pose(i, m),
                                     BEST_EFFORT)
            if not self.core.drives(i):
                self.create_subscription(TwistStamped, topic(f'robot_{i}/velocity_offset'),
                                         lambda m, i=i: self.core.on_peer_offset(i, self.now()), BEST_EFFORT)

    def on_neighbours(self, msg):
        """A relayed table (lgpf_robot_bridge.relay): each row's pose dated now - its age on the base, and
        the robots whose policy the base heard counted as speaking."""
        now = self.now()
        labels = [d.label for d in msg.layout.dim]
        try:
            if labels[-1:] != [LABEL]:
                raise ValueError(f'its columns are {labels[-1:]}, not {LABEL}')
            rows = decode(msg.data)
        except ValueError as error:
            self.bad_tables += 1
            self.get_logger().warn(f'robot_{self.core.cfg.robot_id}/neighbours dropped: {error}',
                                   throttle_duration_sec=10.0)
            return
        for robot, x, y, yaw, age, speaks in rows:
            if robot >= self.core.cfg.robots:
                continue
            self.core.on_pose(robot, now - age, x, y, yaw)
            if speaks and not self.core.drives(robot):
                self.core.on_peer_offset(robot, now)

    def swarm_topic(self, name: str) -> str:
        """A swarm-level name: relative for the swarm's bridge, under the swarm namespace for one robot's."""
        return self.swarm_prefix + name

    def create_command_publishers(self, mode):
        pubs, kind, topic = ((self.target_pubs, PointStamped, 'target_position') if mode == 'target_position'
                             else (self.cmd_pubs, self.cmd_vel_type, 'cmd_vel'))
        for i in self.core.driven:
            pubs[i] = self.create_publisher(kind, self.swarm_topic(f'robot_{i}/{topic}'), RELIABLE)

    def apply_parameters(self, changes: dict) -> None:
        """A `ros2 param set` (node_params): the core takes the new BridgeConfig, or ValueError says why not."""
        p = {**self.parameters, **changes}
        self.core.reconfigure(bridge_config(p))
        self.parameters = p

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_pose(self, i, msg):
        pose = self.poses.read(i, msg, self.now())
        if pose is not None:
            self.core.on_pose(i, *pose)

    def check_cmd_vel_subscribers(self) -> list[str]:
        """Robots whose cmd_vel topic has a subscriber of the other twist type (a base that takes Twist
        while the bridge sends TwistStamped gets nothing): warned once each, and reported in /diagnostics."""
        problems = []
        for i, pub in self.cmd_pubs.items():
            others = sorted({info.topic_type for info in self.get_subscriptions_info_by_topic(pub.topic_name)}
                            - {self.cmd_vel_type_name})
            if others and self.foreign_cmd_vel.get(i) != others:
                self.get_logger().warn(
                    f'{pub.topic_name} has subscribers of type {", ".join(others)} but the bridge publishes '
                    f'{self.cmd_vel_type_name}: that base gets no commands (set enable_stamped_cmd_vel '
                    f'{"false" if self.cmd_vel_type is TwistStamped else "true"} for it)')
            self.foreign_cmd_vel[i] = others
            if others:
                problems.append(f'robot_{i}')
        return problems

    def on_offset(self, i, msg):
        self.send(self.core.on_offset(i, self.now(), msg.twist.linear.x, msg.twist.linear.y))

    def on_goals(self, msg):
        check = self.core.set_goals([(pose.position.x, pose.position.y) for pose in msg.poses])
        check.log(self.get_logger(), len(msg.poses), len(self.core.goals))

    def on_tick(self):
        self.send(self.core.tick(self.now()))

    def on_control(self):
        ids, obs = self.core.observations(self.now())
        spec = observation_spec(self.core.world)   # the label tells each policy which observation it gets
        for i, row in zip(ids, obs):
            msg = Float32MultiArray()
            msg.layout.dim = [MultiArrayDimension(label=spec, size=len(row), stride=len(row))]
            msg.data = array.array('f', row.tobytes())
            self.obs_pubs[i].publish(msg)
        completion = self.core.completion()
        if completion is not None and self.completion_pub is not None:
            self.completion_pub.publish(Float32(data=completion))

    def send(self, commands):
        stamp = self.get_clock().now().to_msg()
        for c in commands:
            if isinstance(c, TargetCommand):
                msg = PointStamped()
                msg.header.stamp, msg.header.frame_id = stamp, self.frame_id
                msg.point.x, msg.point.y = c.x, c.y
                self.target_pubs[c.robot].publish(msg)
            else:
                msg = self.cmd_vel_type()
                twist = msg
                if self.cmd_vel_type is TwistStamped:   # REP 105: in the robot's body frame
                    msg.header.stamp, msg.header.frame_id = stamp, f'robot_{c.robot}/base_link'
                    twist = msg.twist
                twist.linear.x, twist.angular.z = c.linear, c.angular
                self.cmd_pubs[c.robot].publish(msg)
            if c.reason.startswith('watchdog'):
                self.get_logger().warn(f'robot_{c.robot} halted: {c.reason}')

    def on_diagnostics(self):
        s = self.core.status(self.now())
        problems = []
        if s['stale']:
            problems.append('halted by watchdog: ' + ', '.join(f'{k} ({v})' for k, v in s['stale'].items()))
        mismatch = goal_count_warning(len(self.core.goals), self.core.cfg.robots)
        problems += [mismatch] if mismatch else []
        if self.core.goal_problem:
            problems.append(f'last goal set: {self.core.goal_problem}')
        foreign = self.check_cmd_vel_subscribers()
        if foreign:
            problems.append(f'cmd_vel of {", ".join(foreign)} subscribed with another type than '
                            f'{self.cmd_vel_type_name}')
        dropped, self.reported_wrong_frame = self.poses.wrong_frame - self.reported_wrong_frame, self.poses.wrong_frame
        if dropped:
            problems.append(f'{dropped} poses dropped since the last report: not in frame {self.frame_id}')
        completion = self.core.completion()
        values = {k: v for k, v in s.items() if k != 'stale'}
        values['completion'] = 'n/a' if completion is None else f'{completion:.3f}'
        values['stale_robots'] = ','.join(s['stale'])
        values.update(wrong_frame_poses=self.poses.wrong_frame, poses_dated_by_arrival=self.poses.dated_by_arrival)
        status = diagnostics.status('lgpf_robot_bridge', diagnostics.WARN if problems else diagnostics.OK,
                                    '; '.join(problems) or f"{s['tracked']}/{s['robots']} robots tracked", values,
                                    hardware_id=self.get_fully_qualified_name())
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [status]))


def main(args=None):
    run_nodes('bridge_node', lambda: [BridgeNode()], args=args)


if __name__ == '__main__':
    main()
