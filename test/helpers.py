"""What the ROS tests share (no tests here): a probe node of the test's own (a real DDS participant in
its own context, spun on a background thread, recording what the graph publishes and publishing what a
test injects; not a mock), hand-built actor checkpoints, the parameter-file arguments, lgpf-up."""
from __future__ import annotations

import collections
import json
import os
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from lgpf_policy.checkpoint import default_checkpoint, make_spec, save_actor
from lgpf_ros.parameter_files import NODE_FILES, SWARM_FILE
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.observation import world_obs_dim

NODE_WORLD = deployed_world()
"""The world the nodes run by default at K = 10 (the first six values of every observation, own velocity, position and
the nearest goal, are laid out alike). Each hand-built actor below reads the deployed world of the K it is made for,
as the nodes of a test at that K compute it (the default observation is chosen by K)."""
REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config"
PYTHON = sys.executable


def params(*extra_files):
    """--ros-args with the workspace's parameter files (as lgpf-up and the launch files pass them)."""
    args = ["--ros-args"]
    for name in (SWARM_FILE, *dict.fromkeys(NODE_FILES.values()), *extra_files):
        args += ["--params-file", str(CONFIG / name if "/" not in str(name) else name)]
    return args


def node_cmd(module, *ros_args, container=False):
    return [PYTHON, "-m", module, *(["--container"] if container else []), *params(), *ros_args]


def write_greedy_checkpoint(path, gain=8.0, damping=1.5, robots=10):
    """An lgpf-actor/1 checkpoint whose network steers each robot to its nearest goal (hand-set
    weights: hidden units relu(+-goal_x), relu(+-goal_y), relu(+-v)): a real actor that moves, for
    plumbing tests that must not depend on training. It does not avoid other robots. It reads the deployed
    world's observation for `robots`."""
    world = deployed_world(robots)
    d, h = world_obs_dim(world), 8
    w0 = np.zeros((h, d))
    for unit, (col, sign) in enumerate([(4, 1), (4, -1), (5, 1), (5, -1), (0, 1), (0, -1), (1, 1), (1, -1)]):
        w0[unit, col] = sign
    w2 = np.zeros((5, h))
    w2[1] = [gain, -gain, 0, 0, -damping, damping, 0, 0]
    w2[2] = -w2[1]
    w2[3] = [0, 0, gain, -gain, 0, 0, -damping, damping]
    w2[4] = -w2[3]
    weights = {"l0.weight": w0, "l0.bias": np.zeros(h), "l1.weight": np.eye(h), "l1.bias": np.zeros(h),
               "l2.weight": w2, "l2.bias": np.zeros(5)}
    return str(save_actor(path, weights, make_spec(world, d, h, [robots], name="greedy-test")))


def write_random_checkpoint(path, seed=0, robots=10):
    """An actor of random weights for the deployed world of `robots`: it moves, and forms nothing."""
    rng = np.random.default_rng(seed)
    world = deployed_world(robots)
    d, h = world_obs_dim(world), 16
    weights = {"l0.weight": rng.normal(0, 0.3, (h, d)), "l0.bias": np.zeros(h),
               "l1.weight": rng.normal(0, 0.3, (h, h)), "l1.bias": np.zeros(h),
               "l2.weight": rng.normal(0, 0.3, (5, h)), "l2.bias": np.zeros(5)}
    return str(save_actor(path, weights, make_spec(world, d, h, [robots], name="random-test")))


def shipped_checkpoint(robots=10):
    """Name of the shipped actor the nodes pick by default for K robots (lgpf_policy/data/checkpoints, chosen by K:
    imitation_assigned at K = 10; a CheckpointError when it is missing: the graph tests need it, they do not skip
    without it)."""
    return default_checkpoint(robots)


def qos(best_effort=False, latched=False, depth=10):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def goals_msg(goals):
    from geometry_msgs.msg import Pose, PoseArray
    msg = PoseArray()
    msg.header.frame_id = "world"
    for x, y in goals:
        p = Pose()
        p.position.x, p.position.y = float(x), float(y)
        p.orientation.w = 1.0
        msg.poses.append(p)
    return msg


def diag_values(msg, name_prefix):
    """{key: value} of the first status in a DiagnosticArray whose name starts with name_prefix."""
    for s in msg.status:
        if s.name.startswith(name_prefix):
            return {kv.key: kv.value for kv in s.values} | {"_message": s.message, "_level": s.level}
    return None


POLICY_SEED = 0
"""The policies' sampling seed in every graph test (config/policy.yaml ships -1, fresh entropy)."""


def seeded_config(tmp_path, seed=POLICY_SEED, sim=None):
    """A copy of config/ whose policy.yaml samples from a fixed seed (robot i from seed + i), for lgpf-up's
    --config-dir: the graph tests' policies draw the same actions on every run; sim: sim.yaml parameters over
    the shipped ones."""
    out = Path(tmp_path) / "config"
    out.mkdir(exist_ok=True)
    for f in CONFIG.glob("*.yaml"):
        (out / f.name).write_text(f.read_text())
    for name, overrides in (("policy.yaml", {"seed": int(seed)}), ("sim.yaml", sim or {})):
        table = yaml.safe_load((CONFIG / name).read_text())
        table["/**"]["ros__parameters"].update(overrides)
        (out / name).write_text(yaml.safe_dump(table, sort_keys=False))
    return out


def lgpf_up(tmp_path, *args, timeout=150):
    """lgpf-up with the seeded copy of config/ (unless args name a --config-dir). Past timeout it gets
    Ctrl-C first (it stops its graph then: no node outlives the test on its domain id), SIGKILL after 30 s."""
    config = [] if "--config-dir" in args else ["--config-dir", str(seeded_config(tmp_path))]
    cmd = [PYTHON, "-m", "lgpf_bringup.up", "--metrics-json", str(tmp_path / "metrics.json"),
           "--log-dir", str(tmp_path / "logs"), *config, *args]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
        raise AssertionError(f"lgpf-up ran past {timeout} s:\n{out}\n{err}") from None
    result = subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    metrics = json.loads((tmp_path / "metrics.json").read_text()) if (tmp_path / "metrics.json").exists() else None
    return result, metrics


BEST_EFFORT = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Probe:
    """Subscribe/publish from a test; messages are kept (newest last) per topic."""

    def __init__(self, name: str = "probe"):
        assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.messages: dict[str, collections.deque] = {}
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.context.ok() and not self.stopping.is_set():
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

    def record(self, msg_type, topic, qos, keep=2000):
        """Subscribe and keep (arrival monotonic time, message) pairs in a list."""
        out = []

        def on_message(msg):
            with self.lock:
                out.append((time.monotonic(), msg))
                if len(out) > keep:
                    del out[: len(out) - keep]
        self.node.create_subscription(msg_type, topic, on_message, qos)
        return out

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
        # the spin thread stops first: a callback it runs (a test's publisher, say) must not meet a destroyed node
        self.stopping.set()
        self.thread.join(timeout=5)
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            if self.context.ok():
                rclpy.shutdown(context=self.context)


def values(status) -> dict:
    """A DiagnosticStatus's key/values as a dict."""
    return {kv.key: kv.value for kv in status.values}


def goal_seeking_actor(path, k_nearest: int = 5, gain: float = 8.0, damping: float = 0.4, robots: int = 4):
    """Writes a hand-built actor in the shipped checkpoint format (lgpf-actor/1) that heads for its
    nearest goal with velocity damping: logits right/left/up/down = gain * relu(+-(g1 - damping v)).
    The graph tests use it so that they check the plumbing and the fault handling with a known,
    deterministic policy, whether or not a trained checkpoint has been shipped yet. It reads the deployed world's
    observation for `robots` (the fault tests' K = 2-6 share one)."""
    world = deployed_world(robots).replace(k_nearest=k_nearest)
    d = world_obs_dim(world)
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
    spec = make_spec(world, d, hidden, [robots], name="goal_seeking_test_actor")
    return str(save_actor(path, weights, spec, {"note": "hand-built for the fault tests"}))


def scripted_llm(*replies):
    """A chat client (complete(messages, grammar=None, json_schema=None, max_tokens=None) -> str, what
    the synthesizer's LLM modes call) that answers the given replies in turn and keeps in .asked the
    messages of every request: for the re-ask tests, without a server."""
    queue = list(replies)
    asked = []

    def complete(messages, grammar=None, json_schema=None, max_tokens=None):
        asked.append(messages)
        if not queue:
            raise AssertionError(f"asked {len(asked)} times; only {len(replies)} replies were scripted")
        return queue.pop(0)
    return types.SimpleNamespace(complete=complete, asked=asked)
