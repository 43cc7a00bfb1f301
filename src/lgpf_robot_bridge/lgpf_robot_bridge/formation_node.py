"""formation_node: the base host's view of the swarm when each robot runs its own bridge
(docs/DEPLOYMENT.md). It reads every tracked pose (robot_<i>/pose, from the tracking system or the
sim node standing in for it) and the goals, and publishes /lgpf/completion (what a chained prompt steps
on) and its health on /diagnostics. It commands no robot: the tracking half of the bridge
(lgpf_robot_bridge.core.BridgeCore: the same pose checks, goal-set checks and completion rule).
"""
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.node import Node
from std_msgs.msg import Float32

from lgpf_robot_bridge.bridge_node import PoseReader
from lgpf_robot_bridge.core import BridgeConfig, BridgeCore
from lgpf_robot_bridge.parameters import parameter_table as bridge_parameters
from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters
from lgpf_ros.node_runner import run_nodes
from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE
from lgpf_sim.node.swarm_parameters import swarm_table, world_config


def parameter_table() -> dict[str, Param]:
    """The swarm (config/swarm.yaml) and the tracking timeouts it shares with the bridge (config/bridge.yaml)."""
    d = BridgeConfig()
    positive = dict(low=0.0, low_open=True)
    return {
        **swarm_table('robots', 'half_width', 'radius'),
        'pose_timeout': Param(d.pose_timeout, 'a robot whose last pose is older than this (s) counts as untracked',
                              **positive),
        'control_rate': Param(10.0, 'Hz of /lgpf/completion', **positive),
        'diagnostics_period': Param(1.0, 's between health reports on /diagnostics', **positive),
        **{name: bridge_parameters()[name] for name in ('frame_id', 'stamp_tolerance')},   # the bridge's pose rules
    }


class FormationNode(Node):

    def __init__(self, **node_options):
        super().__init__('formation_node', **node_options)
        p = declare_parameters(self, parameter_table())
        self.core = BridgeCore(BridgeConfig(robots=p['robots'], world=world_config(p), pose_timeout=p['pose_timeout'],
                                            assist=False))
        for i in range(p['robots']):
            self.create_subscription(PoseStamped, f'robot_{i}/pose', lambda m, i=i: self.on_pose(i, m), BEST_EFFORT)
        self.create_subscription(PoseArray, 'lgpf/goals', self.on_goals, LATCHED)
        self.poses = PoseReader(self, p['frame_id'], p['stamp_tolerance'])
        self.completion_pub = self.create_publisher(Float32, 'lgpf/completion', RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', RELIABLE)
        self.create_timer(1.0 / p['control_rate'], self.on_control)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_pose(self, i, msg):
        pose = self.poses.read(i, msg, self.now())
        if pose is not None:
            self.core.on_pose(i, *pose)

    def on_goals(self, msg):
        check = self.core.set_goals([(pose.position.x, pose.position.y) for pose in msg.poses])
        if check.problem:
            self.get_logger().warn(check.log_line(len(msg.poses), len(self.core.goals)))

    def on_control(self):
        completion = self.core.completion()
        if completion is not None:
            self.completion_pub.publish(Float32(data=completion))

    def on_diagnostics(self):
        robots = self.core.robots
        untracked = [f'robot_{i}' for i in self.core.untracked(self.now())]
        completion = self.core.completion()
        message = (f'no fresh pose from {", ".join(untracked)}' if untracked
                   else f'{len(robots)}/{len(robots)} robots tracked')
        values = {'robots': len(robots), 'untracked': ','.join(untracked), 'goals': len(self.core.goals),
                  'completion': 'n/a' if completion is None else f'{completion:.3f}'}
        status = diagnostics.status('lgpf_formation', diagnostics.WARN if untracked else diagnostics.OK, message,
                                    values, hardware_id=self.get_fully_qualified_name())
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [status]))


def main(args=None):
    run_nodes('formation_node', lambda: [FormationNode()], args=args)


if __name__ == '__main__':
    main()
