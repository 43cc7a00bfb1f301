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

from lgpf_robot_bridge.core import BridgeConfig, BridgeCore, TargetCommand
from lgpf_sim.node_runner import run_nodes

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def yaw_of(q) -> float:
    """Heading of a planar orientation quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class BridgeNode(Node):

    def __init__(self, **node_options):
        super().__init__('bridge_node', **node_options)   # node_options: rclpy Node keywords (parameter_overrides)
        defaults = BridgeConfig()
        core_names = list(BridgeConfig.__dataclass_fields__)
        for name in core_names:
            self.declare_parameter(name, getattr(defaults, name))
        self.declare_parameter('control_rate', 10.0)
        self.declare_parameter('tick_rate', 100.0)
        self.declare_parameter('diagnostics_period', 1.0)
        self.declare_parameter('frame_id', 'world')
        p = {name: self.get_parameter(name).value
             for name in core_names + ['control_rate', 'tick_rate', 'diagnostics_period', 'frame_id']}
        for name in ('control_rate', 'tick_rate', 'diagnostics_period'):
            if not p[name] > 0:
                raise ValueError(f'{name} must be > 0, got {p[name]!r}')
        self.core = BridgeCore(BridgeConfig(**{k: p[k] for k in core_names}))
        self.frame_id = p['frame_id']
        cfg = self.core.cfg

        self.target_pubs, self.cmd_pubs, self.obs_pubs = [], [], []
        for i in range(cfg.robots):
            ns = f'/robot_{i}'
            self.create_subscription(PoseStamped, ns + '/pose', lambda m, i=i: self.on_pose(i, m), BEST_EFFORT)
            self.create_subscription(TwistStamped, ns + '/velocity_offset',
                                     lambda m, i=i: self.on_offset(i, m), BEST_EFFORT)
            self.obs_pubs.append(self.create_publisher(Float32MultiArray, ns + '/observation', BEST_EFFORT))
            if cfg.mode == 'target_position':
                self.target_pubs.append(self.create_publisher(PointStamped, ns + '/target_position', RELIABLE))
            else:
                self.cmd_pubs.append(self.create_publisher(TwistStamped, ns + '/cmd_vel', RELIABLE))
        self.create_subscription(PoseArray, '/lgpf/goals', self.on_goals, LATCHED)
        self.completion_pub = self.create_publisher(Float32, '/lgpf/completion', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_timer(1.0 / p['control_rate'], self.on_control)
        self.create_timer(1.0 / p['tick_rate'], self.on_tick)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics)
        self.get_logger().info(
            f'bridging {cfg.robots} robots in {cfg.mode} mode: gain {cfg.gain}, halt after {cfg.halt_after} s')

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_pose(self, i, msg):
        p = msg.pose.position
        self.core.on_pose(i, self.now(), p.x, p.y, yaw_of(msg.pose.orientation))

    def on_offset(self, i, msg):
        self.send(self.core.on_offset(i, self.now(), msg.twist.linear.x, msg.twist.linear.y))

    def on_goals(self, msg):
        self.core.set_goals([(pose.position.x, pose.position.y) for pose in msg.poses])
        self.get_logger().info(f'following {len(self.core.goals)} goals')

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
        status.level = DiagnosticStatus.WARN if s['stale'] else DiagnosticStatus.OK
        status.message = ('halted by watchdog: ' + ', '.join(f'{k} ({v})' for k, v in s['stale'].items())
                          if s['stale'] else f"{s['tracked']}/{s['robots']} robots tracked")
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
