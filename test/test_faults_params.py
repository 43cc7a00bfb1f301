"""Bad parameters are a clear error at start-up: every node exits non-zero with a readable message
naming the parameter, instead of starting and crashing (or misbehaving) later. All cases start in
parallel (each process is real: rclpy, parameters from the command line)."""
import pytest

from conftest import PYTHON, wait_for
from fault_probe import goal_seeking_actor

SIM = [PYTHON, "-m", "lgpf_sim.sim_node", "--ros-args"]
BRIDGE = [PYTHON, "-m", "lgpf_robot_bridge.bridge_node", "--ros-args"]
POLICY = [PYTHON, "-m", "lgpf_policy.policy_node", "--ros-args"]
SYNTH = [PYTHON, "-m", "lgpf_pattern_synth.synth_node", "--ros-args"]


def p(**params):
    out = []
    for k, v in params.items():
        out += ["-p", f"{k}:={v}"]
    return out


CASES = {
    "sim negative radius": (SIM + p(radius=-0.15), "radius must be a positive"),
    "sim K = 0": (SIM + p(robots=0), "robots must be >= 1"),
    "sim arena too small for K": (SIM + p(robots=400), "use fewer robots"),
    "sim unknown dynamics": (SIM + p(dynamics="hovercraft"), "dynamics must be one of"),
    "sim radius of the wrong type": (SIM + p(radius="wide"), "radius"),
    "bridge negative radius": (BRIDGE + p(radius=-1.0), "radius must be a positive"),
    "bridge K = 0": (BRIDGE + p(robots=0), "robots must be an integer >= 1"),
    "bridge unknown mode": (BRIDGE + p(mode="teleport"), "mode must be one of"),
    "bridge negative assist patience": (BRIDGE + p(assist=True, assist_patience=-1.0), "assist_patience must be >= 0"),
    "sim negative assist patience": (SIM + p(assist=True, assist_patience=-1.0), "patience must be a finite number >= 0"),
    "synth unknown backend": (SYNTH + p(backend="gpt-17"), "backend must be one of"),
    "synth K = 0": (SYNTH + p(robots=0), "robots must be a whole number >= 1"),
    "synth negative radius": (SYNTH + p(radius=-0.15), "radius must be > 0"),
    "synth arena too small for K": (SYNTH + p(robots=500), "cannot be 0.45 apart"),
    "policy without robot_id": (POLICY + p(checkpoint="ACTOR"), "robot_id must be set"),
    "policy missing checkpoint": (POLICY + p(robot_id=0, checkpoint="/nonexistent/actor.npz"), "no actor checkpoint"),
    "policy checkpoint spec mismatch": (POLICY + p(robot_id=0, checkpoint="ACTOR", k_nearest=3), "k_nearest is 3"),
    "policy checkpoint arena mismatch": (POLICY + p(robot_id=0, checkpoint="ACTOR", half_width=5.0), "half_width"),
    "policy unknown action": (POLICY + p(robot_id=0, checkpoint="ACTOR", action="greedy"), "action must be one of"),
}


def test_bad_parameters_fail_at_start_up_with_a_readable_message(processes, ros_domain, tmp_path):
    actor = goal_seeking_actor(tmp_path / "actor")
    started = {name: processes.start([a.replace("ACTOR", actor) for a in argv], name=name.replace(" ", "_"))
               for name, (argv, _) in CASES.items()}
    wait_for(lambda: all(proc.poll() is not None for proc in started.values()), timeout=120,
             message="every node with bad parameters to exit")
    problems = []
    for name, proc in started.items():
        log = processes.log(proc)
        expected = CASES[name][1]
        if proc.returncode == 0:
            problems.append(f"{name}: exited 0")
        if expected not in log:
            problems.append(f"{name}: no {expected!r} in its output:\n{log[-600:]}")
        if "Traceback" in log:
            problems.append(f"{name}: a traceback instead of a message:\n{log[-600:]}")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("argv", [SIM + p(robots=3), BRIDGE + p(robots=3)], ids=["sim", "bridge"])
def test_good_parameters_start(processes, ros_domain, argv):
    # the same executables with sane parameters stay up (the failures above are the parameters' doing)
    proc = processes.start(argv, name="good")
    wait_for(lambda: "robots" in processes.log(proc) or proc.poll() is not None, 60, message="node up")
    assert proc.poll() is None, processes.log(proc)
