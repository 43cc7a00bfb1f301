"""The safety shield (lgpf_sim.safety.shield.SafetyShield) measured: the same fixed-seed episodes with and
without it, at K = 10, 20, 30 and 100, through lgpf-eval's own machinery (lgpf_policy.evaluate, the
code path of `lgpf-eval --shield`). Prints one table: collisions (pair-steps), completion, time to
formation (steps), the completion lost to the shield, and the shield's cost per step.

The evaluation set is lgpf-eval's: random Poisson-disc goals 4.5 R apart, starts 2.1 R apart, 75
steps. 100 robots do not fit the paper's 6 x 6 arena at that spacing, so from K > 30 the arena grows
with sqrt(K) to keep the robot density of K = 30 (as benchmarks/bench_env.py does): half-width 5.48
at K = 100. A learned policy is bound to the arena it was trained in (its checkpoint says so): for
it, K = 100 stays in the 6 x 6 arena with goals at the synthesizer's 3 R spacing instead (marked).

Controllers: the shipped learned policy when one exists (pic, maddpg), else the greedy baseline,
plus any named with --controllers (greedy, capt, orca, pic, maddpg).

Run: python benchmarks/bench_shield.py [--episodes 20] [--robots 10 20 30 100] [--controllers greedy pic]
     [--checkpoint pic=runs/pic_k10/best.npz]   # a policy not shipped yet
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
for pkg in ("lgpf_sim", "lgpf_policy"):
    sys.path.insert(0, os.path.join(ROOT, "src", pkg))

from lgpf_policy.checkpoint import CheckpointMismatch, shipped_checkpoints  # noqa: E402
from lgpf_policy.evaluate import SafeController, episode_sets, make_controller, score_episode  # noqa: E402
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.controllers import run_episode  # noqa: E402


def arena_half_width(k: int) -> float:
    """3.0 (the paper's arena) up to 30 robots, then grown with sqrt(K) to keep the robot density."""
    return max(3.0, 3.0 * math.sqrt(k / 30))


def default_controllers() -> list[str]:
    learned = [c for c in ("pic", "maddpg") if any(n.startswith(c + "_") for n in shipped_checkpoints())]
    return learned or ["greedy"]


def run(controller, sets, cfg):
    scores, seconds, steps = [], 0.0, 0
    stats = {"robots_changed": 0, "infeasible": 0, "max_violation": 0.0}
    for _, starts, goals in sets:
        start = time.perf_counter()
        trajectory = run_episode(controller, starts, goals, cfg)
        seconds += time.perf_counter() - start
        steps += len(trajectory)
        scores.append(score_episode(trajectory, goals, cfg.radius))
        if isinstance(controller, SafeController) and controller.safety.shield is not None:
            s = controller.safety.shield.stats
            stats["robots_changed"] += s["robots_changed"]
            stats["infeasible"] += s["infeasible"]
            stats["max_violation"] = max(stats["max_violation"], s["max_violation"])
    mean = {m: float(np.mean([s[m] for s in scores])) for m in scores[0]}
    return mean, 1e3 * seconds / steps, stats


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30, 100])
    p.add_argument("--episodes", type=int, default=20, help="episodes per K (the same set with and without)")
    p.add_argument("--controllers", nargs="+", default=None, help="default: shipped policies, else greedy")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint", nargs="*", default=[], metavar="CTRL=PATH", help="as lgpf-eval --checkpoint")
    ns = p.parse_args(argv)
    overrides = dict(kv.split("=", 1) for kv in ns.checkpoint)
    controllers = ns.controllers or (list(overrides) if overrides else default_controllers())
    print(f"# shield benchmark: {ns.episodes} episodes per K, lgpf-eval's random goal set (seed {ns.seed}), "
          f"75 steps; controllers {', '.join(controllers)}")
    header = ("| K | arena | controller | collisions off | collisions on | completion off | completion on "
              "| completion lost | time to formation off | on | robot-steps changed | infeasible | ms/step off | on |")
    print(header)
    print("|" + " --- |" * (header.count("|") - 1))
    worst_loss, all_safe = 0.0, True
    for K in ns.robots:
        for name in controllers:
            hw, arena = arena_half_width(K), ""
            cfg = WorldConfig(half_width=hw)
            try:
                make_controller(name, K, cfg, overrides, shield=False)
            except CheckpointMismatch:
                cfg = WorldConfig(goal_spacing=3 * WorldConfig().radius)
                hw, arena = cfg.half_width, ", goals 3R"
            sets = episode_sets(K, ns.episodes, cfg, (), ns.seed)
            off, ms_off, _ = run(make_controller(name, K, cfg, overrides, shield=False), sets, cfg)
            on, ms_on, stats = run(make_controller(name, K, cfg, overrides, shield=True), sets, cfg)
            lost = (off["completion"] - on["completion"]) / off["completion"] if off["completion"] > 0 else 0.0
            worst_loss = max(worst_loss, lost)
            all_safe &= on["collisions"] == 0
            print(f"| {K} | {2 * hw:.2f}²{arena} | {name} | {off['collisions']:.1f} | {on['collisions']:.1f} "
                  f"| {off['completion']:.3f} | {on['completion']:.3f} | {100 * lost:+.1f} % "
                  f"| {off['time_to_formation']:.1f} | {on['time_to_formation']:.1f} "
                  f"| {stats['robots_changed'] / (ns.episodes * 75 * K):.1%} | {stats['infeasible']} "
                  f"| {ms_off:.2f} | {ms_on:.2f} |", flush=True)
    print(f"\ntarget: zero collisions with the shield -> {'met' if all_safe else 'NOT met'}; "
          f"completion lost <= 5 % -> {'met' if worst_loss <= 0.05 else 'NOT met'} (worst {100 * worst_loss:.1f} %)")
    print("collisions: pair-steps closer than 2R per episode (mean); completion: goals with a robot closer "
          "than R at the last step (mean); time to formation: first step at completion 1.0, 75 when never; "
          "robot-steps changed: share of robot-steps whose command the shield altered; infeasible: robot-steps "
          "whose half-planes conflicted (solved with least violation)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
