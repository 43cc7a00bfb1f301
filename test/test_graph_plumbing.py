"""The running graph over real DDS with checkpoints made by the test (lgpf_policy.checkpoint): the sim
node and the policy container close the loop, robots without commands hold still, lgpf-up chains
shapes, runs one process per robot and the diff-drive + bridge path, and times out with exit 1."""
import signal
import subprocess

import numpy as np
import pytest
import yaml
from conftest import wait_for
from helpers import (POLICY_SEED, PYTHON, REPO, Probe, diag_values, goals_msg, lgpf_up, node_cmd, qos,
                                seeded_config, write_greedy_checkpoint, write_random_checkpoint)


@pytest.fixture
def greedy(tmp_path):
    return write_greedy_checkpoint(tmp_path / "greedy")


def test_sim_and_policy_container_close_the_loop_and_silent_robots_hold_still(ros_domain, processes, tmp_path, greedy):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray, PoseStamped
    from std_msgs.msg import Float32
    from visualization_msgs.msg import MarkerArray

    k = 10
    sim = processes.start(node_cmd("lgpf_sim.node.sim_node", "-p", f"robots:={k}", "--params-file",
                                   str(_sim_overrides(tmp_path, rate_factor=4.0, diagnostics_period=0.25))),
                          name="sim_node")
    container = processes.start(node_cmd("lgpf_policy.policy_node", "-p", f"robots:={k}", "-p",
                                         f"checkpoint:={greedy}", "-p", f"seed:={POLICY_SEED}", container=True),
                                name="policy_container")
    probe = Probe()
    try:
        goals_pub = probe.node.create_publisher(PoseArray, "/lgpf/goals", qos(latched=True, depth=1))
        completion = probe.record(Float32, "/lgpf/completion", qos())
        diags = probe.record(DiagnosticArray, "/diagnostics", qos())
        markers = probe.record(MarkerArray, "/lgpf/markers", qos())
        poses = [probe.record(PoseStamped, f"/robot_{i}/pose", qos(best_effort=True), keep=5) for i in range(k)]
        n = probe.node
        wait_for(lambda: all(n.count_subscribers(f"/robot_{i}/observation") and
                             n.count_publishers(f"/robot_{i}/velocity_offset") for i in range(k))
                 and goals_pub.get_subscription_count() or sim.poll() is not None or container.poll() is not None,
                 40, message="sim node and 10 policy nodes")
        assert sim.poll() is None and container.poll() is None, processes.log(sim) + processes.log(container)
        start = _positions(poses)
        goals = np.array([(2.0 * np.cos(a), 2.0 * np.sin(a)) for a in np.linspace(0, 2 * np.pi, k, endpoint=False)])
        goals_pub.publish(goals_msg(goals))
        wait_for(lambda: completion and completion[-1][1].data >= 0.4, 40,
                 message="completion >= 0.4 with the nearest-goal actor")

        def sim_diag(fresh=None):
            """The newest sim diagnostic about these goals (with fresh_commands == fresh, if given)."""
            with probe.lock:
                recent = list(diags)
            for _, m in reversed(recent):
                v = diag_values(m, "lgpf_sim")
                if v and v.get("goals") == str(k):
                    return v if fresh is None or v.get("fresh_commands") == fresh else None
        # the first report after the goals came may predate every answer (fresh_commands 0.00): wait
        # for one from after the policies answered, not "the newest one"
        values = wait_for(lambda: sim_diag("1.00"), 30,
                          message="a sim diagnostic with goals 10 and fresh_commands 1.00")
        assert {"completion", "collisions", "inter_agent_distance", "time_to_formation"} <= set(values)

        def newest_marks():
            with probe.lock:
                latest = markers[-1][1] if markers else None
            marks = {m.ns: m for m in latest.markers} if latest else {}
            return marks if "goals" in marks and len(marks["goals"].points) == k else None
        marks = wait_for(newest_marks, 30, message="markers of the 10 goals")
        assert len(marks["robots"].points) == k and len(marks["goals"].points) == k
        assert wait_for(lambda: np.abs(_positions(poses) - start).max() > 0.5, 30,
                        message="the robots moved more than 0.5")

        processes.stop(container)                                  # every policy goes silent
        silent = wait_for(lambda: sim_diag("0.00"), 30, message="no fresh commands")
        # a step without one fresh command moves no robot: the poses from that step on are the held ones
        since = float(silent["sim_time"]) - 0.005
        wait_for(lambda: all(p and _sec(p[-1][1]) >= since for p in poses), 30,
                 message="poses from the silent step on")
        held = _positions(poses)
        stamp = _sec(poses[0][-1][1])
        wait_for(lambda: _sec(poses[0][-1][1]) >= stamp + 2, 30, message="2 more simulated seconds")
        np.testing.assert_array_equal(_positions(poses), held)     # held still, no coasting
    finally:
        probe.close()


def _sec(pose):
    return pose.header.stamp.sec + 1e-9 * pose.header.stamp.nanosec


def test_hosted_policies_on_sim_time_share_one_clock_subscription_and_stamp_in_sim_time(ros_domain, processes,
                                                                                          tmp_path):
    """use_sim_time on a container: its K hosted nodes stamp their offsets with the simulated clock, and the
    process subscribes to /clock once or twice (the container's own time source and the hosted nodes'), not K times."""
    from geometry_msgs.msg import TwistStamped
    k = 6
    greedy = write_greedy_checkpoint(tmp_path / "greedy", robots=k)   # the observation the sim computes at K = 6
    sim = processes.start(node_cmd("lgpf_sim.node.sim_node", "-p", f"robots:={k}", "--params-file",
                                   str(_sim_overrides(tmp_path, rate_factor=0.5))), name="sim_node")
    container = processes.start(node_cmd("lgpf_policy.policy_node", "-p", f"robots:={k}", "-p", "use_sim_time:=true",
                                         "-p", f"checkpoint:={greedy}", container=True), name="policy_container")
    probe = Probe()
    try:
        from rosgraph_msgs.msg import Clock
        clock = probe.record(Clock, "/clock", qos(best_effort=True), keep=5)
        offsets = [probe.record(TwistStamped, f"/robot_{i}/velocity_offset", qos(best_effort=True), keep=5)
                   for i in range(k)]
        from geometry_msgs.msg import PoseArray
        goals_pub = probe.node.create_publisher(PoseArray, "/lgpf/goals", qos(latched=True, depth=1))
        n = probe.node
        wait_for(lambda: all(n.count_publishers(f"/robot_{i}/velocity_offset") for i in range(k))
                 or container.poll() is not None, 40, message="the 6 hosted policy nodes")
        assert container.poll() is None, processes.log(container)
        goals_pub.publish(goals_msg(np.array([(1.5 * np.cos(a), 1.5 * np.sin(a))
                                              for a in np.linspace(0, 2 * np.pi, k, endpoint=False)])))
        wait_for(lambda: all(offsets) and clock, 40, message="an offset from every hosted node")
        with probe.lock:
            sim_now = clock[-1][1].clock.sec + 1e-9 * clock[-1][1].clock.nanosec
            stamps = [o[-1][1].header.stamp.sec + 1e-9 * o[-1][1].header.stamp.nanosec for o in offsets]
        # simulated time started at 0 with the sim node; the wall clock is ~1.8e9 s
        assert all(abs(t - sim_now) < 30 for t in stamps), (stamps, sim_now)
        # the sim node's, the probe's, and at most two of the container's
        assert n.count_subscribers("/clock") <= 4, n.count_subscribers("/clock")
    finally:
        probe.close()


def _sim_overrides(tmp_path, **values):
    path = tmp_path / "sim_overrides.yaml"
    path.write_text(yaml.safe_dump({"sim_node": {"ros__parameters": values}}))
    return path


def _positions(poses):
    wait_for(lambda: all(poses), 30, message="a pose from every robot")
    return np.array([[p[-1][1].pose.position.x, p[-1][1].pose.position.y] for p in poses])


def test_lgpf_up_chains_shapes_and_records(ros_domain, tmp_path, greedy):
    # lockstep waits up to lockstep_timeout wall s for the answers: 10 s here, so that a loaded machine (two CI runs
    # side by side took 0.5 s for 5.6 % of the steps) does not count as missed what lockstep exists to wait for
    config = seeded_config(tmp_path, sim={"lockstep_timeout": 10.0})
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle, then the letter L",
                            "--checkpoint", greedy, "--formed-at", "0.5", "--hold", "0.5", "--rate-factor", "4",
                            "--lockstep", "--timeout", "100", "--record", str(tmp_path / "run.gif"),
                            "--config-dir", str(config))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "shape 2/2 'the letter L'" in proc.stdout and "formed" in proc.stdout
    assert [s["shape"] for s in metrics["shapes"]] == ["a circle", "the letter L"]
    assert all(s["formed"] for s in metrics["shapes"])
    assert metrics["status"] == "formed" and metrics["completion"] >= 0.5
    assert metrics["completion"] == metrics["shapes"][-1]["completion"]
    assert metrics["missed_control_cycles"] < 0.05          # lockstep: commands answer their observation
    from PIL import Image
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames > 10
    assert (tmp_path / "run.png").is_file()


def test_lgpf_up_one_process_per_robot(ros_domain, tmp_path, greedy):
    proc, metrics = lgpf_up(tmp_path, "--robots", "3", "--prompt", "a triangle", "--processes", "per-robot",
                            "--checkpoint", greedy, "--formed-at", "0.6", "--rate-factor", "4", "--timeout", "100")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    logs = sorted(p.name for p in (tmp_path / "logs").glob("policy_*.log"))
    assert logs == ["policy_0.log", "policy_1.log", "policy_2.log"]
    assert metrics["processes"] == "per-robot" and metrics["completion"] >= 0.6


@pytest.mark.parametrize("mode", ["target_position", "cmd_vel"])
def test_lgpf_up_diff_drive_through_the_bridge(ros_domain, tmp_path, greedy, mode):
    # the plumbing, not the formation (test_graph_formation's): the greedy actor sends robots that share a
    # nearest goal to the same goal, and in cmd_vel mode the clearance brake holds them apart, so it ends with
    # 4 or 5 of the 10 goals covered
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle", "--dynamics", "diff_drive",
                            "--bridge-mode", mode, "--checkpoint", greedy, "--formed-at", "0.3", "--rate-factor", "3",
                            "--timeout", "100")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["dynamics"] == "diff_drive" and metrics["completion"] >= 0.3
    assert f"bridging 10 robots in {mode} mode" in (tmp_path / "logs" / "bridge_node.log").read_text()
    assert f"diff_drive robots driven by {mode}" in (tmp_path / "logs" / "sim_node.log").read_text()


def test_lgpf_up_times_out_with_exit_1_and_writes_metrics(ros_domain, tmp_path):
    random = write_random_checkpoint(tmp_path / "random")
    # 25 s of wall time from lgpf-up's start, start-up included: a loaded machine may take 10 s or more to
    # bring the graph up, and the run must time out while stepping, not while starting
    proc, metrics = lgpf_up(tmp_path, "--robots", "5", "--prompt", "a square", "--checkpoint", random,
                            "--formed-at", "1.0", "--rate-factor", "4", "--timeout", "25")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "timed out" in proc.stdout
    assert metrics["status"] == "timeout" and metrics["shapes"][0]["steps"] > 0


def test_lgpf_up_stops_its_graph_on_ctrl_c(ros_domain, tmp_path, greedy):
    cmd = [PYTHON, "-m", "lgpf_bringup.up", "--robots", "3", "--prompt", "a triangle", "--checkpoint", greedy,
           "--formed-at", "1.0", "--log-dir", str(tmp_path / "logs"), "--config-dir", str(seeded_config(tmp_path))]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if "graph up" in line:
                break
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, "".join(lines) + out
    assert "interrupted, graph stopped" in out
    # every node of this run was started with a parameter file in this run's log dir: none may be left
    assert list((tmp_path / "logs").glob("*.params.yaml"))
    assert subprocess.run(["pgrep", "-f", str(tmp_path / "logs")], capture_output=True).returncode == 1


def test_bad_parameters_are_clear_start_up_errors(ros_domain, processes, tmp_path, greedy):
    bad_sim = processes.start(node_cmd("lgpf_sim.node.sim_node", "--params-file",
                                       str(_sim_overrides(tmp_path, dynamics="teleport"))), name="sim_bad")
    no_id = processes.start(node_cmd("lgpf_policy.policy_node", "-p", f"checkpoint:={greedy}"), name="policy_no_id")
    mismatch = processes.start(node_cmd("lgpf_policy.policy_node", "-p", "robot_id:=0", "-p", f"checkpoint:={greedy}",
                                        "-p", "k_nearest:=4"), name="policy_mismatch")
    for proc in (bad_sim, no_id, mismatch):
        assert proc.wait(timeout=30) == 2, processes.log(proc)
    assert "dynamics must be one of holonomic, diff_drive" in processes.log(bad_sim)
    assert "robot_id must be set" in processes.log(no_id)
    assert "k_nearest is 4 but the actor observes the 5 nearest" in processes.log(mismatch)


def test_policy_nodes_run_on_numpy_alone():
    code = ("import sys, lgpf_policy.policy_node; "
            "sys.exit(1 if 'torch' in sys.modules else 0)")
    assert subprocess.run([PYTHON, "-c", code], cwd=REPO).returncode == 0, "the policy node imported torch"


@pytest.mark.parametrize("module", ["lgpf_sim.node.sim_node", "lgpf_robot_bridge.bridge_node"])
def test_sim_and_bridge_nodes_run_on_numpy_alone(module):
    # torch costs seconds of start-up and hundreds of MB per process; only training needs it
    code = (f"import sys, numpy as np, {module}; from lgpf_sim.world.observation import observe; "
            "rng = np.random.default_rng(0); observe(rng.random((12, 2)), np.zeros((12, 2)), rng.random((12, 2)), 5); "
            "sys.exit(1 if 'torch' in sys.modules else 0)")
    assert subprocess.run([PYTHON, "-c", code], cwd=REPO).returncode == 0, f"{module} imported torch"


def test_a_ctrl_c_lost_in_a_guarded_callback_still_stops_lgpf_up():
    # Python prints a KeyboardInterrupt raised inside a weakref or import-lock callback as ignored and drops
    # it (once in a CI run the test above met that: lgpf-up went on and formed its shape); the signal handler
    # remembers the signal, and the graph's wait loops raise it again through raise_if_interrupted.
    code = "\n".join([
        "import os, signal, weakref",
        "from lgpf_bringup.processes import interrupt_on_signals, raise_if_interrupted",
        "interrupt_on_signals()",
        "class Held: pass",
        "def on_collect(_):",
        "    os.kill(os.getpid(), signal.SIGINT)",
        "    for _ in range(100000): pass   # the handler runs here, inside the callback",
        "held = Held(); ref = weakref.ref(held, on_collect); del held",
        "print('went on', flush=True)",
        "try:",
        "    raise_if_interrupted()",
        "except KeyboardInterrupt:",
        "    raise SystemExit(130)",
    ])
    proc = subprocess.run([PYTHON, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert "Exception ignored" in proc.stderr and "KeyboardInterrupt" in proc.stderr, proc.stderr
    assert "went on" in proc.stdout
    assert proc.returncode == 130, proc.stdout + proc.stderr
