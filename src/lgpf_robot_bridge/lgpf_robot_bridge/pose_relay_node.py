"""pose_relay: the base host's node that sends each robot's host only what its bridge needs of the swarm
(docs/DEPLOYMENT.md, the bandwidth budget): robot_<i>/neighbours, one table a frame with robot i's own
pose and the poses of the robots within its sensing radius (plus reach_margin), each with its age and
whether its policy still speaks (lgpf_robot_bridge.relay). It reads every robot_<j>/pose (the tracker's,
on the base) and every robot_<j>/velocity_offset; one-robot bridges with poses_from: relay read it.
"""
import array
import math

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from std_msgs.msg import Float32MultiArray, MultiArrayDimension

from lgpf_robot_bridge.bridge_node import PoseReader
from lgpf_robot_bridge.core import BridgeConfig
from lgpf_robot_bridge.parameters import parameter_table as bridge_parameters
from lgpf_robot_bridge.relay import COLUMNS, LABEL, PoseRelay, RelayConfig
from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters
from lgpf_ros.node_runner import run_nodes
from lgpf_ros.qos import BEST_EFFORT, RELIABLE
from lgpf_sim.node.swarm_parameters import swarm_table, world_config
from lgpf_sim.world.observation_kinds import kind_of

POSITIVE = dict(low=0.0, low_open=True)


def parameter_table() -> dict[str, Param]:
    """The swarm's robots and observation world, the relay's rate and margin, and the bridge's pose rules."""
    bridge = bridge_parameters()
    return {
        **swarm_table('robots', 'half_width', 'radius', 'k_nearest', 'observation', 'sensing_radius'),
        'relay_rate': Param(10.0, 'Hz of robot_<i>/neighbours (the policy step: each bridge observes at 10 Hz)',
                            **POSITIVE),
        'reach_margin': Param(0.5, 'm beyond the sensing radius a robot still gets (robots move between frames)',
                              low=0.0),
        **{name: bridge[name] for name in ('pose_timeout', 'command_timeout', 'frame_id', 'stamp_tolerance',
                                           'diagnostics_period')},
    }


def reach_of(world, margin: float) -> float:
    """How far from a robot the others it gets may be: its sensing radius + margin for a sensed
    observation, every robot (inf) for the paper's, whose k nearest robots may be anywhere."""
    return world.sensing_radius + margin if kind_of(world.observation).sensed else math.inf


class PoseRelayNode(Node):

    def __init__(self, **node_options):
        super().__init__('pose_relay', **node_options)
        p = declare_parameters(self, parameter_table())
        BridgeConfig(pose_timeout=p['pose_timeout'], command_timeout=p['command_timeout'])   # the bridge's checks
        self.reach = reach_of(world_config(p), p['reach_margin'])
        self.relay = PoseRelay(RelayConfig(p['robots'], self.reach, p['pose_timeout'], p['command_timeout']))
        self.poses = PoseReader(self, p['frame_id'], p['stamp_tolerance'])
        self.pubs = []
        for i in range(p['robots']):
            ns = f'robot_{i}'
            self.create_subscription(PoseStamped, ns + '/pose', lambda m, i=i: self.on_pose(i, m), BEST_EFFORT)
            self.create_subscription(TwistStamped, ns + '/velocity_offset',
                                     lambda m, i=i: self.relay.on_offset(i, self.now()), BEST_EFFORT)
            self.pubs.append(self.create_publisher(Float32MultiArray, ns + '/neighbours', BEST_EFFORT))
        self.sent = self.rows_sent = 0
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', RELIABLE)
        self.create_timer(1.0 / p['relay_rate'], self.on_relay)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics)
        self.get_logger().info(f"relaying to {p['robots']} robots at {p['relay_rate']:g} Hz, each the robots "
                               f"within {self.reach:g} m")

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_pose(self, i, msg):
        pose = self.poses.read(i, msg, self.now())
        if pose is not None:
            self.relay.on_pose(i, *pose)

    def on_relay(self):
        for i, rows in self.relay.rows(self.now()).items():
            msg = Float32MultiArray()
            msg.layout.dim = [MultiArrayDimension(label='robots', size=len(rows), stride=rows.size),
                              MultiArrayDimension(label=LABEL, size=len(COLUMNS), stride=len(COLUMNS))]
            msg.data = array.array('f', rows.tobytes())
            self.pubs[i].publish(msg)
            self.sent += 1
            self.rows_sent += len(rows)

    def on_diagnostics(self):
        tracked = int((self.now() - self.relay.pose_time <= self.relay.cfg.pose_timeout).sum())
        values = {'robots': self.relay.cfg.robots, 'tracked': tracked, 'reach': f'{self.reach:g}',
                  'messages_sent': self.sent, 'mean_rows': f'{self.rows_sent / max(self.sent, 1):.1f}'}
        status = diagnostics.status('lgpf_pose_relay', diagnostics.OK, f'{tracked}/{self.relay.cfg.robots} robots '
                                    'relayed', values, hardware_id=self.get_fully_qualified_name())
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [status]))


def main(args=None):
    run_nodes('pose_relay', lambda: [PoseRelayNode()], args=args)


if __name__ == '__main__':
    main()
