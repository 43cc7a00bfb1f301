"""ORCA, CAPT and greedy on lgpf-eval's fixed-seed episodes (lgpf_sim.world.episodes), scored with
lgpf_sim.world.metrics and printed next to the paper's Table I (lgpf_policy.evaluate.paper_table).

Episodes: starts Poisson-disc at 2.1 R, goals Poisson-disc at 4.5 R (the authors' random training
goals) or, with --shapes, built-in shapes from lgpf_pattern_synth; 75 steps of the MPE dynamics.
Reported: mean over episodes of completion, collisions (pair-steps), inter-agent distance (R) and
time to formation (steps; 75 when never formed).

Run: python benchmarks/bench_baselines.py [--episodes 20] [--shapes "the letter R" "a circle"]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for pkg in ("lgpf_sim", "lgpf_policy", "lgpf_pattern_synth"):
    sys.path.insert(0, str(REPO / "src" / pkg))
from lgpf_policy.evaluate import paper_table, shape_goal_sets  # noqa: E402
from lgpf_sim.world.baselines import CaptController, GreedyController, OrcaController  # noqa: E402
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.controllers import run_episode  # noqa: E402
from lgpf_sim.world.episodes import episode_sets  # noqa: E402
from lgpf_sim.world.metrics import METRICS, formation_metrics  # noqa: E402

CONTROLLERS = {"ORCA": OrcaController, "CAPT": CaptController, "Greedy": GreedyController}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--shapes", nargs="*", default=None, help="prompts for lgpf_pattern_synth (builtin)")
    args = parser.parse_args()
    cfg = WorldConfig()
    paper = paper_table()

    goals_note = f"shapes {args.shapes}" if args.shapes else "random Poisson-disc goals at 4.5R"
    print(f"{args.episodes} episodes per K, {cfg.episode_steps} steps, starts Poisson-disc at 2.1R, "
          f"{goals_note}; R = {cfg.radius}, arena half-width {cfg.half_width}")
    header = (f"{'K':>3} {'controller':<12} | {'completion':>10} {'collisions':>10} {'dist (R)':>8} "
              f"{'t_form':>6} {'s/ep':>5} | paper: {'completion':>10} {'collisions':>10} {'dist (R)':>8}")
    print(header)
    print("-" * len(header))
    for k in args.robots:
        sets = episode_sets(k, args.episodes, cfg, 0, shape_goal_sets(args.shapes, k, cfg))
        for name, make in CONTROLLERS.items():
            scores, start = [], time.perf_counter()
            for _, starts, goals in sets:
                m = formation_metrics(run_episode(make(cfg), starts, goals, cfg), goals, cfg.radius)
                scores.append([m[key] for key in METRICS])
            seconds = (time.perf_counter() - start) / len(sets)
            c, n, d, t = np.mean(scores, axis=0)
            ref = paper.get(k, {}).get(name)
            ref_text = (f"{ref[0]:>10.3f} {ref[1]:>10.2f} {ref[2]:>8.2f}" if ref else f"{'-':>10} {'-':>10} {'-':>8}")
            print(f"{k:>3} {name:<12} | {c:>10.3f} {n:>10.2f} {d:>8.2f} {t:>6.1f} {seconds:>5.2f} | "
                  f"       {ref_text}")
        for method, ref in paper.get(k, {}).items():
            if method not in CONTROLLERS:
                print(f"{k:>3} {'(' + method + ')':<12} | {'':>10} {'':>10} {'':>8} {'':>6} {'':>5} | "
                      f"       {ref[0]:>10.3f} {ref[1]:>10.2f} {ref[2]:>8.2f}")


if __name__ == "__main__":
    main()
