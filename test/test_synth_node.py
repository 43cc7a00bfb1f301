"""synth_node over real DDS: prompt -> K poses on /lgpf/goals (transient local, so a late
subscriber gets them), bad prompts leave them unchanged and show on /diagnostics, chains step
on /lgpf/completion."""
import os
import threading

import numpy as np
import pytest

from conftest import REPO, wait_for

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PoseArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float32, String  # noqa: E402

from lgpf_pattern_synth import SynthConfig, synthesize  # noqa: E402

SYNTH_NODE = os.path.join(REPO, "install", "lgpf_pattern_synth", "lib", "lgpf_pattern_synth", "synth_node")
GOALS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ROBOTS = 12


class Probe:
    """A test-side node in its own context: publishes prompts and completion, records goals and
    diagnostics; spun on a background thread."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("synth_probe", context=self.context)
        self.lock = threading.Lock()
        self.goals = {}          # subscriber name -> list of [K, 2] arrays, in arrival order
        self.frames = []
        self.diagnostics = []
        self.prompt_pub = self.node.create_publisher(String, "/lgpf/prompt", 10)
        self.completion_pub = self.node.create_publisher(Float32, "/lgpf/completion", 10)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        self.subscribe_goals("early")
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def subscribe_goals(self, name):
        self.goals[name] = []

        def on_goals(msg):
            with self.lock:
                self.frames.append(msg.header.frame_id)
                self.goals[name].append(np.array([[p.position.x, p.position.y] for p in msg.poses]))
        self.node.create_subscription(PoseArray, "/lgpf/goals", on_goals, GOALS_QOS)

    def _on_diag(self, msg):
        with self.lock:
            self.diagnostics.extend(s for s in msg.status if s.name.startswith("lgpf_pattern_synth"))

    def received(self, name):
        with self.lock:
            return list(self.goals[name])

    def errors(self):
        with self.lock:
            return [s for s in self.diagnostics if s.level == DiagnosticStatus.ERROR]

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
        self.thread.join(timeout=5.0)


@pytest.fixture
def synth_graph(ros_domain, processes):
    assert os.path.exists(SYNTH_NODE), "the workspace is not built: run ./scripts/setup_env.sh"
    node = processes.start([SYNTH_NODE, "--ros-args", "--params-file", os.path.join(REPO, "config", "synth.yaml"),
                            "-p", f"robots:={ROBOTS}", "-p", "hold_time:=0.3"], name="synth_node")
    probe = Probe()
    # Discovery, not a sleep: the node's prompt subscription and its first heartbeat are seen.
    wait_for(lambda: node.poll() is None and probe.prompt_pub.get_subscription_count() > 0
             and probe.completion_pub.get_subscription_count() > 0, timeout=30,
             message=f"synth_node to subscribe /lgpf/prompt (log: {processes.log(node)[-500:]})")
    wait_for(lambda: probe.diagnostics, timeout=30, message="a heartbeat on /diagnostics")
    yield probe, node
    probe.close()


def test_prompt_gives_k_goals_a_late_subscriber_gets_them_and_a_bad_prompt_changes_nothing(synth_graph, processes):
    probe, node = synth_graph
    probe.prompt_pub.publish(String(data="the letter R"))
    wait_for(lambda: probe.received("early"), timeout=30, message="goals for 'the letter R'")
    goals = probe.received("early")[-1]
    assert goals.shape == (ROBOTS, 2) and set(probe.frames) == {"world"}
    np.testing.assert_allclose(goals, synthesize("the letter R", SynthConfig(robots=ROBOTS)), atol=1e-9)

    probe.subscribe_goals("late")
    wait_for(lambda: probe.received("late"), timeout=30, message="the late subscriber to get the goals")
    np.testing.assert_array_equal(probe.received("late")[0], goals)

    probe.prompt_pub.publish(String(data="a purple elephant"))
    wait_for(lambda: any("elephant" in s.message for s in probe.errors()), timeout=30,
             message="the failure on /diagnostics")
    error = next(s for s in probe.errors() if "elephant" in s.message)
    assert "UnknownShape" in error.message and "LLM" in error.message
    assert len(probe.received("early")) == 1            # nothing new was published ...
    probe.subscribe_goals("after_failure")              # ... and the latched set is still R
    wait_for(lambda: probe.received("after_failure"), timeout=30, message="the kept goals")
    np.testing.assert_array_equal(probe.received("after_failure")[0], goals)
    assert node.poll() is None


def test_a_chain_moves_on_when_completion_holds(synth_graph):
    probe, _ = synth_graph
    cfg = SynthConfig(robots=ROBOTS)
    probe.prompt_pub.publish(String(data="a circle, then a square"))
    wait_for(lambda: probe.received("early"), timeout=30, message="the first shape of the chain")
    np.testing.assert_allclose(probe.received("early")[0], synthesize("a circle", cfg), atol=1e-9)

    def report(value):
        probe.completion_pub.publish(Float32(data=value))

    # Below the threshold: never moves on.
    for _ in range(5):
        report(0.5)
    # Held above the threshold (0.95) for hold_time (0.3 s): the square follows.
    wait_for(lambda: report(1.0) or len(probe.received("early")) >= 2, timeout=30, interval=0.05,
             message="the second shape after completion held")
    np.testing.assert_allclose(probe.received("early")[1], synthesize("a square", cfg), atol=1e-9)
    # The chain is done: more completion reports publish nothing new.
    for _ in range(10):
        report(1.0)
    wait_for(lambda: any("2/2" in s.message for s in probe.diagnostics), timeout=30,
             message="diagnostics naming shape 2/2")
    assert len(probe.received("early")) == 2


def test_a_slow_llm_does_not_block_the_executor(ros_domain, processes):
    from test_synth_llm_client import CIRCLE, FakeLLMServer, chat_body
    import json
    server = FakeLLMServer()
    server.script = [(200, chat_body(json.dumps(CIRCLE)), 60.0)]   # held until released
    probe = None
    try:
        node = processes.start([SYNTH_NODE, "--ros-args", "-p", "backend:=openai", "-p", f"base_url:={server.base_url}",
                                "-p", "robots:=8", "-p", "timeout:=30.0"], name="synth_node_llm")
        probe = Probe()
        wait_for(lambda: probe.prompt_pub.get_subscription_count() > 0, timeout=30,
                 message=f"synth_node to subscribe (log: {processes.log(node)[-500:]})")
        # as in synth_graph: its heartbeat seen too, so the node has had time to match this publisher
        wait_for(lambda: probe.diagnostics, timeout=30, message="a heartbeat on /diagnostics")
        probe.prompt_pub.publish(String(data="a circle"))
        wait_for(lambda: server.requests, timeout=20, message="the LLM request")
        # While the request hangs, the 1 Hz heartbeat keeps coming: the executor is free.
        seen = len(probe.diagnostics)
        wait_for(lambda: len(probe.diagnostics) >= seen + 2, timeout=20, message="heartbeats during the LLM call")
        message = probe.diagnostics[-1].message   # OK while short, a WARN naming the server once it waits
        assert not probe.received("early") and ("synthesizing" in message or " for the LLM at " in message)
        server.release.set()
        wait_for(lambda: probe.received("early"), timeout=30, message="goals after the LLM answered")
        assert probe.received("early")[0].shape == (8, 2)
    finally:
        if probe:
            probe.close()
        server.close()


def test_k_comes_from_the_sim_nodes_status_among_the_other_nodes_words(ros_domain, processes):
    """robots 0: K is the running swarm's, as the sim node's status on /diagnostics says it. The node reads
    that status alone (the others, such as a policy container's thousand statuses, it leaves unconverted);
    a policy's status with a 'robots' value says nothing about K."""
    from lgpf_ros import diagnostics
    node = processes.start([SYNTH_NODE, "--ros-args", "-p", "robots:=0"], name="synth_node_k")
    probe = Probe()
    try:
        diag_pub = probe.node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        wait_for(lambda: probe.prompt_pub.get_subscription_count() > 0 and diag_pub.get_subscription_count() > 1,
                 timeout=30, message=f"synth_node to subscribe (log: {processes.log(node)[-500:]})")
        policies = diagnostics.diagnostic_array(probe.node, [
            diagnostics.status(f"lgpf_policy robot_{i}", diagnostics.OK, "answering", {"robots": "99"})
            for i in range(1000)])
        sim = diagnostics.diagnostic_array(probe.node, [diagnostics.status("lgpf_sim", diagnostics.OK, "running",
                                                                           {"robots": "7"})])

        def k_known():
            diag_pub.publish(policies)
            diag_pub.publish(sim)
            return any(v.key == "swarm_robots" and v.value == "7" for s in list(probe.diagnostics) for v in s.values)
        wait_for(k_known, timeout=30, interval=0.5, message="the synth node reporting the sim node's K = 7")
        probe.prompt_pub.publish(String(data="a circle"))
        wait_for(lambda: probe.received("early"), timeout=30, message="goals")
        assert probe.received("early")[-1].shape == (7, 2)
    finally:
        probe.close()
