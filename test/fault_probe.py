"""A test-side ROS 2 participant for the fault and shield tests: one rclpy node in its own context,
spun on a background thread, that records what the graph publishes and publishes what a test injects.
It is a real DDS participant (same domain as the nodes under test), not a mock."""
from __future__ import annotations

import collections
import os
import threading

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Probe:
    """Subscribe/publish from a test; messages are kept (newest last) per topic."""

    def __init__(self, name: str = "fault_probe"):
        assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.messages: dict[str, collections.deque] = {}
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except (ExternalShutdownException, rclpy.executors.ShutdownException):
                break
            except Exception:  # the context went away between ok() and spin_once
                if not self.context.ok():
                    break
                raise

    def subscribe(self, topic, msg_type, qos=RELIABLE, keep=2000, callback=None):
        store = self.messages.setdefault(topic, collections.deque(maxlen=keep))

        def on_message(msg):
            with self.lock:
                store.append(msg)
            if callback is not None:
                callback(msg)
        self.node.create_subscription(msg_type, topic, on_message, qos)
        return store

    def publisher(self, topic, msg_type, qos=RELIABLE):
        return self.node.create_publisher(msg_type, topic, qos)

    def latest(self, topic):
        with self.lock:
            store = self.messages.get(topic)
            return store[-1] if store else None

    def all(self, topic):
        with self.lock:
            return list(self.messages.get(topic, ()))

    def count(self, topic):
        with self.lock:
            return len(self.messages.get(topic, ()))

    def subscribers(self, topic) -> int:
        return self.node.count_subscribers(topic)

    def publishers(self, topic) -> int:
        return self.node.count_publishers(topic)

    def diagnostics(self, name_part: str):
        """Every DiagnosticStatus received on /diagnostics whose name contains name_part."""
        return [s for array in self.all("/diagnostics") for s in array.status if name_part in s.name]

    def watch_diagnostics(self):
        return self.subscribe("/diagnostics", DiagnosticArray, RELIABLE, keep=5000)

    def close(self):
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            if self.context.ok():
                rclpy.shutdown(context=self.context)
            self.thread.join(timeout=5)


def values(status) -> dict:
    """A DiagnosticStatus's key/values as a dict."""
    return {kv.key: kv.value for kv in status.values}


def goal_seeking_actor(path, k_nearest: int = 5, gain: float = 8.0, damping: float = 0.4):
    """Writes a hand-built actor in the shipped checkpoint format (lgpf-actor/1) that heads for its
    nearest goal with velocity damping: logits right/left/up/down = gain * relu(+-(g1 - damping v)).
    The graph tests use it so that they check the plumbing and the fault handling with a known,
    deterministic policy, whether or not a trained checkpoint has been shipped yet."""
    import numpy as np
    from lgpf_policy.checkpoint import make_spec, save_actor
    from lgpf_sim.world.config import WorldConfig

    d = 4 + 4 * k_nearest
    hidden = 8
    w0 = np.zeros((hidden, d), np.float32)
    for axis in (0, 1):                       # obs: vel (0, 1), pos (2, 3), nearest goal - pos (4, 5)
        w0[2 * axis, 4 + axis], w0[2 * axis, axis] = 1.0, -damping
        w0[2 * axis + 1, 4 + axis], w0[2 * axis + 1, axis] = -1.0, damping
    w1 = np.eye(hidden, dtype=np.float32)
    w2 = np.zeros((5, hidden), np.float32)
    w2[1, 0], w2[2, 1], w2[3, 2], w2[4, 3] = gain, gain, gain, gain   # right, left, up, down
    weights = {"l0.weight": w0, "l0.bias": np.zeros(hidden, np.float32), "l1.weight": w1,
               "l1.bias": np.zeros(hidden, np.float32), "l2.weight": w2, "l2.bias": np.zeros(5, np.float32)}
    spec = make_spec(WorldConfig(k_nearest=k_nearest), d, hidden, [4], name="goal_seeking_test_actor")
    return str(save_actor(path, weights, spec, {"note": "hand-built for the fault tests"}))
