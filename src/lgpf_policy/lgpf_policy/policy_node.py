"""ROS 2 policy node: /robot_<i>/observation -> shipped actor (numpy) -> /robot_<i>/velocity_offset.

`policy_node` runs one robot's policy per process (the deployment default); `policy_container`
hosts K policy nodes in one process and one executor, sharing one loaded actor (for simulation).
No torch at run time: lgpf_policy.checkpoint.load_actor is numpy only.
"""
import math
import os
import re
import sys
import time

# one BLAS thread, set before numpy loads its BLAS (this module is the policy executables' first numpy import):
# a container answers K small observations per turn on one executor thread, where OpenBLAS's own threads
# only wait for one another (a [100, 47] batch: 0.5 ms on one thread, 20 ms on its default threads on 2 busy cores)
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time_source import TimeSource
from std_msgs.msg import Float32MultiArray

from lgpf_policy.checkpoint import CheckpointError, default_checkpoint, load_actor
from lgpf_sim.node.swarm_parameters import OBSERVATION_WORLD, swarm_table, world_config
from lgpf_sim.node.wire import read_float32_multiarray, twist_stamped_payload
from lgpf_sim.world.config import SHIPPED_FOR_ROBOTS, SHIPPED_SENSING, observation_kind
from lgpf_sim.world.observation_kinds import SPECS
from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters
from lgpf_ros.node_runner import EXECUTOR_PARAM, run_nodes
from lgpf_ros.qos import BEST_EFFORT, RELIABLE

ACTIONS = ('auto', 'sampled', 'deterministic')


def action_table() -> dict[str, Param]:
    """How a policy acts; both change live (on a container: for every robot it hosts)."""
    return {
        'action': Param('auto', "auto (the checkpoint's own action mode), sampled (the Gumbel-softmax policy, "
                        "as MADDPG trains it) or deterministic (softmax)", choices=ACTIONS, dynamic=True),
        'seed': Param(-1, 'sampled: robot i draws from seed + i; -1 = fresh entropy', low=-1, dynamic=True),
    }


def world_and_checkpoint_table() -> dict[str, Param]:
    """The parameters every policy node and the container read: the checkpoint (config/policy.yaml) and the
    swarm's robots and observation world (config/swarm.yaml) it is checked against."""
    return {
        'checkpoint': Param('', "a shipped checkpoint name or a path to a .npz; '' = the shipped actor for robots "
                                "and the observation (observation '': K = 1-6 imitation_assigned_small, 7-100 "
                                "imitation_assigned, 101+ imitation_claims; paper: PIC trained nearest to robots)"),
        **swarm_table('robots', *OBSERVATION_WORLD),
        'diagnostics_period': Param(1.0, 'wall s between health reports on /diagnostics', low=0.0, low_open=True),
    }


def load_configured_actor(node: Node):
    """The actor named by the 'checkpoint' parameter ('' = the shipped actor for 'robots' of the observation's
    family, lgpf_policy.checkpoint.default_checkpoint), checked against the world parameters; a named actor
    with the observation left '' (the sensing radius 0) reads its own (raises CheckpointError /
    CheckpointMismatch; ValueError where they describe no world)."""
    name, values = node.parameters['checkpoint'], dict(node.parameters)
    if not name:
        try:
            name = default_checkpoint(values['robots'], observation=values['observation'])
        except CheckpointError as e:
            raise CheckpointError(f'{e}; set the parameter checkpoint:=<name or path to .npz>') from None
    actor = load_actor(name)
    if values['observation'] == SHIPPED_FOR_ROBOTS:   # the actor's own (the default one's is the K's)
        values['observation'] = observation_kind(actor.observation)
    if values['sensing_radius'] == SHIPPED_SENSING and 'sensing_radius' in actor.spec:   # likewise
        values['sensing_radius'] = float(actor.spec['sensing_radius'])
    actor.check_compatible(world_config(values))
    return actor


class PolicyNode(Node):
    """One robot's decentralized policy."""

    def __init__(self, actor=None, robot_id=None, namespace=None, name='policy', batch=None, time_source=None,
                 **kwargs):
        """robot_id and namespace: where this node lives (robot_node_place; namespace None with a robot_id:
        /robot_<robot_id>); both None: the command line's. batch: an ObservationBatch (a container's) that
        answers this node's observations together with the other hosted nodes'; None: each on arrival.
        time_source: a TimeSource (a container's) that drives this node's clock, so that with use_sim_time
        the K hosted nodes share one /clock subscription; None: the node's own."""
        self.batch = batch
        overrides = [] if robot_id is None else [Parameter('robot_id', value=int(robot_id))]
        if time_source is not None:
            overrides.append(Parameter('use_sim_time', value=False))   # no /clock subscription of its own
        if namespace is None and robot_id is not None:
            namespace = f'/robot_{int(robot_id)}'
        # a node-local remap wins over the process-wide one, so K hosted nodes of one process each
        # get their own full name (/robot_<i>/policy), whatever __ns or __node the process was given
        cli = [] if namespace is None else ['--ros-args', '-r', f'__ns:={namespace}', '-r', f'__node:={name}']
        super().__init__(name, parameter_overrides=overrides, cli_args=cli, **kwargs)
        if time_source is not None:
            time_source.attach_clock(self.get_clock())
        self.parameters = declare_parameters(self, {
            'robot_id': Param(-1, 'this robot: its index i >= 0 (the node is /robot_<i>/policy); -1, the default, means '
                                  'not given: i comes from the namespace robot_<i> (-r __ns:=/robot_3)', low=-1),
            **action_table(),
            **world_and_checkpoint_table(),
        }, self.apply_parameters)
        self.robot_id = self.parameters['robot_id']
        if self.robot_id < 0:
            raise ValueError('robot_id must be set to the robot index >= 0 (--ros-args -p robot_id:=3)')
        self.actor = actor if actor is not None else load_configured_actor(self)
        self.set_action(self.parameters['action'], self.parameters['seed'])
        self.pub = self.create_publisher(TwistStamped, 'velocity_offset', BEST_EFFORT)
        # serialized both ways (lgpf_sim.node.wire): the observation read from the message's bytes, the
        # offset written as bytes; no message objects
        self.create_subscription(Float32MultiArray, 'observation', self.on_observation, BEST_EFFORT, raw=True)
        self.answered = 0
        self.rejected = 0
        self.inference_s = 0.0
        self.last_error = ''
        if actor is None:  # a stand-alone node reports its own health
            self.diag_pub = self.create_publisher(DiagnosticArray, swarm_topic(self, 'diagnostics'), RELIABLE)
            self.create_timer(self.parameters['diagnostics_period'], self.on_diagnostics,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))   # wall s, also on sim time
            self.get_logger().info(f'robot_{self.robot_id}: {self.actor}')

    def set_action(self, action: str, seed: int) -> None:
        # sampled: the Gumbel-softmax policy as trained (its noise breaks ties between two robots
        # heading for one goal and moves robots parked just outside a goal); seed -1 = fresh entropy.
        # auto: what the checkpoint declares (an imitated actor is fitted on its softmax: deterministic)
        action = self.actor.action if action == 'auto' else action
        self.rng = None if action == 'deterministic' else np.random.default_rng(
            None if seed < 0 else seed + self.robot_id)

    def apply_parameters(self, changes: dict) -> None:
        self.parameters = {**self.parameters, **changes}
        self.set_action(self.parameters['action'], self.parameters['seed'])

    def on_observation(self, data: bytes):
        label, obs = read_float32_multiarray(data)
        if label in SPECS and label != self.actor.observation:
            self.rejected += 1
            self.last_error = (f'observation labelled {label} but the actor reads {self.actor.observation}; set '
                               f'the world parameter observation to match the checkpoint on every node')
            return
        if obs.shape[0] != self.actor.obs_dim or not np.all(np.isfinite(obs)):
            self.rejected += 1
            self.last_error = (f'observation with {obs.shape[0]} values (finite: {bool(np.all(np.isfinite(obs)))}); '
                               f'the actor needs {self.actor.obs_dim} finite values')
            return
        if self.batch is not None:
            self.batch.add(self, obs)
            return
        start = time.perf_counter()
        u = self.actor.offset(obs[None, :], self.rng)[0]
        self.inference_s += time.perf_counter() - start
        self.answer(u)

    def answer(self, u, stamp: tuple[int, int] | None = None) -> None:
        """Publishes the offset u [2] on velocity_offset (a non-finite one is refused), stamped now or, given,
        (sec, nanosec) of this node's clock."""
        x, y = float(u[0]), float(u[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            self.rejected += 1
            self.last_error = 'the actor answered a non-finite offset; nothing sent'
            return
        sec, nanosec = stamp if stamp is not None else self.get_clock().now().seconds_nanoseconds()
        self.pub.publish(twist_stamped_payload(sec, nanosec, 'world', x, y))
        self.answered += 1

    def status(self) -> DiagnosticStatus:
        mean_ms = 1e3 * self.inference_s / max(self.answered, 1)
        return diagnostics.status(f'lgpf_policy robot_{self.robot_id}',
                                  diagnostics.WARN if self.rejected else diagnostics.OK,
                                  self.last_error or f"answering with {self.actor.spec.get('name', 'actor')}",
                                  {'answered': self.answered, 'rejected': self.rejected,
                                   'mean_inference_ms': f'{mean_ms:.3f}'},
                                  hardware_id=self.get_fully_qualified_name())

    def on_diagnostics(self):
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [self.status()]))


class ObservationBatch:
    """The observations a container's hosted nodes received in one turn of its executor, answered
    together: one actor call for all of them where the robots act deterministically (a sampled robot
    draws its own noise from its own generator, so it keeps its own call), then each node publishes its
    own offset, all stamped with one reading of their clock (the container's one time source). The
    observations wait while more are ready to be read, never for one that has not come."""

    def __init__(self, actor):
        self.actor = actor
        self.nodes, self.rows = [], []
        self.received = 0          # observations added, ever
        self._seen = 0             # received at the end of the last turn
        self.rounds = 0            # rounds answered: every hosted node answered once since the round before
        self.answered_at = None    # time.monotonic() of the last answer
        self._round = set()        # the nodes answered in the round under way

    def add(self, node: 'PolicyNode', obs: np.ndarray) -> None:
        self.nodes.append(node)
        self.rows.append(obs)
        self.received += 1

    def after_turn(self, hosted: int) -> bool:
        """After an executor turn: answers the observations held when that turn read none (nothing more is
        ready) or when every one of the hosted nodes has one waiting. Returns whether some are held."""
        if self.nodes and (self.received == self._seen or len(self.nodes) >= hosted):
            answered = set(map(id, self.answer()))
            if answered & self._round:     # a node answers again: its next step began (an observation was lost)
                self._round.clear()
            self._round |= answered
            if len(self._round) >= hosted:
                self.rounds += 1
                self._round.clear()
        self._seen = self.received
        return bool(self.nodes)

    def answer(self) -> list:
        """Answers the held observations; returns the nodes answered."""
        nodes, rows = self.nodes, self.rows
        self.nodes, self.rows = [], []
        together = [i for i, node in enumerate(nodes) if node.rng is None]
        offsets = [None] * len(nodes)
        if together:
            start = time.perf_counter()
            u = self.actor.offset(np.stack([rows[i] for i in together]))
            share = (time.perf_counter() - start) / len(together)
            for i, ui in zip(together, u.tolist()):
                offsets[i] = ui
                nodes[i].inference_s += share
        stamp = nodes[0].get_clock().now().seconds_nanoseconds()
        for node, obs, u in zip(nodes, rows, offsets):
            if u is None:
                start = time.perf_counter()
                u = self.actor.offset(obs[None, :], node.rng)[0]
                node.inference_s += time.perf_counter() - start
            node.answer(u, stamp)
        self.answered_at = time.monotonic()
        return nodes


class PolicyContainer(Node):
    """Loads the actor once and reports the health of the K policy nodes it hosts."""

    def __init__(self):
        super().__init__('policy_container')
        # hosted nodes have no parameter services (one executor, K x 6 services): `ros2 param set
        # /policy_container action deterministic` sets it for all of them
        self.parameters = declare_parameters(self, {
            'robot_ids': Param(None, 'the robots hosted here; unset = 0 .. robots-1'),
            'executor': EXECUTOR_PARAM,
            **action_table(),
            **world_and_checkpoint_table(),
        }, self.apply_parameters)
        ids = [int(i) for i in self.parameters['robot_ids']]
        robots = self.parameters['robots']
        self.robot_ids = ids or list(range(robots))
        if (not self.robot_ids or min(self.robot_ids) < 0 or len(set(self.robot_ids)) != len(self.robot_ids)
                or any(i != int(i) for i in self.parameters['robot_ids'])):
            raise ValueError(f'robots must be >= 1 and robot_ids distinct whole numbers >= 0, got robots={robots}, '
                             f'robot_ids={self.parameters["robot_ids"]}')
        self.actor = load_configured_actor(self)
        self.batch = ObservationBatch(self.actor)
        self.policies = []
        self.diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics', RELIABLE)
        self.diagnostics_due_at = None     # time.monotonic() when a report waiting for the end of a round fell due
        self.create_timer(self.parameters['diagnostics_period'], self.on_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))   # wall s, also on sim time
        self.get_logger().info(f'hosting {len(self.robot_ids)} policy nodes with {self.actor}')

    def apply_parameters(self, changes: dict) -> None:
        for policy in self.policies:
            policy.apply_parameters(changes)
        self.parameters = {**self.parameters, **changes}

    def on_diagnostics(self):
        """The health report's timer: the report goes at once while no observations come; while they do, it waits
        for the end of a round (every hosted node answered), so that building K statuses (12 ms at K = 1000 here)
        falls between two steps instead of delaying a step's offsets. It waits half a period at most."""
        answered = self.batch.answered_at
        if answered is not None and time.monotonic() - answered < self.parameters['diagnostics_period']:
            self.diagnostics_due_at = self.diagnostics_due_at or time.monotonic()
        else:
            self.publish_diagnostics()

    def after_turn(self) -> bool:
        """After an executor turn: the batch's answer (ObservationBatch.after_turn), then a report that fell due, when
        that answer ended a round or it has waited half a period. Returns whether observations are held."""
        rounds = self.batch.rounds
        held = self.batch.after_turn(len(self.policies))
        due = self.diagnostics_due_at
        if due is not None and (self.batch.rounds != rounds
                                or time.monotonic() - due >= 0.5 * self.parameters['diagnostics_period']):
            self.publish_diagnostics()
        return held

    def publish_diagnostics(self):
        self.diagnostics_due_at = None
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [p.status() for p in self.policies]))


def swarm_topic(node: Node, name: str) -> str:
    """A swarm-level topic for a node in a robot namespace: <swarm namespace>/<name>, where the swarm
    namespace is the node's without its last robot_<i> part (/swarm_a/robot_3 -> /swarm_a/diagnostics)."""
    ns = node.get_namespace()
    if re.fullmatch(r'robot_\d+', ns.rsplit('/', 1)[-1]):
        ns = ns.rsplit('/', 1)[0]
    return f"{ns.rstrip('/')}/{name}"


def robot_node_place(namespace: str, robot_id: int) -> tuple[int, str]:
    """(robot_id, namespace) of a robot's node from the namespace it was started in and its robot_id
    parameter (-1: unset): `-r __ns:=/robot_3` implies robot 3, `-p robot_id:=3` implies /robot_3 (under the
    given namespace, e.g. /swarm_a/robot_3). ValueError when neither is given or they disagree."""
    if robot_id < -1:
        raise ValueError(f'robot_id must be a robot index >= 0 (or -1, the default: from the namespace), got {robot_id}')
    last = namespace.rsplit('/', 1)[-1]
    match = re.fullmatch(r'robot_(\d+)', last)
    if match:
        implied = int(match.group(1))
        if robot_id >= 0 and robot_id != implied:
            raise ValueError(f'robot_id {robot_id} disagrees with the namespace {namespace} (robot {implied})')
        return implied, namespace
    if robot_id < 0:
        raise ValueError('robot_id must be set to the robot index >= 0 (--ros-args -p robot_id:=3, or the '
                         'namespace: -r __ns:=/robot_3)')
    return robot_id, f"{namespace.rstrip('/')}/robot_{robot_id}"


def _policy_node():
    # where the command line puts this node, read by a short-lived node before the real one is built
    # (a node's namespace is fixed when it is created)
    probe = Node('policy', start_parameter_services=False, automatically_declare_parameters_from_overrides=True)
    try:
        name, namespace = probe.get_name(), probe.get_namespace()
        robot_id = probe.get_parameter('robot_id').value if probe.has_parameter('robot_id') else -1
    finally:
        probe.destroy_node()
    if isinstance(robot_id, bool) or not isinstance(robot_id, int):
        raise ValueError(f'robot_id must be an integer, got {robot_id!r}')
    robot_id, namespace = robot_node_place(namespace, robot_id)
    return PolicyNode(robot_id=robot_id, namespace=namespace, name=name)


def main(args=None):
    run_nodes('policy_node', lambda: [_policy_node()], start_up_errors=(CheckpointError,), args=args)


def _container_nodes():
    container = PolicyContainer()
    ns = container.get_namespace().rstrip('/')
    # hosted nodes skip parameter services: K x 6 services would slow every wait in one executor; and
    # their clocks follow one time source on the container, which follows its use_sim_time: with sim
    # time, one /clock subscription instead of K (at K = 1000, 10,000 clock callbacks a second)
    clock = TimeSource(node=container)
    container.policies = [PolicyNode(container.actor, i, namespace=f'{ns}/robot_{i}', batch=container.batch,
                                     time_source=clock, start_parameter_services=False)
                          for i in container.robot_ids]
    return [container, *container.policies]


def container_main(args=None):
    # K hosted nodes: the events executor (no wait set of K subscriptions rebuilt per turn), and the
    # observations of a turn answered together
    run_nodes('policy_container', _container_nodes, start_up_errors=(CheckpointError,), args=args,
              executor=lambda nodes: nodes[0].parameters['executor'], after_turn=lambda nodes: nodes[0].after_turn())


if __name__ == '__main__':
    # python -m lgpf_policy.policy_node [--container] [--ros-args ...] (for hosts without the install tree)
    if '--container' in sys.argv:
        sys.argv.remove('--container')
        container_main()
    else:
        main()
