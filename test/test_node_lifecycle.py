"""A node's life from start to stop (lgpf_ros.node_runner), with real processes over real DDS: a
--params-file that is not there or does not parse is one fatal line and exit status 2; SIGINT and
SIGTERM stop a running graph, launched with the real `ros2 launch` or brought up by lgpf-up, with every
process exiting 0 and no traceback in any output or log (shutdown_check reads the run)."""
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import PYTHON, SESSION_TMP
from helpers import Probe, params
from shutdown_check import end, environment, follow_goals, lgpf_up_command, signal_and_read, start
from test_ros_cli import cli_env  # noqa: F401  (the fixture: the ROS CLI's environment)


def run_node(args, cwd, timeout=60):
    return subprocess.run([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, "PYTHONUNBUFFERED": "1"})


def test_a_params_file_that_is_not_there_is_one_fatal_line(ros_domain, tmp_path):
    out = run_node(["--ros-args", "--params-file", "config/swarm.yaml"], cwd=tmp_path)
    assert out.returncode == 2, out
    text = out.stdout + out.stderr
    assert "Traceback" not in text, text
    assert "cannot start: --params-file: no such file 'config/swarm.yaml'" in text, text
    assert str(tmp_path) in text, text   # the directory a relative path was read from


def test_a_params_file_that_does_not_parse_is_one_fatal_line(ros_domain, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [\n")
    out = run_node(["--ros-args", "--params-file", str(bad)], cwd=tmp_path)
    assert out.returncode == 2, out
    text = out.stdout + out.stderr
    assert "Traceback" not in text and "cannot start: " in text and "bad.yaml" in text, text


@pytest.mark.parametrize("value, words", [("-1", "robot_id must be set to the robot index >= 0"),
                                          ("-2", "robot_id must be a robot index >= 0 (or -1, the default: from the namespace), got -2")])
def test_robot_id_minus_one_means_not_given_and_is_refused_without_a_namespace(ros_domain, tmp_path, value, words):
    out = subprocess.run([PYTHON, "-m", "lgpf_policy.policy_node", *params(), "-p", f"robot_id:={value}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=60)
    text = out.stdout + out.stderr
    assert out.returncode == 2 and "Traceback" not in text and words in text, text


NODES = {   # each node executable alone, and when it is running (it reports on /diagnostics, or it logs it)
    "synth_node": (["lgpf_pattern_synth.synth_node"], ["-p", "robots:=4"], None),
    "sim_node": (["lgpf_sim.node.sim_node"], ["-p", "robots:=4"], None),
    "bridge_node": (["lgpf_robot_bridge.bridge_node"], ["-p", "robots:=4"], None),
    "formation_node": (["lgpf_robot_bridge.formation_node"], ["-p", "robots:=4"], None),
    "pose_relay": (["lgpf_robot_bridge.pose_relay_node"], ["-p", "robots:=4"], None),
    "policy_node": (["lgpf_policy.policy_node"], ["-p", "robot_id:=2"], None),
    "policy_container": (["lgpf_policy.policy_node", "--container"], ["-p", "robots:=4"], None),
    "web_view": (["lgpf_sim.node.web_node"], ["-p", "port:=0"], "live view on http://"),
}


@pytest.mark.parametrize("node", sorted(NODES))
def test_each_node_executable_stops_on_sigterm_with_status_0(ros_domain, tmp_path, node):
    """One node alone, spinning (its timers, its publishers): SIGTERM to its process group (SIGINT is
    what the launch tests below send every node)."""
    sig = signal.SIGTERM
    module, args, ready_line = NODES[node]
    run_dir = tmp_path / "run"
    proc = start([PYTHON, "-m", *module, *params(), *args], run_dir, environment(ros_domain, run_dir))
    probe = Probe()
    try:
        from diagnostic_msgs.msg import DiagnosticArray
        probe.subscribe("/diagnostics", DiagnosticArray)

        def running():
            if ready_line is not None:
                return ready_line in (run_dir / "out.log").read_text()
            return probe.count("/diagnostics") >= 2
        deadline = time.monotonic() + 60
        while not running() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert running(), (run_dir / "out.log").read_text()
        os.killpg(proc.pid, sig)
        status = proc.wait(timeout=30)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    log = (run_dir / "out.log").read_text()
    assert status == 0, log
    assert "Traceback" not in log, log


def launched(cli_env, tmp_path, ros_domain, *launch_args):
    run_dir = tmp_path / "run"
    return start(["ros2", "launch", *launch_args], run_dir, environment(ros_domain, run_dir, cli_env)), run_dir


def assert_clean(stopped, launcher_status=0):
    assert stopped.clean, stopped.summary()
    assert stopped.launcher_status == launcher_status, stopped.summary()


@pytest.mark.ros_cli
@pytest.mark.parametrize("how", ["sigint-group", "sigint-launch"])
def test_sim_launch_stops_cleanly_mid_formation(ros_domain, tmp_path, cli_env, how):  # noqa: F811
    """The issue's run: sim.launch.py robots:=7 dynamics:=diff_drive (synth, sim, policy container, bridge),
    a prompt, the robots moving, then Ctrl-C (SIGINT to every process at once) or SIGINT to the launch
    alone (it passes it on). SIGTERM is the nodes' own test above: `ros2 launch` on SIGTERM exits at once
    without stopping or reporting its processes (launch's own rule: "can result in orphaned processes")."""
    params_files = set(Path(SESSION_TMP).glob("launch_params_*"))
    proc, run_dir = launched(cli_env, tmp_path, ros_domain, "lgpf_bringup", "sim.launch.py", "robots:=7",
                             "dynamics:=diff_drive")
    probe = Probe()
    try:
        follow_goals(probe, 7)
        stopped = signal_and_read(proc, run_dir, how)
    finally:
        probe.close()
        end(proc, run_dir)
    assert len(stopped.started) == 4, stopped.summary()
    assert_clean(stopped)
    # launch_ros leaves a launch_params_* file per node given a parameter dict: in the session's folder
    # (conftest's TMPDIR), removed with it, not in /tmp for good
    assert set(Path(SESSION_TMP).glob("launch_params_*")) - params_files


@pytest.mark.ros_cli
def test_robot_and_base_launch_files_stop_cleanly(ros_domain, tmp_path, cli_env):  # noqa: F811
    """A per-robot deployment on one host: two robot.launch.py (policy node and bridge each) and
    base.launch.py simulate:=true (synth, formation, pose relay, sim), each stopped by Ctrl-C."""
    procs = []
    try:
        for i in range(2):
            run_dir = tmp_path / f"robot_{i}"
            procs.append((start(["ros2", "launch", "lgpf_bringup", "robot.launch.py", f"robot_id:={i}", "robots:=2"],
                                run_dir, environment(ros_domain, run_dir, cli_env)), run_dir))
        run_dir = tmp_path / "base"
        procs.append((start(["ros2", "launch", "lgpf_bringup", "base.launch.py", "robots:=2", "simulate:=true"],
                            run_dir, environment(ros_domain, run_dir, cli_env)), run_dir))
        probe = Probe()
        try:
            follow_goals(probe, 2)
            stopped = [signal_and_read(proc, run_dir, "sigint-group") for proc, run_dir in procs]
        finally:
            probe.close()
    finally:
        for proc, run_dir in procs:
            end(proc, run_dir)
    for s in stopped:
        assert_clean(s)
    assert [len(s.started) for s in stopped] == [2, 2, 4], [s.summary() for s in stopped]


def test_lgpf_up_stops_its_graph_cleanly_on_ctrl_c(ros_domain, tmp_path):
    """lgpf-up stops its nodes with SIGINT when it gets one: each exits 0 (lgpf-up itself: 130,
    'interrupted')."""
    run_dir = tmp_path / "run"
    proc = start(lgpf_up_command("--robots", "5", "--prompt", "a circle", "--stay", "--timeout", "600", "--log-dir",
                                 str(run_dir / "nodes")), run_dir, environment(ros_domain, run_dir))
    probe = Probe()
    try:
        follow_goals(probe, 5, prompt=None)
        stopped = signal_and_read(proc, run_dir, "sigint-launch")
    finally:
        probe.close()
        end(proc, run_dir)
    assert len(stopped.started) >= 3, stopped.summary()
    assert_clean(stopped, launcher_status=130)
    assert "interrupted, graph stopped" in (run_dir / "out.log").read_text()
