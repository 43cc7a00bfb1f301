"""The synth node's re-planning over real DDS (replanning.ReplanRules in the node): the test's probe
plays K = 4 robots (pose and velocity offset at 10 Hz each). Every robot falling silent within a second
is the base going deaf: the node says so and publishes no goal set for fewer robots, however long it lasts;
when the base hears the robots again and one of them stays silent, the shape is re-planned for 3. On sim
time the node judges on the simulation's clock: a simulation far slower than real time is no silence."""
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from conftest import PYTHON, wait_for
from helpers import LATCHED, RELIABLE, BEST_EFFORT, Probe, diag_values, params
from shutdown_check import end, environment, start

K = 4
LOSS_TIMEOUT = 2.0


class FakeSwarm:
    """The probe's K robots: each one's pose (robot i at x = -1 + 0.6 i) and offset topics; say(robots) publishes
    one word of each robot named; start(probe, goals) sends 'a circle' and waits for its K goals."""

    def __init__(self, probe):
        self.poses = [probe.publisher(f"/robot_{i}/pose", PoseStamped, BEST_EFFORT) for i in range(K)]
        self.offsets = [probe.publisher(f"/robot_{i}/velocity_offset", TwistStamped, BEST_EFFORT) for i in range(K)]

    def say(self, robots):
        for i in robots:
            pose = PoseStamped()
            pose.pose.position.x, pose.pose.position.y = -1.0 + 0.6 * i, -1.0
            self.poses[i].publish(pose)
            self.offsets[i].publish(TwistStamped())

    @staticmethod
    def start(probe, goals):
        prompt = probe.publisher("/lgpf/prompt", String, RELIABLE)
        wait_for(lambda: prompt.get_subscription_count() > 0, 60, message="the synth node subscribing to prompts")
        prompt.publish(String(data="a circle"))
        wait_for(lambda: goals and len(goals[-1][1].poses) == K, 60, message=f"{K} goals")


def test_a_deaf_base_keeps_the_goals_and_a_robot_silent_among_heard_ones_is_re_planned_for(ros_domain, tmp_path):
    run_dir = tmp_path / "synth"
    proc = start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *params(), "-p", f"robots:={K}",
                  "-p", f"loss_timeout:={LOSS_TIMEOUT}"], run_dir, environment(ros_domain, run_dir))
    probe = Probe()
    speaking = set(range(K))
    lock = threading.Lock()
    try:
        goals = probe.record(PoseArray, "/lgpf/goals", LATCHED)
        statuses = probe.record(DiagnosticArray, "/diagnostics", RELIABLE, keep=5000)
        swarm = FakeSwarm(probe)

        def speak():
            with lock:
                now = list(speaking)
            swarm.say(now)
        probe.node.create_timer(0.1, speak)
        swarm.start(probe, goals)

        def synth(since):
            out = []
            for t, msg in list(statuses):
                v = diag_values(msg, "lgpf_pattern_synth")
                if v is not None and t >= since:
                    out.append((t, v))
            return out

        # the base goes deaf: every robot silent, robots 0 and 1 half a second before 2 and 3 (each robot's
        # last message arrives at its own time), for well past loss_timeout
        t_deaf = time.monotonic()
        with lock:
            speaking.difference_update({0, 1})
        time.sleep(0.6)   # the stagger itself (the stimulus), not a wait for the node
        with lock:
            speaking.clear()
        deaf = wait_for(lambda: [t for t, v in synth(t_deaf) if v.get("base_deaf") == "true"], 30,
                        message="the synth node reporting the base deaf")
        wait_for(lambda: any(t > deaf[0] + 2 * LOSS_TIMEOUT + 1 for t, _ in synth(t_deaf)), 60,
                 message=f"{2 * LOSS_TIMEOUT + 1:g} s of the node's statuses while deaf")
        deaf_status = [v for t, v in synth(deaf[0]) if v.get("base_deaf") == "true"]
        assert deaf_status and "its own link or tracking is down" in deaf_status[-1]["_message"], deaf_status[-1:]
        assert all(v["lost_robots"] == "" and v["live_robots"] == str(K) for _, v in synth(t_deaf)), synth(t_deaf)
        assert [len(m.poses) for t, m in goals if t > t_deaf] == []

        # the base hears again, robot 3 does not come back: re-planned for 3
        t_back = time.monotonic()
        with lock:
            speaking.update({0, 1, 2})
        wait_for(lambda: [m for t, m in goals if t > t_back and len(m.poses) == K - 1], 60,
                 message=f"a goal set for {K - 1} robots")
        lost = [v for _, v in synth(t_back) if v["lost_robots"] == "robot_3"]
        assert lost and "re-planned for 3 of 4" in lost[-1]["_message"], synth(t_back)[-1:]
        assert [len(m.poses) for t, m in goals if t > t_deaf] == [K - 1]
    finally:
        probe.close()
        end(proc, run_dir, grace=20)


def test_on_sim_time_a_slow_simulation_is_no_silence_and_a_robot_that_stops_is_lost(ros_domain, tmp_path):
    """The graph on sim time, the simulation at 0.08x real time (a step of 0.1 s every 1.25 s): every robot
    speaks once a step, so on the wall clock none is heard within heard_within (1 s) and the base would be
    deaf throughout; on the simulation's clock every robot is heard. Robot 3 stops: lost after loss_timeout
    (1 s) of simulated time, the shape re-planned for 3."""
    run_dir = tmp_path / "synth_sim"
    proc = start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *params(), "-p", f"robots:={K}",
                  "-p", "loss_timeout:=1.0", "-p", "use_sim_time:=true"], run_dir, environment(ros_domain, run_dir))
    probe = Probe()
    lock = threading.Lock()
    state = {"step": 0, "speaking": set(range(K))}
    try:
        goals = probe.record(PoseArray, "/lgpf/goals", LATCHED)
        statuses = probe.record(DiagnosticArray, "/diagnostics", RELIABLE, keep=5000)
        clock = probe.publisher("/clock", Clock, RELIABLE)
        swarm = FakeSwarm(probe)

        def sim_step():   # one step of a simulation at 0.08x real time: /clock, then each robot's word
            with lock:
                state["step"] += 1
                ns, now = state["step"] * 100_000_000, list(state["speaking"])
            clock.publish(Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
            swarm.say(now)
        probe.node.create_timer(1.25, sim_step)
        swarm.start(probe, goals)

        def synth():
            return [v for _, m in list(statuses) if (v := diag_values(m, "lgpf_pattern_synth")) is not None]
        wait_for(lambda: any(v.get("heard_robots") == str(K) for v in synth()), 60,
                 message=f"the synth node hearing all {K} robots on the simulation's clock")
        with lock:
            stopped_at = state["step"]
            state["speaking"].discard(3)
        wait_for(lambda: [m for _, m in goals if len(m.poses) == K - 1], 90, message=f"a goal set for {K - 1} robots")
        with lock:
            steps = state["step"] - stopped_at
        assert 10 <= steps <= 30, steps   # lost after 1 s of simulated time (10 steps), checked every 0.5 s
        assert not any(v.get("base_deaf") == "true" for v in synth()), [v["_message"] for v in synth()][-3:]
        assert synth()[-1]["lost_robots"] == "robot_3"
    finally:
        probe.close()
        end(proc, run_dir, grace=20)


def test_with_swarm_streams_the_synth_node_hears_the_robots_through_the_sim_node_alone(ros_domain, tmp_path):
    """The simulated graph's way (swarm_streams, lgpf_bringup.graph): a real sim node (K = 4, holonomic) tells
    the synth node every robot's pose (lgpf/poses) and whose offsets it took (lgpf/answered), one message each a
    step; the probe plays the four policies. The synth node reads no robot topic, so each velocity offset has one
    reader, the sim node; robot 3 stops answering: lost, the shape re-planned for 3."""
    env = environment(ros_domain, tmp_path)
    sim = synth = probe = None
    lock = threading.Lock()
    speaking = set(range(K))
    try:
        sim = start([PYTHON, "-m", "lgpf_sim.node.sim_node", *params(), "-p", f"robots:={K}"], tmp_path / "sim", env)
        synth = start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *params(), "-p", f"robots:={K}",
                       "-p", "loss_timeout:=1.0", "-p", "use_sim_time:=true", "-p", "swarm_streams:=true"],
                      tmp_path / "synth", env)
        probe = Probe()
        goals = probe.record(PoseArray, "/lgpf/goals", LATCHED)
        statuses = probe.record(DiagnosticArray, "/diagnostics", RELIABLE, keep=5000)
        offsets = [probe.publisher(f"/robot_{i}/velocity_offset", TwistStamped, BEST_EFFORT) for i in range(K)]

        def answer():   # every policy still speaking answers, at the sim's 10 Hz
            with lock:
                now = list(speaking)
            for i in now:
                offsets[i].publish(TwistStamped())
        probe.node.create_timer(0.1, answer)
        wait_for(lambda: all(probe.subscribers(f"/robot_{i}/velocity_offset") == 1 for i in range(K))
                 and probe.publishers("/lgpf/answered") == 1 and probe.subscribers("/lgpf/answered") == 1
                 and probe.subscribers("/lgpf/poses") == 1, 60,
                 message="the sim node reading each offset, the synth node lgpf/answered and lgpf/poses")
        FakeSwarm.start(probe, goals)

        def synth_status():
            return [v for _, m in list(statuses) if (v := diag_values(m, "lgpf_pattern_synth")) is not None]
        wait_for(lambda: any(v.get("heard_robots") == str(K) and v.get("heard_poses") == str(K)
                             for v in synth_status()), 60,
                 message=f"the synth node hearing all {K} robots through the sim node")
        # the synth node holds no reader of a robot topic: the sim node is each offset's one reader
        assert all(probe.subscribers(f"/robot_{i}/velocity_offset") == 1 for i in range(K))
        assert all(probe.subscribers(f"/robot_{i}/pose") == 0 for i in range(K))
        with lock:
            speaking.discard(3)
        wait_for(lambda: [m for _, m in goals if len(m.poses) == K - 1], 60, message=f"a goal set for {K - 1} robots")
        assert synth_status()[-1]["lost_robots"] == "robot_3"
        assert not any(v.get("base_deaf") == "true" for v in synth_status())
        assert "no publisher on" not in (tmp_path / "synth" / "out.log").read_text(errors="replace")
    finally:
        if probe is not None:
            probe.close()
        for proc, name in ((synth, "synth"), (sim, "sim")):
            if proc is not None:
                end(proc, tmp_path / name, grace=20)


def test_with_swarm_streams_and_no_sim_node_the_synth_node_says_it_can_hear_no_robot(ros_domain, tmp_path):
    """swarm_streams where no sim node publishes lgpf/poses and lgpf/answered (a base, or a diff-drive sim): the
    synth node warns, after loss_timeout, that no robot can be heard, naming the two topics."""
    env = environment(ros_domain, tmp_path)
    synth = start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *params(), "-p", f"robots:={K}",
                   "-p", "loss_timeout:=1.0", "-p", "swarm_streams:=true"], tmp_path / "synth", env)
    try:
        log = tmp_path / "synth" / "out.log"
        wait_for(lambda: "no publisher on /lgpf/poses, /lgpf/answered" in log.read_text(errors="replace"), 60,
                 message="the synth node's warning that nothing publishes the swarm topics")
        assert "no robot can be heard" in log.read_text(errors="replace")
    finally:
        end(synth, tmp_path / "synth", grace=20)
