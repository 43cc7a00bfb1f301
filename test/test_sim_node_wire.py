"""The serialized per-robot messages (lgpf_sim.node.wire) read as rclpy reads them, and rclpy's bytes read by
wire; a policy container answering a turn's observations together (ObservationBatch) answers as one node
answering each alone would."""
import array
import math

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float32MultiArray, MultiArrayDimension

from helpers import goal_seeking_actor
from lgpf_sim.node import wire

LABELS = ["", "a", "ab", "abc", "sensed/4", "sensed_claims/4x"]     # every padding after the label


def float_message(label, row):
    m = Float32MultiArray()
    m.layout.dim = [MultiArrayDimension(label=label, size=len(row), stride=len(row))]
    m.data = array.array("f", np.asarray(row, np.float32).tobytes())
    return m


@pytest.mark.parametrize("label", LABELS)
@pytest.mark.parametrize("d", [1, 2, 47])
def test_observation_payloads_are_the_messages_rclpy_reads(label, d):
    obs = np.random.default_rng(d).normal(size=(3, d)).astype(np.float32)
    payloads = wire.observation_payloads(obs, label)
    for i, data in enumerate(payloads):
        expected = float_message(label, obs[i])
        assert deserialize_message(data, Float32MultiArray) == expected
        assert len(data) == len(serialize_message(expected))
        got_label, got = wire.read_float32_multiarray(serialize_message(expected))
        assert got_label == label and np.array_equal(got, obs[i])


def test_read_float32_multiarray_without_dimensions_and_with_two():
    m = Float32MultiArray(data=[1.0, -2.5])
    assert wire.read_float32_multiarray(serialize_message(m))[0] == ""
    assert np.array_equal(wire.read_float32_multiarray(serialize_message(m))[1], [1.0, -2.5])
    m.layout.dim = [MultiArrayDimension(label="rows", size=1, stride=2), MultiArrayDimension(label="xy", size=2, stride=2)]
    m.layout.data_offset = 0
    label, values = wire.read_float32_multiarray(serialize_message(m))
    assert label == "rows" and np.array_equal(values, [1.0, -2.5])


@pytest.mark.parametrize("frame_id", ["", "w", "world", "world_frame", "abcdefg"])
def test_pose_and_twist_payloads_are_the_messages_rclpy_reads(frame_id):
    rng = np.random.default_rng(len(frame_id))
    pos, yaw = rng.normal(size=(4, 2)), rng.normal(size=4)
    for i, data in enumerate(wire.pose_payloads(7, 123456, frame_id, pos, yaw)):
        m = PoseStamped()
        m.header.stamp, m.header.frame_id = Time(sec=7, nanosec=123456), frame_id
        m.pose.position.x, m.pose.position.y = float(pos[i, 0]), float(pos[i, 1])
        m.pose.orientation.z, m.pose.orientation.w = math.sin(yaw[i] / 2), math.cos(yaw[i] / 2)
        assert deserialize_message(data, PoseStamped) == m
        assert wire.read_pose_xy(serialize_message(m)) == (m.pose.position.x, m.pose.position.y)
        assert wire.read_pose_stamped_xy(serialize_message(m)) == (7 + 123456e-9, m.pose.position.x, m.pose.position.y)
    t = TwistStamped()
    t.header.stamp, t.header.frame_id = Time(sec=3, nanosec=9), frame_id
    t.twist.linear.x, t.twist.linear.y = 0.25, -1.0
    assert deserialize_message(wire.twist_stamped_payload(3, 9, frame_id, 0.25, -1.0), TwistStamped) == t
    assert wire.read_twist_linear_xy(serialize_message(t)) == (0.25, -1.0)


@pytest.mark.parametrize("frame_id", ["", "w", "world", "world_frame", "abcdefg"])
@pytest.mark.parametrize("k", [0, 1, 5])
def test_the_pose_array_payload_is_the_message_rclpy_reads(frame_id, k):
    rng = np.random.default_rng(k + len(frame_id))
    pos, yaw = rng.normal(size=(k, 2)), rng.normal(size=k)
    m = PoseArray()
    m.header.stamp, m.header.frame_id = Time(sec=7, nanosec=123456), frame_id
    for (x, y), a in zip(pos, yaw):
        q = Pose()
        q.position.x, q.position.y = float(x), float(y)
        q.orientation.z, q.orientation.w = math.sin(a / 2), math.cos(a / 2)
        m.poses.append(q)
    data = wire.pose_array_payload(7, 123456, frame_id, pos, yaw)
    assert deserialize_message(data, PoseArray) == m
    assert len(data) == len(serialize_message(m))
    for raw in (data, serialize_message(m)):
        stamp, xy = wire.read_pose_array_xy(raw)
        assert stamp == 7 + 123456e-9 and np.array_equal(xy, pos.reshape(-1, 2))


# ---- the container's batch ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture(scope="module")
def actor(tmp_path_factory):
    from lgpf_policy.checkpoint import load_actor
    return load_actor(goal_seeking_actor(tmp_path_factory.mktemp("actor") / "actor"))


def hosted(actor, ids, batch):
    from lgpf_policy.policy_node import PolicyNode
    nodes = [PolicyNode(actor, i, batch=batch, start_parameter_services=False) for i in ids]
    sent = {}
    for node in nodes:
        sent[node.robot_id] = []
        node.pub.publish = sent[node.robot_id].append       # what would go to the robot, as bytes
    return nodes, sent


def offsets(sent):
    return {i: [wire.read_twist_linear_xy(b) for b in out] for i, out in sent.items()}


def diagnostics_bytes(*names):
    return serialize_message(DiagnosticArray(status=[
        DiagnosticStatus(name=n, message="lgpf_sim_x", values=[KeyValue(key="robots", value="10")]) for n in names]))


def test_may_name_status_finds_a_whole_name_or_a_prefix_and_never_misses():
    assert wire.may_name_status(diagnostics_bytes("policy: robot_0", "lgpf_sim"), ["lgpf_sim"])
    # a name that only starts so, or the bytes inside another field, is no whole name (a CDR string ends in NUL)
    assert not wire.may_name_status(diagnostics_bytes("lgpf_simulator", "policy"), ["lgpf_sim"])
    assert wire.may_name_status(diagnostics_bytes("lgpf_pattern_synth: goals"), [], ["lgpf_pattern_synth"])
    assert not wire.may_name_status(diagnostics_bytes("policy: robot_0"), ["lgpf_robot_bridge"], ["lgpf_pattern"])
    for names in (["lgpf_sim"], ["a", "lgpf_robot_bridge"], ["lgpf_robot_bridge"]):
        data = diagnostics_bytes(*names)
        held = {s.name for s in deserialize_message(data, DiagnosticArray).status}
        assert wire.may_name_status(data, ["lgpf_sim", "lgpf_robot_bridge"]) == bool(
            held & {"lgpf_sim", "lgpf_robot_bridge"})


def test_a_turns_observations_answered_together_as_alone(ros, actor):
    from lgpf_policy.policy_node import ObservationBatch
    rng = np.random.default_rng(0)
    obs = rng.normal(0, 0.5, (6, actor.obs_dim)).astype(np.float32)
    batch = ObservationBatch(actor)
    together, sent = hosted(actor, range(6), batch)
    alone, sent_alone = hosted(actor, range(10, 16), None)
    try:
        for node in together + alone:
            node.set_action("deterministic", -1)
        for node, row in zip(together[:4], obs):
            node.on_observation(wire.observation_payloads(row[None], actor.observation)[0])
        assert not any(sent.values())                       # held while the turn reads more
        assert batch.after_turn(len(together))              # this turn read some: still held
        assert not any(sent.values())
        assert not batch.after_turn(len(together))          # a turn that read none: answered
        for node, row in zip(together[4:], obs[4:]):
            node.on_observation(wire.observation_payloads(row[None], actor.observation)[0])
        for node, row in zip(alone, obs):
            node.on_observation(wire.observation_payloads(row[None], actor.observation)[0])
        assert batch.after_turn(len(together)) and not batch.after_turn(len(together))
        got, expected = offsets(sent), offsets(sent_alone)
        for i in range(6):
            assert len(got[i]) == 1
            assert np.allclose(got[i][0], expected[10 + i][0], atol=1e-6)
        assert all(node.answered == 1 and node.inference_s > 0 for node in together)
        # a bad observation is refused by its own node, as alone
        together[0].on_observation(wire.observation_payloads(np.full((1, 3), 1.0), actor.observation)[0])
        assert together[0].rejected == 1 and not batch.nodes
    finally:
        for node in together + alone:
            node.destroy_node()


def test_every_hosted_node_waiting_is_answered_at_once_and_sampled_robots_draw_their_own(ros, actor):
    from lgpf_policy.policy_node import ObservationBatch
    obs = np.random.default_rng(1).normal(0, 0.5, (3, actor.obs_dim)).astype(np.float32)
    batch = ObservationBatch(actor)
    together, sent = hosted(actor, range(3), batch)
    alone, sent_alone = hosted(actor, range(3), None)
    try:
        for node in together + alone:
            node.set_action("sampled", 7)                   # robot i draws from seed 7 + i
        for node, row in zip(together, obs):
            node.on_observation(wire.observation_payloads(row[None], actor.observation)[0])
        assert batch.after_turn(3) is False                 # all three hosted nodes waited: answered
        for node, row in zip(alone, obs):
            node.on_observation(wire.observation_payloads(row[None], actor.observation)[0])
        assert offsets(sent) == offsets(sent_alone)         # the same draws, robot by robot
    finally:
        for node in together + alone:
            node.destroy_node()


def test_a_containers_health_report_waits_for_the_end_of_a_round_while_observations_come(ros, actor):
    from lgpf_policy.policy_node import PolicyContainer
    container = PolicyContainer()
    container.batch.actor = actor
    nodes, _ = hosted(actor, range(3), container.batch)
    container.policies = nodes
    reports = []
    container.diag_pub.publish = reports.append
    container.parameters['diagnostics_period'] = 600.0   # its half-period fallback only where the test moves the clock
    obs = np.random.default_rng(2).normal(0, 0.5, (3, actor.obs_dim)).astype(np.float32)

    def observe(which):
        for i in which:
            nodes[i].on_observation(wire.observation_payloads(obs[i][None], actor.observation)[0])
    try:
        for node in nodes:
            node.set_action("deterministic", -1)
        container.on_diagnostics()
        assert len(reports) == 1                     # no observations yet: the report goes at once
        observe([0, 1])
        assert container.after_turn() and not container.after_turn()   # two of the three answered
        container.on_diagnostics()
        assert len(reports) == 1 and not container.after_turn()        # observations come: it waits
        observe([2])
        assert container.after_turn() and len(reports) == 1
        assert not container.after_turn()            # the third answered: the round ended, the report went
        assert len(reports) == 2 and len(reports[-1].status) == 3
        observe([1, 2])                              # a step whose observation to robot 0 was lost
        container.after_turn(), container.after_turn()
        container.on_diagnostics()
        observe([0, 1])                              # the next step's first: robot 1 again, so a new round began
        assert container.after_turn() and not container.after_turn() and len(reports) == 2
        observe([2])
        assert container.after_turn() and len(reports) == 2
        assert not container.after_turn() and len(reports) == 3
        observe([0])
        container.after_turn(), container.after_turn()
        container.on_diagnostics()
        assert len(reports) == 3
        container.diagnostics_due_at -= 300.0        # half the period waited, the round still open
        container.after_turn()
        assert len(reports) == 4
    finally:
        for node in nodes:
            node.destroy_node()
        container.destroy_node()
