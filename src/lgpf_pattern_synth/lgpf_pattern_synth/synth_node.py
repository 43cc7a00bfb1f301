"""synth_node: /lgpf/prompt (std_msgs/String) -> /lgpf/goals (geometry_msgs/PoseArray, frame
world, transient local) and /diagnostics; steps through chained shapes on /lgpf/completion; re-plans
the current shape for the robots still live when one is lost (robot_<i>/pose and robot_<i>/velocity_offset
taken every half second by RobotStreams or, with swarm_streams, the sim node's lgpf/poses and lgpf/answered by
SwarmStreams; their arrival in degradation.RobotLiveness; when the goal set changes, and when the silence is the
base's own, by replanning.ReplanRules)."""
import dataclasses
import queue
import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TwistStamped
from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float32, String, UInt8MultiArray

from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters, field_docs
from lgpf_ros.node_runner import EXECUTOR_PARAM, run_nodes
from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE, deeper
from lgpf_sim.node.swarm_parameters import swarm_table
from lgpf_sim.node.wire import may_name_status, read_pose_array_xy, read_pose_xy

from .chain import ChainSequencer
from .config import BACKENDS, LLM_MODES, STRUCTURED_MODES, SynthConfig
from .errors import PROMPT_SHOWN, LLMConnectionError, LLMReplyError, SynthesisError, shorten
from .degradation import RobotLiveness, clear_of
from .replanning import ReplanRules, describe
from .synthesis import llm_client, split_chain, synthesize_chain

STATUS_NAME = "lgpf_pattern_synth: synth_node"
SWARM_STATUSES = ("lgpf_sim", "lgpf_robot_bridge")   # the statuses that say how many robots the swarm has
LIVENESS_PERIOD_S = 0.5   # s between two liveness steps (each takes every robot's newest messages first)
# An LLM request outstanding this long (or half the timeout, if less) turns the status WARN.
LLM_WAIT_WARN_S = 5.0



def parameter_table():
    """The synth node's parameters (config/synth.yaml; K and the swarm's arena from config/swarm.yaml). Every
    one is read at each prompt, so each may change while the node runs; SynthConfig checks the whole."""
    d, doc = SynthConfig(), field_docs(SynthConfig)
    positive = dict(low=0.0, low_open=True, dynamic=True)
    return {
        "backend": Param(d.backend, doc["backend"], choices=BACKENDS, dynamic=True),
        "base_url": Param(d.base_url, doc["base_url"], dynamic=True),
        "model": Param(d.model, doc["model"], dynamic=True),
        "api_key_env": Param(d.api_key_env, doc["api_key_env"], dynamic=True),
        "temperature": Param(d.temperature, "LLM sampling temperature", low=0.0, high=2.0, dynamic=True),
        "timeout": Param(d.timeout, doc["timeout"], **positive),
        "structured": Param(d.structured, doc["structured"], choices=STRUCTURED_MODES, dynamic=True),
        "llm_mode": Param(d.llm_mode, doc["llm_mode"], choices=LLM_MODES, dynamic=True),
        "max_prompt_chars": Param(d.max_prompt_chars, doc["max_prompt_chars"], low=1, dynamic=True),
        "max_tokens": Param(0, "cap on the LLM reply in tokens; 0 = derived from the request (SynthConfig.max_tokens)",
                            low=0, dynamic=True),
        "robots": Param(0, "K: goals per shape, one per robot (config/swarm.yaml); 0 = the running swarm's, "
                           "as the sim node or the bridge reports it on diagnostics", low=0, dynamic=True),
        **{name: dataclasses.replace(swarm, dynamic=True)   # the swarm's arena, taken at the next prompt
           for name, swarm in swarm_table("half_width", "radius").items()},
        "completion_threshold": Param(0.95, "a chain moves on when /lgpf/completion stays >= this ...",
                                      low=0.0, low_open=True, high=1.0, dynamic=True),
        "hold_time": Param(1.0, "... for this many seconds", low=0.0, dynamic=True),
        "loss_timeout": Param(3.0, "a robot seen live whose pose or velocity offset stays away this many s, while "
                                   "the base hears at least half the swarm, is lost: the shape is re-planned for the "
                                   "robots still live (0 = never; lgpf_pattern_synth.replanning)",
                              low=0.0, dynamic=True),
        "heard_within": Param(1.0, "a robot is heard when its pose and its offset both arrived within this many s; "
                                   "while fewer than half the robots are heard the base itself is deaf: no re-plan; "
                                   "a liveness step this much later than the one before finds the base itself behind: "
                                   "the rest of that gap counts toward no loss (more than the liveness step, "
                                   f"{LIVENESS_PERIOD_S:g} s, or every step would count as one)",
                              low=LIVENESS_PERIOD_S, low_open=True, dynamic=True),
        "return_time": Param(2.0, "a lost robot counts again once heard this many s without a break (doubled for "
                                  "each earlier loss of that robot, at most 60 s)", low=0.0, dynamic=True),
        "executor": EXECUTOR_PARAM,
        "swarm_streams": Param(False, "hear the robots through the sim node's two swarm topics, lgpf/poses (every "
                                      "robot's pose) and lgpf/answered (whose velocity offsets it took), one message "
                                      "each a step, instead of the 2K robot topics; the simulated graph sets it "
                                      "(lgpf_bringup.graph), a deployed base hears its robots on their own topics"),
        "replan_interval": Param(10.0, "s between two re-plans at least (doubled for each re-plan in the 60 s "
                                       "before, at most 8x); prompts and chain steps are never delayed",
                                 low=0.0, dynamic=True),
    }


class SynthNode(Node):
    def __init__(self):
        super().__init__("synth_node")
        self.swarm_robots = 0   # K as the running sim node or bridge reports it
        self.parameters = declare_parameters(self, parameter_table(), self.apply_parameters)
        self.config()  # bad parameters fail here, at start-up, not at the first prompt
        self.goals_pub = self.create_publisher(PoseArray, "lgpf/goals", LATCHED)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", RELIABLE)
        self.create_subscription(String, "lgpf/prompt", self.on_prompt, RELIABLE)
        self.create_subscription(Float32, "lgpf/completion", self.on_completion, RELIABLE)
        # raw: the policy container's array of K statuses is large and slow to convert, and only the sim
        # node's or the bridge's status is read (on_swarm_diagnostics)
        self.create_subscription(DiagnosticArray, "diagnostics", self.on_raw_diagnostics, RELIABLE, raw=True)
        self.create_timer(1.0, self.publish_status)
        # LLM calls take seconds: they run on this worker, never on the executor's thread.
        self.worker = Worker("synth", self.get_logger())
        self.lock = threading.Lock()
        self.publishing = threading.Lock()   # held while a message goes out; destroy_node closes it
        self.closed = False
        self.request_id = 0
        self.sequencer = ChainSequencer()
        self.level, self.message, self.extra = DiagnosticStatus.OK, "waiting for a prompt on /lgpf/prompt", {}
        self.llm_wait = None    # the LLM request in flight (llm_listener), for the WARN in publish_status
        self.goals_prompt = ""  # the chain's shape (shortened) that goal set is
        self.goals_ns = 0       # that stamp in ns: each goal set's is later than the one before
        self.goals_stamp = ""   # header stamp of the last goal set published, "sec.nanosec"
        # graceful degradation: who is live, and the chain now published with its goal sets by robot count
        self.liveness = RobotLiveness(0, self.parameters["loss_timeout"])
        self.replanner = ReplanRules(0, **self.replan_parameters(self.parameters))
        self.decision = None   # the replanner's last step
        self.lost = []         # robots the published goal set leaves out (halted where they stood)
        self.chain = None   # {"prompt", "request", "sets": {robots: goal sets}}
        self.streams = SwarmStreams(self) if self.parameters["swarm_streams"] else RobotStreams(self)
        self._unpublished_since, self._warned_unpublished = None, False
        self.watch_robots()
        # the liveness clock: the simulation's where the graph runs on it (/clock, the stamp of the sim's
        # newest step: a sim or a base that runs behind real time stretches every robot's silence alike),
        # else the steady clock (a system clock that jumps is no robot going silent)
        self.on_sim_time = bool(self.get_parameter("use_sim_time").value)
        self.liveness_clock = self.get_clock() if self.on_sim_time else Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(LIVENESS_PERIOD_S, self.check_liveness, clock=self.liveness_clock)

    def config(self, p=None, need_robots=False):
        """The SynthConfig of the parameters p (default: the node's); ValueError when they make no sense.
        K is the robots parameter, else the running swarm's; need_robots: ValueError when neither is known."""
        p = self.parameters if p is None else p
        robots = p["robots"] or self.swarm_robots
        if not robots and need_robots:
            raise ValueError("K is not known: robots is 0 and no sim node or bridge has reported its robots on "
                             "diagnostics yet; set -p robots:=K or give --params-file swarm.yaml")
        return SynthConfig(robots=robots or 1, half_width=p["half_width"], radius=p["radius"],
                           backend=p["backend"], base_url=p["base_url"], model=p["model"],
                           api_key_env=p["api_key_env"], temperature=p["temperature"], timeout=p["timeout"],
                           structured=p["structured"], llm_mode=p["llm_mode"], max_tokens=p["max_tokens"] or None,
                           max_prompt_chars=p["max_prompt_chars"])

    def on_raw_diagnostics(self, data: bytes):
        """A /diagnostics message, converted only when it may hold a swarm status."""
        if may_name_status(data, SWARM_STATUSES):
            self.on_swarm_diagnostics(deserialize_message(data, DiagnosticArray))

    def on_swarm_diagnostics(self, msg):
        for status in msg.status:
            if status.name in SWARM_STATUSES:
                robots = next((kv.value for kv in status.values if kv.key == "robots"), "")
                if robots.isdigit() and int(robots) != self.swarm_robots:
                    self.swarm_robots = int(robots)
                    self.watch_robots()
                    k = self.parameters["robots"]
                    if not k:
                        self.get_logger().info(f"K = {self.swarm_robots}: the robots of {status.hardware_id}")
                    elif k != self.swarm_robots:
                        self.get_logger().warning(f"robots is {k} but {status.hardware_id} runs {self.swarm_robots} "
                                                  f"robots: goal sets will not fit the swarm")

    def apply_parameters(self, changes):
        """A `ros2 param set` (lgpf_ros.node_params): taken at the next prompt, if SynthConfig accepts it."""
        p = {**self.parameters, **changes}
        self.config(p)
        self.parameters = p
        self.liveness.timeout = p["loss_timeout"]
        for name, value in self.replan_parameters(p).items():
            setattr(self.replanner, name, float(value))
        self.watch_robots()

    @staticmethod
    def replan_parameters(p):
        return {name: p[name] for name in ("loss_timeout", "return_time", "replan_interval", "heard_within")}

    # ---- graceful degradation -----------------------------------------------------------------
    def swarm_k(self):
        return self.parameters["robots"] or self.swarm_robots

    def watch_robots(self):
        """Makes the streams (RobotStreams or SwarmStreams) hear every robot of K, and liveness count them."""
        k = self.swarm_k()
        self.streams.watch(k)
        if k > self.liveness.robots:
            self.liveness.resize(k)
        if self.liveness.robots != self.replanner.robots:
            self.replanner.resize(self.liveness.robots)

    def live_robots(self):
        """How many robots the goals are for: K less the robots the re-planning rules left out (never
        fewer because the base itself went deaf: replanning.ReplanRules)."""
        k = self.swarm_k()
        return min(k, len(self.replanner.live)) if self.replanner.robots else k

    def check_liveness(self):
        t = self.liveness_clock.now().nanoseconds * 1e-9
        if t == 0.0:
            return   # on sim time, before the first /clock
        if self.replanner.last_step is not None and t < self.replanner.last_step:
            # the simulation started again: its arrival times are on the old run's clock (the rules restart
            # themselves at this step: replanning rule 6)
            self.get_logger().info("the simulation's clock went back: every robot counts as unseen again")
            with self.lock:
                self.liveness = RobotLiveness(self.liveness.robots, self.parameters["loss_timeout"])
            # what is queued may be the old run's: dropped, so that no robot counts as heard by it
            self.streams.take(RobotLiveness(self.liveness.robots, self.parameters["loss_timeout"]), t)
        self.warn_unpublished(t)
        self.streams.take(self.liveness, t)   # every robot's messages since the last step, all at once
        d = self.replanner.step(t, self.liveness.pose_time, self.liveness.offset_time)
        previous, k, log = self.decision, self.swarm_k(), self.get_logger()
        with self.lock:
            self.decision = d
            live = set(d.live)
            self.lost = [i for i in range(self.replanner.robots) if i not in live]
            chain = self.chain
        names = lambda robots: ", ".join(f"robot_{i}" for i in robots)   # noqa: E731
        if d.deaf_began:
            log.warning(describe(d, k, self.replanner.loss_timeout, self.replanner.heard_within))
        if d.deaf_ended:
            log.info(f"the base hears {d.heard} of {d.seen} robots again")
        if d.newly_lost:
            log.warning(f"{names(d.newly_lost)} lost (no pose or offset for > {self.replanner.loss_timeout:g} s "
                        f"while the others were heard)" + (f"; re-plan in {d.wait_s:.0f} s" if d.wait_s else ""))
        if d.back:
            log.info(f"{names(d.back)} heard again: live" + (f"; re-plan in {d.wait_s:.0f} s" if d.wait_s else ""))
        if d.replan:
            log.info(f"re-planning for {len(d.live)} of {k} robots")
            if chain is not None:
                self.worker.submit(self.replan, chain["request"], self.live_robots())
        if previous is None or (d.lost, d.live, d.deaf, d.wait_s > 0) != (previous.lost, previous.live, previous.deaf,
                                                                           previous.wait_s > 0):
            self.publish_status()

    def warn_unpublished(self, t):
        """Warns once when a topic the streams hear on has had no publisher for loss_timeout s."""
        missing = self.streams.unpublished()
        if not missing:
            self._unpublished_since = None
            return
        if self._unpublished_since is None or t < self._unpublished_since:
            self._unpublished_since, self._warned_unpublished = t, False
        if t - self._unpublished_since >= self.parameters["loss_timeout"] and not self._warned_unpublished:
            self._warned_unpublished = True
            self.get_logger().warning(f"no publisher on {', '.join(missing)} for {t - self._unpublished_since:.0f} s "
                                      "(with swarm_streams the sim node publishes them, in holonomic mode only): "
                                      "no robot can be heard")

    def replan(self, request, robots):
        """The current chain for `robots` robots (synthesized once per count), published at the current shape."""
        with self.lock:
            chain = self.chain
        if chain is None or chain["request"] != request:
            return
        goal_sets = chain["sets"].get(robots)
        if goal_sets is None:
            client = None
            try:
                cfg = dataclasses.replace(self.config(need_robots=True), robots=robots)
                if cfg.backend != "builtin":
                    client = llm_client(cfg)
                goal_sets = synthesize_chain(chain["prompt"], cfg, client)
            except (SynthesisError, ValueError) as exc:
                self.get_logger().error(f"re-planning for {robots} robots failed, goals kept: {exc}")
                return
            finally:
                if client is not None:
                    client.close()
        with self.lock:
            if request != self.request_id or robots != self.live_robots():
                return   # a newer prompt, or the live robots changed again (that re-plan follows)
            chain["sets"][robots] = goal_sets
            # the lost robots stand where they halted: no goal next to them
            halted = self.liveness.positions(self.lost)
            cfg = self.config()
            self.sequencer.goal_sets = [clear_of(g, halted, cfg.half_width, cfg.radius) for g in goal_sets]
            self.sequencer.hold.reset(self.now())
            goals = self.sequencer.current
        self.publish_goals(goals)
        self.get_logger().info(f"shape {self.sequencer.index + 1} re-planned for {robots} robots")

    def now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def on_prompt(self, msg):
        with self.lock:
            self.request_id += 1
            request = self.request_id
        self.set_status(DiagnosticStatus.OK, f"synthesizing {shorten(msg.data)!r}", {"prompt": shorten(msg.data)})
        self.worker.submit(self.synthesize, msg.data, request)

    def synthesize(self, prompt, request):
        shown, client, cfg = shorten(prompt), None, None
        try:
            cfg = self.config(need_robots=True)
            live = min(cfg.robots, self.live_robots())
            cfg = dataclasses.replace(cfg, robots=live)
            if cfg.backend != "builtin":
                client = llm_client(cfg, listener=self.llm_listener(cfg.base_url, cfg.timeout))
            goal_sets = synthesize_chain(prompt, cfg, client)
            halted = self.liveness.positions(list(self.lost))
            placed = [clear_of(g, halted, cfg.half_width, cfg.radius) for g in goal_sets]
        except (SynthesisError, ValueError) as exc:
            # The last valid goals stay published (transient local): robots never see a broken set.
            text = _error_text(exc, prompt)
            if isinstance(exc, (LLMConnectionError, LLMReplyError)) and cfg and cfg.base_url not in text:
                text += f" (LLM at {cfg.base_url})"
            self.set_status(DiagnosticStatus.ERROR, f"{type(exc).__name__}: {text}",
                            {"prompt": shown, "error": type(exc).__name__})
            self.get_logger().error(f"synthesis failed for {shown!r}: {text}")
            return
        except Exception as exc:  # a bug must not kill the worker silently
            text = shorten(_error_text(exc, prompt), 400)
            self.set_status(DiagnosticStatus.ERROR, f"internal error: {type(exc).__name__}: {text}",
                            {"prompt": shown})
            self.get_logger().error(f"internal error for {shown!r}: {type(exc).__name__}: {text}")
            return
        finally:
            with self.lock:
                self.llm_wait = None
            if client is not None:
                client.close()
        with self.lock:
            if request != self.request_id:
                return  # a newer prompt arrived meanwhile; its result wins
            goals = self.sequencer.start(placed, split_chain(prompt), self.now())
            self.chain = {"prompt": prompt, "request": request, "sets": {cfg.robots: goal_sets}}
        self.publish_goals(goals)
        self.set_status(DiagnosticStatus.OK, self.shape_message(),
                        {"prompt": shown, "backend": cfg.backend, "robots": str(cfg.robots)})

    def llm_listener(self, base_url, timeout):
        """The client's listener: keeps self.llm_wait (what publish_status turns into a WARN) and
        logs a WARN for every failed attempt, naming the server and the attempt."""
        warn_after = min(LLM_WAIT_WARN_S, timeout / 2)
        log = self.get_logger()

        def listen(event, attempt, attempts, **details):
            now = time.monotonic()
            with self.lock:
                if event == "attempt":
                    if attempt == 1 or self.llm_wait is None:
                        self.llm_wait = {"url": base_url, "since": now, "warn_after": warn_after, "problem": None}
                    self.llm_wait.update(attempt=attempt, attempts=attempts, retry_at=None)
                elif event == "retry" and self.llm_wait is not None:
                    self.llm_wait.update(problem=details["problem"], retry_at=now + details["wait"])
                elif event in ("answered", "gave_up"):
                    self.llm_wait = None
            if event == "retry":
                log.warning(f"LLM at {base_url}: attempt {attempt} of {attempts} failed: "
                         f"{shorten(details['problem'], 300)}; attempt {attempt + 1} in {details['wait']:.1f} s")
                self.publish_status()
            elif event == "gave_up":
                log.warning(f"LLM at {base_url}: attempt {attempt} of {attempts} failed: "
                         f"{shorten(details['problem'], 300)}; giving up")
        return listen

    def shape_message(self):
        s = self.sequencer
        return f"publishing shape {s.index + 1}/{len(s.goal_sets)}: {shorten(s.prompts[s.index])!r}"

    def on_completion(self, msg):
        self.sequencer.threshold = self.parameters["completion_threshold"]
        self.sequencer.hold_time = self.parameters["hold_time"]
        with self.lock:
            goals = self.sequencer.on_completion(float(msg.data), self.now())
        if goals is not None:
            self.publish_goals(goals)
            self.set_status(DiagnosticStatus.OK, self.shape_message(), {})

    def publish_goals(self, goals):
        msg = PoseArray()
        msg.header.frame_id = "world"
        now = self.get_clock().now()
        if now.nanoseconds == 0:   # sim time before the first /clock: 0 would name any unstamped goal set
            now = Clock().now()
        # the stamp names the goal set (goals_stamp): two sets within one tick of a paused or lockstep sim
        # clock must not share it, so it moves on by 1 ns at least
        with self.lock:
            ns = self.goals_ns = max(now.nanoseconds, self.goals_ns + 1)
        msg.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        for x, y in goals:
            pose = Pose()
            pose.position.x, pose.position.y = float(x), float(y)
            pose.orientation.w = 1.0
            msg.poses.append(pose)
        with self.lock:   # on /diagnostics too, so a listener can tell this node's sets from others'
            self.goals_stamp = f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"
            s = self.sequencer   # and the shape of the chain (its part of the prompt) that made it
            self.goals_prompt = shorten(s.prompts[s.index]) if 0 <= s.index < len(s.prompts) else ""
        self.publish(self.goals_pub, msg)

    def publish(self, publisher, msg):
        """publisher.publish(msg) unless the node is being destroyed (the worker's thread publishes too)."""
        with self.publishing:
            if not self.closed:
                publisher.publish(msg)

    def set_status(self, level, message, extra):
        with self.lock:
            self.level, self.message, self.extra = level, message, dict(extra)
        self.publish_status()

    def publish_status(self):
        with self.lock:
            level, message, extra = self.level, self.message, dict(self.extra)
            s = self.sequencer
            extra.update({"shape": str(s.index + 1), "shapes": str(len(s.goal_sets)), "goals_stamp": self.goals_stamp,
                          "goals_prompt": self.goals_prompt})
            wait = dict(self.llm_wait) if self.llm_wait else None
        if wait:
            level, message = _llm_wait_status(wait, time.monotonic(), level, message, extra)
        k, swarm = self.parameters["robots"], self.swarm_robots
        if k and swarm and k != swarm:
            level = max(level, DiagnosticStatus.WARN)
            message = f"robots is {k} but the running swarm has {swarm} robots; {message}"
        extra["swarm_robots"] = str(swarm)
        d, k = self.decision, self.swarm_k()
        extra["lost_robots"] = ",".join(f"robot_{i}" for i in (d.lost if d else ()))
        extra["live_robots"] = str(self.live_robots())
        if d is not None:
            extra["heard_robots"] = str(d.heard)
            extra["heard_poses"], extra["heard_offsets"] = str(d.heard_poses), str(d.heard_offsets)
            extra["base_deaf"] = str(d.deaf).lower()
            line = describe(d, k, self.replanner.loss_timeout, self.replanner.heard_within)
            if line:
                level = max(level, DiagnosticStatus.WARN)
                message = f"{line}; {message}"
        status = diagnostics.status(STATUS_NAME, level, message, extra)
        self.publish(self.diag_pub, diagnostics.diagnostic_array(self, [status]))

    def destroy_node(self):
        with self.publishing:   # after this no message goes out, from any thread
            self.closed = True
        self.worker.shutdown()
        self.streams.destroy()
        return super().destroy_node()


class RobotStreams:
    """Each robot's robot_<i>/pose and robot_<i>/velocity_offset as the synth node hears them: 2K raw
    subscriptions of depth 1 on a node of their own that no executor spins, so each holds its robot's
    newest message until take() takes them all, once per liveness step. A callback per message (20,000 a
    second at K = 1000) costs far more, and a node short of CPU runs them late and a few robots at a time,
    so that the robots it has not got to yet look silent; taken so, a robot counts as heard at the step
    that finds a message of its, however late the node itself gets to run."""

    def __init__(self, node: Node):
        self.node = _stream_node(node, "robots")
        self.poses, self.offsets = [], []

    @property
    def robots(self) -> int:
        return len(self.poses)

    def watch(self, robots: int) -> None:
        """Subscribes to the streams of the robots below `robots` not yet watched."""
        for i in range(len(self.poses), robots):
            self.poses.append(self.node.create_subscription(PoseStamped, f"robot_{i}/pose", _taken_not_called,
                                                            BEST_EFFORT, raw=True))
            self.offsets.append(self.node.create_subscription(TwistStamped, f"robot_{i}/velocity_offset",
                                                              _taken_not_called, BEST_EFFORT, raw=True))

    def take(self, liveness: RobotLiveness, t: float) -> None:
        """Gives liveness, as heard at t, each robot's newest pose (its position read from the bytes,
        lgpf_sim.node.wire) and offset that arrived since the last take."""
        for i, sub in enumerate(self.poses):
            if (data := _take(sub)) is not None:
                liveness.on_pose(i, t, *read_pose_xy(data))
        for i, sub in enumerate(self.offsets):
            if _take(sub) is not None:
                liveness.on_offset(i, t)

    def unpublished(self) -> list[str]:
        """The topics heard on that have no publisher: none here (a silent robot is the rules' to judge)."""
        return []

    def destroy(self) -> None:
        self.node.destroy_node()


class SwarmStreams:
    """The swarm as the sim node tells it, in two messages a step instead of 2K robot topics: lgpf/poses
    (every robot's pose, robot i's at i) and lgpf/answered (1 at i where the sim node took a velocity offset
    of robot i since its step before; one it drops as malformed does not count). Raw subscriptions on a node
    of their own that no executor spins, as RobotStreams': take() gives liveness, at each liveness step, a pose
    for every robot in the newest lgpf/poses and an offset for every robot that answered in any lgpf/answered
    since the last step. So each robot_<i>/velocity_offset has one reader, the sim node, and is sent to it alone (a best-effort topic with
    a second reader goes to every reader of the receiving process)."""

    ANSWERED_DEPTH = 50   # lgpf/answered messages kept between two takes: 5 s of 10 Hz steps

    def __init__(self, node: Node):
        self.node = _stream_node(node, "swarm")
        self.poses = self.node.create_subscription(PoseArray, "lgpf/poses", _taken_not_called, BEST_EFFORT, raw=True)
        self.answered = self.node.create_subscription(UInt8MultiArray, "lgpf/answered", _taken_not_called,
                                                      deeper(BEST_EFFORT, self.ANSWERED_DEPTH), raw=True)
        self.robots = 0

    def watch(self, robots: int) -> None:
        """Two topics whatever K: only the count of robots heard changes."""
        self.robots = max(self.robots, robots)

    def take(self, liveness: RobotLiveness, t: float) -> None:
        if (data := _take(self.poses)) is not None:
            _, xy = read_pose_array_xy(data)
            for i, (x, y) in enumerate(xy[:self.robots].tolist()):
                liveness.on_pose(i, t, x, y)
        answered = np.zeros(self.robots, bool)
        while (data := _take(self.answered)) is not None:
            flags = np.frombuffer(bytes(deserialize_message(data, UInt8MultiArray).data), np.uint8)[:self.robots]
            answered[:len(flags)] |= flags != 0
        for i in np.flatnonzero(answered).tolist():
            liveness.on_offset(i, t)

    def unpublished(self) -> list[str]:
        """Those of the two topics no one publishes (as on a base with no holonomic sim node)."""
        return [sub.topic_name for sub in (self.poses, self.answered)
                if not self.node.count_publishers(sub.topic_name)]

    def destroy(self) -> None:
        self.node.destroy_node()


def _stream_node(node: Node, suffix: str) -> Node:
    """A node of node's context that no executor spins, for subscriptions that are taken from."""
    return Node(f"{node.get_name()}_{suffix}", namespace=node.get_namespace(), context=node.context,
                use_global_arguments=False, enable_rosout=False, start_parameter_services=False)


def _take(subscription):
    """The subscription's oldest message (raw bytes) not yet taken, or None (at depth 1, its newest)."""
    with subscription.handle:
        taken = subscription.handle.take_message(subscription.msg_type, True)
    return None if taken is None else taken[0]


def _taken_not_called(_data):
    """RobotStreams' and SwarmStreams' subscriptions are taken from, never spun: rclpy wants a callback all the
    same."""


class Worker:
    """One daemon thread that runs the submitted calls in order. A daemon, so that a node being stopped
    does not wait for an LLM request in flight (its answer is dropped: the node publishes nothing once
    destroy_node began); an exception a call raises is logged, and the next call runs."""

    def __init__(self, name, logger):
        self.jobs, self.logger = queue.SimpleQueue(), logger
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.thread.start()

    def submit(self, fn, *args):
        self.jobs.put((fn, args))

    def shutdown(self):
        """Drops the calls not yet started; the one running finishes on its own."""
        while True:
            try:
                self.jobs.get_nowait()
            except queue.Empty:
                break
        self.jobs.put(None)

    def _run(self):
        while (job := self.jobs.get()) is not None:
            fn, args = job
            try:
                fn(*args)
            except Exception as exc:  # a bug must not end the worker
                self.logger.error(f"internal error in {getattr(fn, '__name__', fn)}: {type(exc).__name__}: {exc}")


def _llm_wait_status(wait, now, level, message, extra):
    """WARN 'waiting 12 s for the LLM at URL (attempt 2 of 3)' once a request has been outstanding
    wait['warn_after'] seconds or an attempt has failed; else (level, message) unchanged."""
    waited = now - wait["since"]
    if waited < wait["warn_after"] and not wait["problem"]:
        return level, message
    where = f"attempt {wait['attempt']} of {wait['attempts']}"
    if wait["retry_at"] is not None:
        where += f" failed; attempt {wait['attempt'] + 1} in {max(0.0, wait['retry_at'] - now):.0f} s"
    extra.update({"llm_server": wait["url"], "attempt": str(wait["attempt"]), "attempts": str(wait["attempts"]),
                  "waiting_s": f"{waited:.1f}"})
    if wait["problem"]:
        extra["last_problem"] = shorten(wait["problem"], 300)
    return DiagnosticStatus.WARN, f"waiting {waited:.0f} s for the LLM at {wait['url']} ({where})"


def _error_text(exc, prompt):
    """str(exc) with the prompt (or a chained part of it), where it is long, shortened."""
    text = str(exc)
    if len(prompt) <= PROMPT_SHOWN:
        return text
    try:
        parts = split_chain(prompt)
    except SynthesisError:
        parts = []
    for part in sorted({prompt, prompt.strip(), *parts}, key=len, reverse=True):
        for form in (part, repr(part)[1:-1]):
            if len(form) > PROMPT_SHOWN and form in text:
                text = text.replace(form, shorten(form))
    return text


def main(args=None):
    run_nodes("synth_node", lambda: [SynthNode()], args=args, executor=lambda nodes: nodes[0].parameters["executor"])


if __name__ == "__main__":
    main()
