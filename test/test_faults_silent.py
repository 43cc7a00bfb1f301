"""Faults that once passed silently, each made visible: goal sets no swarm can follow, parameter changes
that cannot take effect or make no sense, lgpf-up flags out of range, a dead per-robot policy under
lgpf-up, and lgpf-up's temporary folders. Real processes over real DDS; the probe is a real participant."""
import math
import os
import signal
import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray
from rclpy.parameter import Parameter

from conftest import PYTHON, wait_for
from helpers import LATCHED, Probe, values
from test_faults_graph import STARTS, flat, goal_array

GOALS = [[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]]


def sim_statuses(probe, since=0):
    return [s for a in probe.all("/diagnostics")[since:] for s in a.status if s.name == "lgpf_sim"]


@pytest.fixture
def sim_and_probe(ros_domain, processes):
    sim = processes.start([PYTHON, "-m", "lgpf_sim.node.sim_node", "--ros-args", "-p", "robots:=4",
                           "-p", f"start_positions:={flat(STARTS)}", "-p", "diagnostics_period:=0.2"],
                          name="sim_node")
    probe = Probe()
    probe.watch_diagnostics()
    try:
        wait_for(lambda: sim_statuses(probe) or sim.poll() is not None, 30, message="the sim's first status")
        assert sim.poll() is None, processes.log(sim)
        yield sim, probe
    finally:
        probe.close()


@pytest.mark.parametrize("bad", [
    [[math.nan, 0.0]] * 4,
    [[math.inf, -math.inf], [1e308, 1e308], [0.0, math.nan], [-1e308, 0.0]],
    [[0.3, 0.3]] * 10,                                  # ten copies of one point: one robot would "cover" all
    [[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [-1.0, 1.0]],   # two goals 0.1 apart, closer than 2R
    [],
], ids=["nan", "inf-and-huge", "ten-copies", "two-too-close", "empty"])
def test_goal_set_no_swarm_can_follow_is_refused_loudly_and_the_last_goals_kept(sim_and_probe, processes, bad):
    sim, probe = sim_and_probe
    goals_pub = probe.publisher("/lgpf/goals", PoseArray, LATCHED)
    goals_pub.publish(goal_array(GOALS))
    wait_for(lambda: any(values(s).get("goals") == "4" for s in sim_statuses(probe)), 30,
             message="the sim following the good goals")
    seen = probe.count("/diagnostics")
    goals_pub.publish(goal_array(bad))
    wait_for(lambda: any(s.level == DiagnosticStatus.WARN and "last goal set:" in s.message
                         for s in sim_statuses(probe, seen)), 30, message="a WARN about the refused goal set")
    last = sim_statuses(probe, seen)[-1]
    assert values(last)["goals"] == "4", "the previous goals were replaced by a set no swarm can follow"
    assert last.message.count("goal") and len(last.message) < 500
    wait_for(lambda: "refused, keeping the previous 4 goals" in processes.log(sim), 30, message="the log line")
    # a good set afterwards clears the warning about goals
    seen = probe.count("/diagnostics")
    goals_pub.publish(goal_array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]]))
    wait_for(lambda: any("last goal set" not in s.message and values(s).get("goals") == "4"
                         for s in sim_statuses(probe, seen)), 30, message="the warning gone with a good set")


def test_goals_partly_outside_the_arena_are_left_out_with_a_warning(sim_and_probe, processes):
    sim, probe = sim_and_probe
    probe.publisher("/lgpf/goals", PoseArray, LATCHED).publish(
        goal_array(GOALS + [[10.0, 0.0], [math.nan, 1.0]]))
    wait_for(lambda: any(values(s).get("goals") == "4" and "2 of 6 goals are not finite or lie outside" in s.message
                         for s in sim_statuses(probe)), 30, message="4 goals followed, 2 named as left out")


def set_parameters(probe, node_name, **params):
    """ros2 param set through the node's real parameter services: [(successful, reason)]."""
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(probe.node, node_name)
    assert client.wait_for_services(timeout_sec=20.0), f"no parameter services of {node_name}"
    future = answered(lambda: client.set_parameters([Parameter(k, value=v) for k, v in params.items()]),
                      f"set_parameters on {node_name}")
    return [(r.successful, r.reason) for r in future.result().results]


def answered(send, message, attempts=6, wait=8.0):
    """Sends a parameter request until one is answered. A service seen as available can still lose its
    first reply (the server's reply writer has not matched the client's reader yet), and a lost reply
    never completes its future; setting or getting the same values again is harmless."""
    for _ in range(attempts):
        future = send()
        deadline = time.monotonic() + wait
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.05)
        if future.done():
            return future
        future.cancel()
    pytest.fail(f"no answer to {message} in {attempts} requests of {wait:.0f} s each")


def get_parameter(probe, node_name, name):
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(probe.node, node_name)
    assert client.wait_for_services(timeout_sec=20.0)
    future = answered(lambda: client.get_parameters([name]), f"get_parameters on {node_name}")
    return Parameter.from_parameter_msg(
        __import__("rcl_interfaces.msg", fromlist=["Parameter"]).Parameter(name=name, value=future.result().values[0])
    ).value


def test_sim_parameter_set_takes_effect_or_is_refused_with_a_reason(sim_and_probe):
    sim, probe = sim_and_probe
    refused = {"robots": 50, "dynamics": "warp", "rate_factor": -5.0}
    for name, value in refused.items():
        [(ok, reason)] = set_parameters(probe, "sim_node", **{name: value})
        assert not ok and name in reason, (name, reason)
    [(ok, reason)] = set_parameters(probe, "sim_node", rate_factor=math.inf)
    assert not ok and "rate_factor" in reason
    [(ok, reason)] = set_parameters(probe, "sim_node", lockstep_timeout=-1.0)
    assert not ok and "lockstep_timeout" in reason
    assert get_parameter(probe, "sim_node", "robots") == 4
    assert get_parameter(probe, "sim_node", "rate_factor") == 1.0
    # an integer for a float parameter, and a change that takes effect: the sim runs at 3x
    [(ok, reason)] = set_parameters(probe, "sim_node", rate_factor=3)
    assert ok, reason
    assert get_parameter(probe, "sim_node", "rate_factor") == 3.0
    seen = probe.count("/diagnostics")
    wait_for(lambda: [s for s in sim_statuses(probe, seen) if values(s).get("requested_rate_factor") == "3"
                      and float(values(s)["real_time_factor"]) > 1.5], 30, message="the sim stepping faster than 1x")
    results = set_parameters(probe, "sim_node", shield=True, assist=True)
    assert all(ok for ok, _ in results), results
    seen = probe.count("/diagnostics")
    wait_for(lambda: [s for s in sim_statuses(probe, seen) if any(k.startswith("shield_") for k in values(s))
                      and any(k.startswith("assist_") for k in values(s))], 30,
             message="the shield's and the assist's figures on /diagnostics")


def test_bridge_and_policy_parameter_sets(ros_domain, processes, tmp_path):
    from helpers import goal_seeking_actor
    actor = goal_seeking_actor(tmp_path / "actor")
    bridge = processes.start([PYTHON, "-m", "lgpf_robot_bridge.bridge_node", "--ros-args", "-p", "robots:=2"],
                             name="bridge_node")
    policy = processes.start([PYTHON, "-m", "lgpf_policy.policy_node", "--ros-args", "-p", "robot_id:=1",
                              "-p", "seed:=0", "-p", f"checkpoint:={actor}"], name="policy_1")
    probe = Probe()
    try:
        [(ok, reason)] = set_parameters(probe, "bridge_node", mode="cmd_vel")   # a base mid-motion would keep
        assert not ok and "read-only parameter: mode" in reason                # its last cmd_vel
        [(ok, reason)] = set_parameters(probe, "bridge_node", gain=-1.0)
        assert not ok and "gain" in reason
        results = set_parameters(probe, "bridge_node", shield=True, gain=0.3)
        assert all(ok for ok, _ in results), results
        [(ok, reason)] = set_parameters(probe, "bridge_node", robots=7)
        assert not ok and "robots" in reason
        [(ok, reason)] = set_parameters(probe, "/robot_1/policy", robot_id=7)
        assert not ok and "robot_id" in reason
        [(ok, reason)] = set_parameters(probe, "/robot_1/policy", action="greedy")
        assert not ok and "action must be one of" in reason
        [(ok, reason)] = set_parameters(probe, "/robot_1/policy", action="deterministic")
        assert ok, reason
        assert get_parameter(probe, "/robot_1/policy", "robot_id") == 1
        assert bridge.poll() is None and policy.poll() is None
    finally:
        probe.close()


LGPF_UP = [PYTHON, "-m", "lgpf_bringup.up", "--seed", "0", "--prompt", "a circle"]


@pytest.mark.parametrize("flags, message", [
    (["--timeout", "nan"], "argument --timeout: 'nan' is not finite (it takes a number > 0 (s))"),
    (["--rate-factor", "inf"], "argument --rate-factor: 'inf' is not finite (it takes a number > 0)"),
    (["--config-dir", "/nonexistent"], "--config-dir /nonexistent: no swarm.yaml there"),
    (["--hold", "-1"], "argument --hold: '-1' is out of range: it takes a number >= 0 (s)"),
    (["--formed-at", "5.0"], "argument --formed-at: '5.0' is out of range: it takes a number > 0 and <= 1"),
    (["--startup-timeout", "0"], "argument --startup-timeout: '0' is out of range: it takes a number > 0 (s)"),
], ids=["timeout-nan", "rate-inf", "config-dir", "hold", "formed-at", "startup"])
def test_lgpf_up_refuses_flags_out_of_range(flags, message, tmp_path):
    out = subprocess.run(LGPF_UP + flags, capture_output=True, text=True, timeout=60,
                         env={**os.environ, "TMPDIR": str(tmp_path)})
    assert out.returncode == 2, out
    assert message in out.stderr
    assert "Traceback" not in out.stderr


def test_lgpf_up_per_robot_survives_a_dead_policy_and_leaves_no_temp_folder(ros_domain, processes, tmp_path):
    tmp, logs = tmp_path / "tmp", tmp_path / "logs"
    tmp.mkdir()
    up = processes.start(LGPF_UP + ["--robots", "5", "--processes", "per-robot", "--formed-at", "0.6",
                                    "--timeout", "150", "--log-dir", str(logs)],
                         name="lgpf_up", env={"TMPDIR": str(tmp)})
    wait_for(lambda: "graph up" in processes.log(up) or up.poll() is not None, 90, message="lgpf-up's graph up")
    assert up.poll() is None, processes.log(up)
    # robot 2's own policy process, found by the parameter file only this lgpf-up writes
    found = subprocess.run(["pgrep", "-f", f"{logs}/policy_2.params.yaml"],
                           capture_output=True, text=True)
    pids = [int(p) for p in found.stdout.split()]
    assert pids, "policy_2's process not found"
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    wait_for(lambda: up.poll() is not None, 160, message="lgpf-up to finish")
    log = processes.log(up)
    assert up.returncode == 0, log
    assert "policy_2 exited" in log and "robot_2 holds still" in log
    assert "lgpf-up: formed" in log
    assert not list(tmp.glob("lgpf-up-*")), "lgpf-up left a temporary folder behind"
    assert (logs / "policy_2.log").is_file() and (logs / "policy_2.params.yaml").is_file()


def test_synth_parameter_sets_are_checked_and_taken_at_the_next_prompt(ros_domain, processes):
    from std_msgs.msg import String
    synth = processes.start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", "--ros-args", "-p", "robots:=10"],
                            name="synth_node")
    probe = Probe()
    try:
        goals = probe.subscribe("/lgpf/goals", PoseArray, LATCHED)
        for name, value, words in [("robots", "banana", "robots must be an integer"),
                                   ("completion_threshold", 5.0, "completion_threshold"),
                                   ("hold_time", -1.0, "hold_time"), ("backend", "gpt-17", "backend must be one of"),
                                   ("robots", 500, "use fewer robots")]:
            [(ok, reason)] = set_parameters(probe, "synth_node", **{name: value})
            assert not ok and words in reason, (name, reason)
        [(ok, reason)] = set_parameters(probe, "synth_node", robots=6)
        assert ok, reason
        prompts = probe.publisher("/lgpf/prompt", String)
        wait_for(lambda: probe.subscribers("/lgpf/prompt") >= 1, 30, message="the synth node subscribed")
        prompts.publish(String(data="a circle"))
        wait_for(lambda: goals and len(goals[-1].poses) == 6, 30, message="6 goals after robots:=6")
        assert synth.poll() is None
    finally:
        probe.close()


def test_lgpf_up_does_not_count_foreign_goal_sets_as_its_shapes(ros_domain, processes, tmp_path):
    up = processes.start(LGPF_UP[:-2] + ["--prompt", "a circle, then a circle", "--robots", "8",
                                         "--timeout", "120", "--log-dir", str(tmp_path / "logs")], name="lgpf_up")
    wait_for(lambda: "shape 1/2 'a circle': 8 goals" in processes.log(up) or up.poll() is not None, 90,
             message="lgpf-up's first shape")
    probe = Probe(name="someone_else")
    try:
        pub = probe.publisher("/lgpf/goals", PoseArray, LATCHED)
        wait_for(lambda: probe.subscribers("/lgpf/goals") >= 2, 30, message="sim and lgpf-up subscribed")
        foreign = goal_array([[-1.5, -1.5], [1.5, -1.5], [-1.5, 1.5], [1.5, 1.5]])
        # a stamp of its own: the synth node's first set carries 0 when it has not heard /clock yet, and an
        # unstamped foreign set would then share it
        foreign.header.stamp.sec = 424242
        pub.publish(foreign)
        wait_for(lambda: "that the synth node did not publish" in processes.log(up) or up.poll() is not None, 30,
                 message="lgpf-up's warning about the foreign goal set")
        assert "/someone_else" in processes.log(up)
    finally:
        probe.close()
    wait_for(lambda: up.poll() is not None, 130, message="lgpf-up to finish")
    log = processes.log(up)
    assert "shape 3/" not in log and "shape 2/2 'a circle': 8 goals" in log, log
    assert up.returncode == 0, log
