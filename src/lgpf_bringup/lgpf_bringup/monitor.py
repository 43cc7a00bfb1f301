"""The ROS side of lgpf-up: an rclpy node that publishes the prompt and watches the graph (goal sets,
completion, poses, diagnostics), and the rule that follows the prompt's chain shape by shape."""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from lgpf_bringup.processes import BringupError, check_alive, raise_if_interrupted
from lgpf_sim.node.web_view import STATUS_NAME as WEB_STATUS_NAME
from lgpf_sim.node.wire import may_name_status, read_pose_array_xy, read_pose_stamped_xy
from lgpf_sim.world.recording import TrajectoryRecorder, named_shape, shape_label

LARGE_DIAGNOSTICS = 16_000   # bytes: a /diagnostics message this large (a policy container's K statuses) ...
LARGE_EVERY_S = 5.0          # ... that holds none of the statuses the monitor reads is converted once per this many s


class GraphMonitor:
    """An rclpy node that publishes the prompt and records goals, completion and poses, on the events
    executor. The poses come from the sim node's /lgpf/poses, every robot's in one message a step (the K
    pose topics would be 10,000 messages a second to receive at K = 1000), or, when a bag records the run
    (tap), from each robot's own /robot_<i>/pose, read raw, as the bag keeps them. /diagnostics is read raw:
    a large message (the policy container's K statuses, slow to convert) that names none of the sim
    node's, the synth node's or the web view's statuses only holds problems to print, and those are
    printed once per 5 s at most: it is converted once per LARGE_EVERY_S."""

    def __init__(self, robots: int, recorder: TrajectoryRecorder, labels: list[str], required_nodes=(), tap=None):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from geometry_msgs.msg import PoseArray, PoseStamped
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import Float32, String

        from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE, deeper

        from lgpf_ros.node_runner import make_executor

        self.rclpy = rclpy
        self.node = rclpy.create_node("lgpf_up")
        self.executor = make_executor("events")
        self.executor.add_node(self.node)
        self.callbacks = 0   # every callback of this monitor's, counted (spin_once runs what is ready)
        self._missing = None   # graph_ready: what was not found yet (None: not asked yet)
        self.topics: list[str] = []
        self.robots, self.recorder, self.labels = robots, recorder, labels
        self.required_nodes = list(required_nodes)
        self.completion = None
        self.goal_sets = 0
        self.synth_error = None
        self.sim_status = {}
        poses = deeper(BEST_EFFORT, 50)   # every robot's pose at once, while a callback runs
        self.prompt_pub = self.node.create_publisher(String, "/lgpf/prompt", RELIABLE)
        self.tap = tap   # tap(topic, msg) sees every message first (lgpf_bringup.bag records the run)
        subscribe = self._subscribe
        subscribe(PoseArray, "/lgpf/goals", self.on_goals, LATCHED)
        subscribe(Float32, "/lgpf/completion", self.on_completion, RELIABLE)
        subscribe(DiagnosticArray, "/diagnostics", self.on_raw_diagnostics, deeper(RELIABLE, 50), raw=True)
        self.DiagnosticArray, self.deserialize = DiagnosticArray, deserialize_message
        self.read_statuses = ("lgpf_sim", WEB_STATUS_NAME)
        self.read_prefixes = ("lgpf_pattern_synth",)   # the synth node's status names start so
        self.large_converted = -math.inf
        if tap is None:
            subscribe(PoseArray, "/lgpf/poses", self.on_poses, deeper(BEST_EFFORT, 10), raw=True)
        else:
            for i in range(robots):
                subscribe(PoseStamped, f"/robot_{i}/pose", lambda data, i=i: self.on_pose(i, data), poses, raw=True)
        self.String = String
        self.ERROR, self.OK = DiagnosticStatus.ERROR, DiagnosticStatus.OK
        self.problems: dict[str, str] = {}
        self.pending: dict[str, tuple] = {}     # goal sets by header stamp, until the synth node names them
        self.synth_stamps: dict[str, tuple] = {}   # stamp -> (label, shape, shapes) the synth node named it with
        self.web_url: str | None = None   # the live view's address, once its server accepts connections
        self.web_announced = False

    def _subscribe(self, msg_type, topic, callback, qos, raw=False):
        tap = self.tap

        def counted(m):
            self.callbacks += 1
            if tap is not None:
                tap(topic, m)
            callback(m)
        self.node.create_subscription(msg_type, topic, counted, qos, raw=raw)
        self.topics.append(topic)

    def on_pose(self, i, data: bytes):
        self.recorder.on_pose(i, *read_pose_stamped_xy(data))

    def on_poses(self, data: bytes):
        stamp, xy = read_pose_array_xy(data)
        on_pose = self.recorder.on_pose
        for i, (x, y) in enumerate(xy[:self.robots].tolist()):
            on_pose(i, stamp, x, y)

    def on_goals(self, msg):
        # a goal set counts as a shape of this prompt only once the synth node's status names its stamp
        stamp = f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
        self.pending[stamp] = ([(p.position.x, p.position.y) for p in msg.poses], time.monotonic())
        self._accept(stamp)

    def _accept(self, stamp):
        if stamp in self.pending and stamp in self.synth_stamps:
            goals, wall = self.pending.pop(stamp)
            self.goal_sets += 1
            self.completion = None
            label, shape, shapes = shape_label(self.synth_stamps[stamp], self.labels, self.goal_sets)
            self.recorder.on_goals(goals, label, wall, shape, shapes)

    def foreign_goal_sets(self, age: float = 3.0) -> list[str]:
        """Goal sets the synth node did not publish (no status of its named them within age seconds),
        described for a warning; they are dropped."""
        now, out = time.monotonic(), []
        for stamp, (goals, wall) in list(self.pending.items()):
            if now - wall > age:
                del self.pending[stamp]
                others = sorted({f"{e.node_namespace.rstrip('/')}/{e.node_name}"
                                 for e in self.node.get_publishers_info_by_topic("/lgpf/goals")} - {"/synth_node"})
                out.append(f"a goal set of {len(goals)} goals on /lgpf/goals that the synth node did not publish "
                           f"(other publishers: {', '.join(others) or 'gone'}); not counted as a shape")
        return out

    def on_completion(self, msg):
        self.completion = float(msg.data)

    def on_raw_diagnostics(self, data: bytes):
        if len(data) >= LARGE_DIAGNOSTICS and not may_name_status(data, self.read_statuses, self.read_prefixes):
            now = time.monotonic()
            if now - self.large_converted < LARGE_EVERY_S:
                return
            self.large_converted = now
        self.on_diagnostics(self.deserialize(data, self.DiagnosticArray))

    def on_diagnostics(self, msg):
        for s in msg.status:
            # the newest word of each node that is not OK (cleared when it reports OK again)
            if s.level == self.OK:
                self.problems.pop(s.name, None)
            else:
                self.problems[s.name] = s.message
            if s.name == "lgpf_sim":
                self.sim_status = {kv.key: kv.value for kv in s.values}
            if s.name.startswith("lgpf_pattern_synth"):
                values = {kv.key: kv.value for kv in s.values}
                stamp = values.get("goals_stamp", "")
                if stamp and stamp not in self.synth_stamps:
                    self.synth_stamps[stamp] = named_shape(values)
                    self._accept(stamp)
            if s.name == WEB_STATUS_NAME and self.web_url is None:
                self.web_url = next((kv.value for kv in s.values if kv.key == "url"), None)
            if s.name.startswith("lgpf_pattern_synth") and s.level >= self.ERROR:
                self.synth_error = s.message

    def graph_ready(self) -> list[str]:
        """What is still missing from the graph ([] when every node is up and connected). What was found once
        is not asked again (a process that dies is check_alive's): at K = 1000 each call would otherwise
        ask DDS about 4000 topic ends."""
        n = self.node
        if self._missing is None:
            topics = [f"/robot_{i}/{t}" for i in range(self.robots) for t in ("observation", "velocity_offset")]
            poses = ["/lgpf/poses"] if self.tap is None else []   # the sim node's, published while heard
            self._missing = ["synth node (/lgpf/prompt)", *self.required_nodes, *poses, *topics]
        names = None
        missing = []
        for item in self._missing:
            if item.startswith("synth node"):
                found = self.prompt_pub.get_subscription_count() >= 1
            elif item == "/lgpf/poses":
                found = n.count_publishers(item) >= 1
            elif item.endswith(("/observation", "/velocity_offset")):
                found = n.count_publishers(item) >= 1 and n.count_subscribers(item) >= 1
            else:
                if names is None:
                    names = {f"{ns.rstrip('/')}/{name}" for name, ns in n.get_node_names_and_namespaces()}
                found = item in names
            if not found:
                missing.append(item)
        self._missing = missing
        return missing

    def publish_prompt(self, prompt: str) -> None:
        self.prompt_pub.publish(self.String(data=prompt))

    def spin_once(self, timeout: float, budget: float = 0.05) -> None:
        """Waits up to timeout for a callback, then runs the ones ready after it for up to budget s."""
        ran = self.callbacks
        self.executor.spin_once(timeout_sec=timeout)
        end = time.monotonic() + budget
        while self.callbacks != ran and time.monotonic() < end:
            ran = self.callbacks
            self.executor.spin_once(timeout_sec=0.0)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def open_bag(path: Path, robots: int, dt: float, radius: float, half_width: float, actor: str = ""):
    """The run's rosbag2 recorder (lgpf_bringup.bag), its facts in metadata.yaml for lgpf-replay."""
    from lgpf_bringup.bag import BagError, GraphBagRecorder, RunBagWriter, swarm_topics
    try:
        return GraphBagRecorder(RunBagWriter(path, swarm_topics(robots), {"robots": robots, "dt": dt,
                                                                          "radius": radius, "half_width": half_width,
                                                                          "actor": actor, "time": "sim"}),
                                sim_time=True)   # the graph's nodes run on the sim node's /clock
    except (BagError, OSError) as e:
        raise BringupError(f"--bag {path}: {e}") from None


def wait_for_graph(monitor, procs, dead_policies, processes: int, robots: int, args, t_start: float) -> None:
    """Until every node is up and connected; BringupError past the start-up time or the timeout."""
    deadline = None if args.timeout is None else t_start + args.timeout
    # each process starts an interpreter; each robot's node brings topics for DDS discovery to match (at K = 1000 the
    # graph came up in 50 s on a quiet machine and in 140-190 s at load 9-13: benchmarks/results/graph_k1000_profile.txt)
    startup = args.startup_timeout or 30.0 + 0.5 * processes + 0.25 * robots
    startup_deadline = time.monotonic() + startup
    missing = monitor.graph_ready()
    while missing:
        raise_if_interrupted()
        check_alive(procs, dead_policies)
        now = time.monotonic()
        if now > startup_deadline or (deadline and now > deadline):
            within = f"{startup:.0f} s" if now > startup_deadline else f"--timeout {args.timeout:g} s"
            raise BringupError(f"the graph did not come up within {within}; still missing: "
                               f"{', '.join(missing[:6])}{' ...' if len(missing) > 6 else ''}")
        monitor.spin_once(0.1)
        announce_web(monitor)
        missing = monitor.graph_ready()


def announce_web(monitor) -> None:
    """Prints 'live view on URL' once: when the web view has said on /diagnostics where its server
    listens (it says so once the server is up) and a connection there is accepted."""
    from urllib.parse import urlsplit

    from lgpf_ros.ports import accepts
    url = monitor.web_url
    if url and not monitor.web_announced:
        where = urlsplit(url)
        if accepts(where.hostname, where.port or 80):
            monitor.web_announced = True
            print(f"lgpf-up: live view on {url}", flush=True)


class FormationWatch:
    """Publishes the prompt, then follows the chain shape by shape: prints the nodes' problems, new goal
    sets and completion; says when the last shape is formed (the synth node's hold rule, on wall time:
    a stale report about the previous set does not count) or the timeout has passed."""

    def __init__(self, args, run, monitor, recorder, t_start: float):
        from lgpf_pattern_synth.chain import FormationHold

        self.args, self.run, self.monitor, self.recorder, self.t_start = args, run, monitor, recorder, t_start
        self.deadline = None if args.timeout is None else t_start + args.timeout
        monitor.publish_prompt(args.prompt)
        self.prompt_time = self.last_print = time.monotonic()
        self.hold_rule = FormationHold(run.threshold, run.hold / run.rate_factor)
        self.shown_sets = 0
        self.shown_problems, self.problem_time = {}, {}

    def say(self, now: float, text: str, **kw) -> None:
        print(f"[{now - self.t_start:6.1f} s] {text}", flush=True, **kw)

    def step(self, now: float):
        """One look at the graph: (status, reason) once the run is over, else None."""
        monitor, recorder, labels = self.monitor, self.recorder, self.run.labels
        for name, message in monitor.problems.items():
            if self.shown_problems.get(name) != message and now - self.problem_time.get(name, -math.inf) > 5.0:
                self.shown_problems[name], self.problem_time[name] = message, now
                self.say(now, f"{name}: {message}")
        for warning in monitor.foreign_goal_sets():
            self.say(now, f"lgpf-up: {warning}", file=sys.stderr)
        if monitor.synth_error and monitor.goal_sets == 0:
            raise BringupError(f"synthesis failed: {monitor.synth_error}")
        if monitor.goal_sets == 0 and now - self.prompt_time > 10.0:
            monitor.publish_prompt(self.args.prompt)   # the synth node may have joined after the first one
            self.prompt_time = now
        if monitor.goal_sets > self.shown_sets:
            self._new_goal_sets(now)
        c = monitor.completion
        if monitor.goal_sets and c is not None and self.hold_rule.update(c, now):
            seg = recorder.segments[-1]
            if seg.formed_wall is None:
                seg.formed_wall = now
                self.say(now, f"shape {seg.shape}/{seg.shapes} {seg.label!r} formed (completion {c:.2f})")
            if seg.shape >= seg.shapes and not self.args.stay:   # the last shape of the newest prompt's chain
                return 0, "formed"
        if now - self.last_print >= 2.0:
            self.last_print = now
            cstr = "n/a" if c is None else f"{c:.2f}"
            sim_t = max(recorder.last_step, 0) * self.run.dt
            seg = recorder.segments[-1] if recorder.segments else None
            where = f"{seg.shape}/{seg.shapes} {seg.label!r}" if seg else f"1/{len(labels)}"
            self.say(now, f"shape {where} completion {cstr}  (sim t {sim_t:.1f} s)")
        if self.deadline and now > self.deadline:
            seg = recorder.segments[-1] if recorder.segments else None
            formed = seg is not None and seg.shape >= seg.shapes and seg.formed_wall is not None
            if not formed and monitor.problems:
                print("lgpf-up: timed out; what the nodes last reported:\n" + "\n".join(
                    f"  {name}: {message}" for name, message in monitor.problems.items()), file=sys.stderr)
            return (0, "formed") if formed else (1, "timeout")   # formed: --stay ran out
        return None

    def _new_goal_sets(self, now: float) -> None:
        recorder = self.recorder
        for prev, after in zip(recorder.segments[max(self.shown_sets - 1, 0):-1],
                               recorder.segments[max(self.shown_sets, 1):]) if self.shown_sets else []:
            if prev.formed_wall is None and after.shape == prev.shape + 1:   # the synth node's chain rule saw it formed first
                prev.formed_wall = now
                self.say(now, f"shape {prev.shape}/{prev.shapes} {prev.label!r} formed (the chain moved on)")
        self.shown_sets = self.monitor.goal_sets
        seg = recorder.segments[-1]
        self.say(now, f"shape {seg.shape}/{seg.shapes} {seg.label!r}: {len(seg.goals)} goals")
        self.hold_rule.reset(now)
