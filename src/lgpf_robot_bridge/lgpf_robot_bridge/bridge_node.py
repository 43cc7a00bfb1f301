"""ROS 2 node of the robot bridge: tracked poses + policy velocity offsets -> position targets (or
cmd_vel) with the 0.1 s halt, observations and completion from the tracked poses.

Only message and parameter translation lives here; the work is lgpf_robot_bridge.core.BridgeCore.
"""
import array
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32, Float32MultiArray, MultiArrayDimension

from lgpf_robot_bridge.core import MODES, BridgeConfig, BridgeCore, TargetCommand
from lgpf_sim.world.goal_sets import goal_count_warning
from lgpf_ros.node_params import Param, declare_parameters, field_docs
from lgpf_ros.node_runner import run_nodes

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def yaw_of(q) -> float:
    """Heading of a planar orientation quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def parameter_table() -> dict[str, Param]:
    """The bridge's parameters (config/swarm.yaml and config/bridge.yaml): BridgeConfig's fields, which
    change live (the core is reconfigured), and the node's rates, which are fixed at start."""
    defaults, doc = BridgeConfig(), field_docs(BridgeConfig)
    positive = dict(low=0.0, low_open=True)
    bounds = {'robots': dict(low=1), 'k_nearest': dict(low=1), 'halt_after': dict(low=0.0),
              'assist_patience': dict(low=0.0), 'velocity_smoothing': dict(low=0.0, low_open=True, high=1.0),
              'mode': dict(choices=MODES), 'heading_tolerance': dict(low=0.0), 'arrive_tolerance': dict(low=0.0)}
    # mode is fixed: a velocity base switched to position targets mid-motion would keep its last cmd_vel
    fixed = ('robots', 'half_width', 'radius', 'k_nearest', 'mode')
    table = {}
    for name in BridgeConfig.__dataclass_fields__:
        default = getattr(defaults, name)
        limits = bounds.get(name, positive if isinstance(default, float) else {})
        table[name] = Param(default, doc.get(name, name.replace('_', ' ')), dynamic=name not in fixed, **limits)
    table.update({
        'control_rate': Param(10.0, 'Hz of observations and completion (the policy step)', **positive),
        'tick_rate': Param(100.0, 'Hz of halts, watchdog and cmd_vel updates', **positive),
        'diagnostics_period': Param(1.0, 'wall s between health reports on /diagnostics', **positive),
        'frame_id': Param('world', 'frame of the position targets'),
    })
    return table


class BridgeNode(Node):

    def __init__(self, **node_options):
        super().__init__('bridge_node', **node_options)   # node_options: rclpy Node keywords (parameter_overrides)
        p = declare_parameters(self, parameter_table(), self.apply_parameters)
        self.parameters = p
        self.core = BridgeCore(BridgeConfig(**{k: p[k] for k in BridgeConfig.__dataclass_fields__}))
        self.frame_id = p['frame_id']
        cfg = self.core.cfg

        self.target_pubs, self.cmd_pubs, self.obs_pubs = {}, {}, []
        for i in range(cfg.robots):
            ns = f'robot_{i}'
            self.create_subscription(PoseStamped, ns + '/pose', lambda m, i=i: self.on_pose(i, m), BEST_EFFORT)
            self.create_subscription(TwistStamped, ns + '/velocity_offset',
                                     lambda m, i=i: self.on_offset(i, m), BEST_EFFORT)
            self.obs_pubs.append(self.create_publisher(Float32MultiArray, ns + '/observation', BEST_EFFORT))
        self.create_command_publishers(cfg.mode)
        self.create_subscription(PoseArray, 'lgpf/goals', self.on_goals, LATCHED)
        self.completion_pub = self.create_publisher(Float32, 'lgpf/completion', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', RELIABLE)
        self.create_timer(1.0 / p['control_rate'], self.on_control)
        self.create_timer(1.0 / p['tick_rate'], self.on_tick)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics)
        self.get_logger().info(
            f'bridging {cfg.robots} robots in {cfg.mode} mode: gain {cfg.gain}, halt after {cfg.halt_after} s')

    def create_command_publishers(self, mode):
        pubs, kind, topic = ((self.target_pubs, PointStamped, 'target_position') if mode == 'target_position'
                             else (self.cmd_pubs, TwistStamped, 'cmd_vel'))
        for i in range(self.core.cfg.robots):
            pubs[i] = self.create_publisher(kind, f'robot_{i}/{topic}', RELIABLE)

    def apply_parameters(self, changes: dict) -> None:
        """A `ros2 param set` (node_params): the core takes the new BridgeConfig, or ValueError says why not."""
        p = {**self.parameters, **changes}
        self.core.reconfigure(BridgeConfig(**{k: p[k] for k in BridgeConfig.__dataclass_fields__}))
        self.parameters = p

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_pose(self, i, msg):
        p = msg.pose.position
        self.core.on_pose(i, self.now(), p.x, p.y, yaw_of(msg.pose.orientation))

    def on_offset(self, i, msg):
        self.send(self.core.on_offset(i, self.now(), msg.twist.linear.x, msg.twist.linear.y))

    def on_goals(self, msg):
        check = self.core.set_goals([(pose.position.x, pose.position.y) for pose in msg.poses])
        line = check.log_line(len(msg.poses), len(self.core.goals))
        if check.problem:   # (rclpy: one call site, one severity)
            self.get_logger().warn(line)
        else:
            self.get_logger().info(line)

    def on_tick(self):
        self.send(self.core.tick(self.now()))

    def on_control(self):
        ids, obs = self.core.observations(self.now())
        for i, row in zip(ids, obs):
            msg = Float32MultiArray()
            msg.layout.dim = [MultiArrayDimension(label='observation', size=len(row), stride=len(row))]
            msg.data = array.array('f', row.tobytes())
            self.obs_pubs[i].publish(msg)
        completion = self.core.completion()
        if completion is not None:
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
                msg = TwistStamped()
                msg.header.stamp, msg.header.frame_id = stamp, f'robot_{c.robot}'
                msg.twist.linear.x, msg.twist.angular.z = c.linear, c.angular
                self.cmd_pubs[c.robot].publish(msg)
            if c.reason.startswith('watchdog'):
                self.get_logger().warn(f'robot_{c.robot} halted: {c.reason}')

    def on_diagnostics(self):
        s = self.core.status(self.now())
        status = DiagnosticStatus(name='lgpf_robot_bridge', hardware_id='bridge_node')
        problems = []
        if s['stale']:
            problems.append('halted by watchdog: ' + ', '.join(f'{k} ({v})' for k, v in s['stale'].items()))
        mismatch = goal_count_warning(len(self.core.goals), self.core.cfg.robots)
        problems += [mismatch] if mismatch else []
        if self.core.goal_problem:
            problems.append(f'last goal set: {self.core.goal_problem}')
        status.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        status.message = '; '.join(problems) or f"{s['tracked']}/{s['robots']} robots tracked"
        completion = self.core.completion()
        values = {k: v for k, v in s.items() if k != 'stale'}
        values['completion'] = 'n/a' if completion is None else f'{completion:.3f}'
        values['stale_robots'] = ','.join(s['stale'])
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)


def main(args=None):
    run_nodes('bridge_node', lambda: [BridgeNode()], args=args)


if __name__ == '__main__':
    main()
