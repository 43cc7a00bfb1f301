"""ROS 2 policy node: /robot_<i>/observation -> shipped actor (numpy) -> /robot_<i>/velocity_offset.

`policy_node` runs one robot's policy per process (the deployment default); `policy_container`
hosts K policy nodes in one process and one executor, sharing one loaded actor (for simulation).
No torch at run time: lgpf_policy.checkpoint.load_actor is numpy only.
"""
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32MultiArray

from lgpf_policy.checkpoint import CheckpointError, default_checkpoint, load_actor
from lgpf_sim.node_runner import run_nodes

ACTIONS = ('sampled', 'deterministic')
BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def declare_world_and_checkpoint(node: Node) -> None:
    node.declare_parameter('checkpoint', '')
    if not node.has_parameter('robots'):
        node.declare_parameter('robots', 10)
    node.declare_parameter('half_width', 3.0)
    node.declare_parameter('radius', 0.15)
    node.declare_parameter('k_nearest', 5)
    node.declare_parameter('diagnostics_period', 1.0)


def load_configured_actor(node: Node):
    """The actor named by the 'checkpoint' parameter ('' = the shipped PIC actor trained nearest to
    'robots'), checked against the world parameters (raises CheckpointError / CheckpointMismatch)."""
    name = node.get_parameter('checkpoint').value
    if not name:
        try:
            name = default_checkpoint(node.get_parameter('robots').value)
        except CheckpointError as e:
            raise CheckpointError(f'{e}; set the parameter checkpoint:=<name or path to .npz>') from None
    world = {k: node.get_parameter(k).value for k in ('half_width', 'radius', 'k_nearest')}
    return load_actor(name, cfg=world)


class PolicyNode(Node):
    """One robot's decentralized policy."""

    def __init__(self, actor=None, robot_id=None, **kwargs):
        overrides = [] if robot_id is None else [Parameter('robot_id', value=int(robot_id))]
        super().__init__('policy' if robot_id is None else f'policy_{robot_id}',
                         parameter_overrides=overrides, **kwargs)
        self.declare_parameter('robot_id', -1)
        self.declare_parameter('action', 'sampled')
        self.declare_parameter('seed', -1)
        declare_world_and_checkpoint(self)
        self.robot_id = self.get_parameter('robot_id').value
        if self.robot_id < 0:
            raise ValueError('robot_id must be set to the robot index >= 0 (--ros-args -p robot_id:=3)')
        action, seed = self.get_parameter('action').value, self.get_parameter('seed').value
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {', '.join(ACTIONS)}, got {action!r}")
        # sampled: the Gumbel-softmax policy as trained (its noise breaks ties between two robots
        # heading for one goal and moves robots parked just outside a goal); seed -1 = fresh entropy
        self.rng = None if action == 'deterministic' else np.random.default_rng(
            None if seed < 0 else seed + self.robot_id)
        self.actor = actor if actor is not None else load_configured_actor(self)
        ns = f'/robot_{self.robot_id}'
        self.pub = self.create_publisher(TwistStamped, ns + '/velocity_offset', BEST_EFFORT)
        self.create_subscription(Float32MultiArray, ns + '/observation', self.on_observation, BEST_EFFORT)
        self.answered = 0
        self.rejected = 0
        self.inference_s = 0.0
        self.last_error = ''
        if actor is None:  # a stand-alone node reports its own health
            self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
            self.create_timer(self.get_parameter('diagnostics_period').value, self.on_diagnostics)
            self.get_logger().info(f'robot_{self.robot_id}: {self.actor}')

    def on_observation(self, msg):
        obs = np.frombuffer(msg.data, dtype=np.float32) if len(msg.data) else np.zeros(0, np.float32)
        if obs.shape[0] != self.actor.obs_dim or not np.all(np.isfinite(obs)):
            self.rejected += 1
            self.last_error = (f'observation with {obs.shape[0]} values (finite: {bool(np.all(np.isfinite(obs)))}); '
                               f'the actor needs {self.actor.obs_dim} finite values')
            return
        start = time.perf_counter()
        u = self.actor.offset(obs[None, :], self.rng)[0]
        self.inference_s += time.perf_counter() - start
        out = TwistStamped()
        out.header.stamp = self.get_clock().now().to_msg()
        out.header.frame_id = 'world'
        out.twist.linear.x, out.twist.linear.y = float(u[0]), float(u[1])
        self.pub.publish(out)
        self.answered += 1

    def status(self) -> DiagnosticStatus:
        status = DiagnosticStatus(name=f'lgpf_policy robot_{self.robot_id}', hardware_id=self.get_name())
        status.level = DiagnosticStatus.WARN if self.rejected else DiagnosticStatus.OK
        status.message = self.last_error or f"answering with {self.actor.spec.get('name', 'actor')}"
        mean_ms = 1e3 * self.inference_s / max(self.answered, 1)
        status.values = [KeyValue(key='answered', value=str(self.answered)),
                         KeyValue(key='rejected', value=str(self.rejected)),
                         KeyValue(key='mean_inference_ms', value=f'{mean_ms:.3f}')]
        return status

    def on_diagnostics(self):
        msg = DiagnosticArray(status=[self.status()])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)


class PolicyContainer(Node):
    """Loads the actor once and reports the health of the K policy nodes it hosts."""

    def __init__(self):
        super().__init__('policy_container')
        self.declare_parameter('robots', 10)
        self.declare_parameter('robot_ids', Parameter.Type.INTEGER_ARRAY)
        declare_world_and_checkpoint(self)
        try:
            ids = list(self.get_parameter('robot_ids').value)
        except rclpy.exceptions.ParameterUninitializedException:
            ids = []
        robots = self.get_parameter('robots').value
        self.robot_ids = ids or list(range(robots))
        if not self.robot_ids or min(self.robot_ids) < 0:
            raise ValueError(f'robots must be >= 1 and robot_ids >= 0, got robots={robots}, robot_ids={ids}')
        self.actor = load_configured_actor(self)
        self.policies = []
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_timer(self.get_parameter('diagnostics_period').value, self.on_diagnostics)
        self.get_logger().info(f'hosting {len(self.robot_ids)} policy nodes with {self.actor}')

    def on_diagnostics(self):
        msg = DiagnosticArray(status=[p.status() for p in self.policies])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(msg)


def main(args=None):
    run_nodes('policy_node', lambda: [PolicyNode()], start_up_errors=(CheckpointError,), args=args)


def _container_nodes():
    container = PolicyContainer()
    # hosted nodes skip parameter services: K x 6 services would slow every wait in one executor
    container.policies = [PolicyNode(container.actor, i, start_parameter_services=False)
                          for i in container.robot_ids]
    return [container, *container.policies]


def container_main(args=None):
    run_nodes('policy_container', _container_nodes, start_up_errors=(CheckpointError,), args=args)


if __name__ == '__main__':
    # python -m lgpf_policy.policy_node [--container] [--ros-args ...] (for hosts without the install tree)
    if '--container' in sys.argv:
        sys.argv.remove('--container')
        container_main()
    else:
        main()
