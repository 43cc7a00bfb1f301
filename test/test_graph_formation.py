"""Formation quality of the full graph with the shipped trained checkpoint, through lgpf-up over real
DDS: K = 10 forms a letter to completion >= 0.9; the graph scores what the offline episode scores; a chained prompt reaches its last shape; the
diff-drive robots behind the bridge form every goal of a circle: in target_position mode as a user gets it
(the assist off), in cmd_vel mode with the finishing assist on (so the assist's path through the graph runs too).
The holonomic runs use --lockstep at 4x so that machine load slows the sim rather than delaying commands.
lgpf-up's --timeout is wall time from its start, start-up included: generous, since a run that forms
ends at once (a loaded CI machine takes many seconds to start the graph)."""
import numpy as np
import pytest
from helpers import lgpf_up, shipped_checkpoint

from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_policy.checkpoint import load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import run_episode
from lgpf_sim.world.metrics import collisions, completion_rate
from lgpf_sim.world.sampling import poisson_disc

CHECKPOINT = shipped_checkpoint()   # the nodes' default actor at K = 10 (imitation_assigned): shipped, so these tests always run


def test_full_graph_k10_forms_a_letter(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "the letter K", "--formed-at", "0.9",
                            "--rate-factor", "4", "--lockstep", "--timeout", "150", timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["completion"] >= 0.9, metrics


def test_graph_reproduces_the_offline_episode(ros_domain, tmp_path):
    """The graph (sim node + policy container over DDS, lockstep) scores what lgpf_sim.run_episode
    scores for the same actor, starts and goals: the nodes add no error of their own."""
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "the letter R", "--formed-at", "1.0",
                            "--rate-factor", "4", "--lockstep", "--timeout", "40", "--action", "deterministic")
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    cfg = deployed_world()
    starts = poisson_disc(10, cfg.start_spacing, cfg.half_width - cfg.radius, np.random.default_rng(0))
    goals = synthesize("the letter R", SynthConfig(robots=10))
    steps = metrics["shapes"][0]["steps"]
    trajectory = run_episode(PolicyController(load_actor(CHECKPOINT), cfg), starts, goals, cfg, steps=steps)
    assert steps > 20  # the episode ran (the K = 10 actor forms the R in about 50 steps)
    assert abs(metrics["completion"] - completion_rate(trajectory[-1], goals, cfg.radius)) <= 0.1
    assert abs(metrics["collisions"] - collisions(trajectory, cfg.radius)) <= 5


def test_chained_prompt_reaches_its_last_shape(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle, then the letter E",
                            "--formed-at", "0.9", "--rate-factor", "4", "--lockstep", "--timeout", "150", timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert [s["shape"] for s in metrics["shapes"]] == ["a circle", "the letter E"]
    assert metrics["shapes"][-1]["completion"] >= 0.9


@pytest.mark.parametrize("bridge_mode,assist", [("target_position", []), ("cmd_vel", ["--assist", "10"])])
def test_diff_drive_robots_behind_the_bridge_form_a_shape(ros_domain, tmp_path, bridge_mode, assist):
    # every goal: the robots' position controller moves them at the speed the policy was trained
    # for (linear_gain 1/dt)
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle", "--dynamics", "diff_drive",
                            "--bridge-mode", bridge_mode, "--formed-at", "1.0", "--rate-factor", "2",
                            *assist, "--timeout", "200", timeout=290)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["completion"] == 1.0, metrics
