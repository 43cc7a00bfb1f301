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
from lgpf_sim.config import WorldConfig
from lgpf_sim.node_params import Param, declare_parameters, field_docs
from lgpf_sim.node_runner import run_nodes

ACTIONS = ('sampled', 'deterministic')
BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def world_and_checkpoint_table() -> dict[str, Param]:
    """The parameters every policy node and the container read (config/swarm.yaml, config/policy.yaml)."""
    world, doc = WorldConfig(), field_docs(WorldConfig)
    return {
        'checkpoint': Param('', "a shipped checkpoint name or a path to a .npz; '' = the shipped PIC actor "
                                "trained nearest to robots"),
        'robots': Param(10, 'K: robots in the swarm (config/swarm.yaml)', low=1),
        'half_width': Param(world.half_width, doc['half_width'], low=0.0, low_open=True),
        'radius': Param(world.radius, doc['radius'], low=0.0, low_open=True),
        'k_nearest': Param(world.k_nearest, doc['k_nearest'], low=1),
        'diagnostics_period': Param(1.0, 'wall s between health reports on /diagnostics', low=0.0, low_open=True),
    }


def load_configured_actor(node: Node):
    """The actor named by the 'checkpoint' parameter ('' = the shipped PIC actor trained nearest to
    'robots'), checked against the world parameters (raises CheckpointError / CheckpointMismatch)."""
    name = node.parameters['checkpoint']
    if not name:
        try:
            name = default_checkpoint(node.parameters['robots'])
        except CheckpointError as e:
            raise CheckpointError(f'{e}; set the parameter checkpoint:=<name or path to .npz>') from None
    world = {k: node.parameters[k] for k in ('half_width', 'radius', 'k_nearest')}
    return load_actor(name, cfg=world)


class PolicyNode(Node):
    """One robot's decentralized policy."""

    def __init__(self, actor=None, robot_id=None, **kwargs):
        overrides = [] if robot_id is None else [Parameter('robot_id', value=int(robot_id))]
        super().__init__('policy' if robot_id is None else f'policy_{robot_id}',
                         parameter_overrides=overrides, **kwargs)
        self.parameters = declare_parameters(self, {
            'robot_id': Param(-1, 'this robot: robot_<robot_id> (>= 0)', low=-1),
            'action': Param('sampled', 'sampled (the Gumbel-softmax policy as trained) or deterministic (softmax)',
                            choices=ACTIONS, dynamic=True),
            'seed': Param(-1, 'sampled: this robot draws from seed + robot_id; -1 = fresh entropy', low=-1,
                          dynamic=True),
            **world_and_checkpoint_table(),
        }, self.apply_parameters)
        self.robot_id = self.parameters['robot_id']
        if self.robot_id < 0:
            raise ValueError('robot_id must be set to the robot index >= 0 (--ros-args -p robot_id:=3)')
        self.set_action(self.parameters['action'], self.parameters['seed'])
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
            self.create_timer(self.parameters['diagnostics_period'], self.on_diagnostics)
            self.get_logger().info(f'robot_{self.robot_id}: {self.actor}')

    def set_action(self, action: str, seed: int) -> None:
        # sampled: the Gumbel-softmax policy as trained (its noise breaks ties between two robots
        # heading for one goal and moves robots parked just outside a goal); seed -1 = fresh entropy
        self.rng = None if action == 'deterministic' else np.random.default_rng(
            None if seed < 0 else seed + self.robot_id)

    def apply_parameters(self, changes: dict) -> None:
        self.parameters = {**self.parameters, **changes}
        self.set_action(self.parameters['action'], self.parameters['seed'])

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
        if not np.all(np.isfinite(u)):
            self.rejected += 1
            self.last_error = 'the actor answered a non-finite offset; nothing sent'
            return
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
        self.parameters = declare_parameters(self, {
            'robot_ids': Param(None, 'the robots hosted here; unset = 0 .. robots-1'),
            **world_and_checkpoint_table(),
        })
        ids = [int(i) for i in self.parameters['robot_ids']]
        robots = self.parameters['robots']
        self.robot_ids = ids or list(range(robots))
        if not self.robot_ids or min(self.robot_ids) < 0 or any(i != int(i) for i in self.parameters['robot_ids']):
            raise ValueError(f'robots must be >= 1 and robot_ids whole numbers >= 0, got robots={robots}, '
                             f'robot_ids={self.parameters["robot_ids"]}')
        self.actor = load_configured_actor(self)
        self.policies = []
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_timer(self.parameters['diagnostics_period'], self.on_diagnostics)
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
