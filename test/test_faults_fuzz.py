"""Fuzz tests (hypothesis): the LLM reply parser and the message -> core translation of every node.

The nodes are the real node classes, created in this process; their subscription callbacks (the
exact functions the executor calls) get arbitrary messages -- NaN, infinities, 1e308, empty and
odd-sized arrays, any text -- and their timers' work runs after each. Nothing may raise, and the
state that reaches the robots stays finite and bounded."""
import math

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TwistStamped
from hypothesis import HealthCheck, given, settings, strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float32, Float32MultiArray, String

from helpers import goal_seeking_actor
from lgpf_pattern_synth import SynthConfig, SynthesisError, synthesize_chain
from lgpf_pattern_synth.errors import LLMReplyError
from lgpf_pattern_synth.parser import parse_reply
from lgpf_pattern_synth.synthesis import synthesize

FUZZ = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
anything = st.floats(allow_nan=True, allow_infinity=True)
# what a float32 message field can carry (rclpy checks the range; inf and nan pass)
float32 = st.floats(width=32, allow_nan=True, allow_infinity=True).filter(lambda v: not 3.4e38 < abs(v) < math.inf)
wild = st.one_of(anything, st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 3.0, -3.0, 1.0, -1.0]))


@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def callbacks(node):
    return {s.topic_name: s.callback for s in node.subscriptions}


def pose_array(points):
    msg = PoseArray()
    for x, y in points:
        p = Pose()
        p.position.x, p.position.y = x, y
        msg.poses.append(p)
    return msg


# ---- the LLM reply parser and what follows it ---------------------------------------------------
json_numbers = st.one_of(st.integers(-10 ** 6, 10 ** 6), st.floats(allow_nan=False, allow_infinity=False))
replies = st.one_of(
    st.text(max_size=400),
    st.lists(st.lists(json_numbers, min_size=0, max_size=3), max_size=60).map(lambda v: __import__("json").dumps(v)),
    st.lists(st.tuples(st.floats(-100, 700), st.floats(-100, 700)), max_size=80).map(
        lambda v: "Here you go: " + str({"boxes": [list(p) for p in v]}).replace("'", '"') + " -- done"),
)


class ScriptedClient:
    """The chat client interface (complete(messages, ...) -> str) answering one fixed reply."""

    def __init__(self, reply):
        self.reply = reply

    def complete(self, messages, grammar=None, json_schema=None, max_tokens=None):
        return self.reply


@FUZZ
@given(replies)
def test_any_llm_reply_gives_valid_goals_or_a_typed_error(reply):
    try:
        points = parse_reply(reply)
    except LLMReplyError:
        points = None
    if points is not None:
        assert points.ndim == 2 and points.shape[1] == 2 and len(points) >= 3
        assert np.all(np.isfinite(points))
    cfg = SynthConfig(robots=8, backend="openai")
    try:
        goals = synthesize("a shape", cfg, client=ScriptedClient(reply))
    except SynthesisError as e:
        assert str(e)
        return
    assert goals.shape == (8, 2) and np.all(np.isfinite(goals))
    assert np.all(np.abs(goals) <= cfg.arena_limit + 1e-9)
    d = np.linalg.norm(goals[:, None] - goals[None], axis=-1) + np.eye(8) * 1e9
    assert d.min() >= cfg.min_spacing - 1e-6


@FUZZ
@given(st.text(max_size=300))
def test_any_prompt_gives_valid_goal_sets_or_a_typed_error(prompt):
    cfg = SynthConfig(robots=6)
    try:
        chain = synthesize_chain(prompt, cfg)
    except (SynthesisError, ValueError):
        return
    for goals in chain:
        assert goals.shape == (6, 2) and np.all(np.abs(goals) <= cfg.arena_limit + 1e-9)


# ---- sim node ---------------------------------------------------------------------------------------
def safety_on(on):
    """Parameter overrides that put the shield and the finishing assist (no patience) in the path, or
    take both out."""
    from rclpy.parameter import Parameter
    return ([Parameter("shield", value=True), Parameter("assist", value=True),
             Parameter("assist_patience", value=0.0)] if on
            else [Parameter("shield", value=False), Parameter("assist", value=False)])


@pytest.fixture(scope="module", params=[False, True], ids=["plain", "shield+assist"])
def sim(ros, request):
    from lgpf_sim.node.sim_node import SimNode
    node = SimNode(parameter_overrides=safety_on(request.param))
    assert (node.world.safety.shield is not None, node.world.safety.assist is not None) == (request.param,) * 2
    yield node
    node.destroy_node()


@FUZZ
@given(st.lists(st.tuples(st.integers(0, 9), wild, wild), max_size=12),
       st.lists(st.tuples(wild, wild), max_size=12))
def test_sim_node_translates_any_offset_and_goal_message(sim, offsets, goals):
    cb = callbacks(sim)
    cb["/lgpf/goals"](pose_array(goals))
    for i, x, y in offsets:
        m = TwistStamped()
        m.twist.linear.x, m.twist.linear.y = x, y
        cb[f"/robot_{i}/velocity_offset"](serialize_message(m))   # a raw subscription
    sim.on_step()
    sim.marker_array()
    sim.on_diagnostics()
    w = sim.world
    assert np.all(np.isfinite(w.goals))
    assert np.all(np.isfinite(w.pos)) and np.all(np.abs(w.pos) <= w.cfg.half_width)
    assert np.all(np.abs(w.u) <= 1.0)
    if len(w.goals):
        assert np.all(np.isfinite(w.observations()))


# ---- bridge node ------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=[False, True], ids=["plain", "shield+assist"])
def bridge(ros, request):
    from lgpf_robot_bridge.bridge_node import BridgeNode
    node = BridgeNode(parameter_overrides=safety_on(request.param))
    assert (node.core.safety.shield is not None, node.core.safety.assist is not None) == (request.param,) * 2
    yield node
    node.destroy_node()


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(["pose", "offset"]), st.integers(0, 9), wild, wild, wild, wild),
                max_size=15),
       st.lists(st.tuples(wild, wild), max_size=8))
def test_bridge_node_translates_any_pose_offset_and_goal_message(bridge, events, goals):
    cb = callbacks(bridge)
    cb["/lgpf/goals"](pose_array(goals))
    for kind, i, a, b, qz, qw in events:
        if kind == "pose":
            m = PoseStamped()
            m.pose.position.x, m.pose.position.y = a, b
            m.pose.orientation.z, m.pose.orientation.w = qz, qw
            cb[f"/robot_{i}/pose"](m)
        else:
            m = TwistStamped()
            m.twist.linear.x, m.twist.linear.y = a, b
            cb[f"/robot_{i}/velocity_offset"](m)
    bridge.on_tick()
    bridge.on_control()
    bridge.on_diagnostics()
    core = bridge.core
    limit = core.world.half_width
    for r in core.robots:
        if r.position is not None:
            assert np.all(np.isfinite(r.position)) and math.isfinite(r.yaw)
        if r.target is not None:   # inside the arena, or a halt where the robot is tracked
            assert np.all(np.isfinite(r.target))
            assert np.all(np.abs(r.target) <= limit) or np.array_equal(r.target, r.position)
    ids, obs = core.observations(bridge.now())
    assert np.all(np.isfinite(obs))


# ---- policy node ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def policy(ros, tmp_path_factory):
    from lgpf_policy.checkpoint import load_actor
    from lgpf_policy.policy_node import PolicyNode
    actor = load_actor(goal_seeking_actor(tmp_path_factory.mktemp("actor") / "actor"))
    node = PolicyNode(actor, 0)
    sent = []
    node.pub.publish = sent.append      # record what would go to the robot
    yield node, sent
    node.destroy_node()


@FUZZ
@given(st.one_of(st.lists(float32, max_size=40),
                 st.lists(st.floats(-10, 10, width=32), min_size=24, max_size=24)))
def test_policy_node_translates_any_observation(policy, values):
    node, sent = policy
    before_sent, before_rejected = len(sent), node.rejected
    m = Float32MultiArray()
    m.data = [float(v) for v in values]
    callbacks(node)["/robot_0/observation"](serialize_message(m))   # a raw subscription
    valid = len(values) == node.actor.obs_dim and all(math.isfinite(v) for v in values)
    if valid:
        assert len(sent) == before_sent + 1
        u = deserialize_message(sent[-1], TwistStamped).twist.linear   # published serialized
        assert math.isfinite(u.x) and math.isfinite(u.y) and abs(u.x) <= 1 and abs(u.y) <= 1
    else:
        assert len(sent) == before_sent and node.rejected == before_rejected + 1
    node.status()


def test_policy_node_refuses_an_observation_labelled_for_another_actor(policy):
    from std_msgs.msg import MultiArrayDimension
    node, sent = policy
    before_sent, before_rejected = len(sent), node.rejected
    m = Float32MultiArray()
    m.data = [0.0] * node.actor.obs_dim
    m.layout.dim = [MultiArrayDimension(label="sensed/1", size=node.actor.obs_dim, stride=node.actor.obs_dim)]
    callbacks(node)["/robot_0/observation"](serialize_message(m))   # a raw subscription
    assert len(sent) == before_sent and node.rejected == before_rejected + 1
    assert f"labelled sensed/1 but the actor reads {node.actor.observation}" in node.last_error
    m.layout.dim[0].label = node.actor.observation   # its own spec: answered
    callbacks(node)["/robot_0/observation"](serialize_message(m))   # a raw subscription
    assert len(sent) == before_sent + 1


# ---- synth node ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def synth(ros):
    from lgpf_pattern_synth.synth_node import SynthNode
    node = SynthNode()
    published = []
    node.goals_pub.publish = published.append
    yield node, published
    node.destroy_node()


@FUZZ
@given(st.text(max_size=200), st.one_of(float32, st.floats(0, 1)))
def test_synth_node_translates_any_prompt_and_completion(synth, prompt, completion):
    node, published = synth
    before = len(published)
    request = node.request_id + 1
    node.request_id = request
    node.synthesize(prompt, request)   # the worker's job for an /lgpf/prompt message, run inline
    node.on_completion(Float32(data=completion))
    node.publish_status()
    for msg in published[before:]:
        g = np.array([[p.position.x, p.position.y] for p in msg.poses])
        assert g.shape == (node.config().robots, 2) and np.all(np.isfinite(g))
    assert node.level in (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)
    assert isinstance(String(data=node.message).data, str)
