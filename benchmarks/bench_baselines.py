"""ORCA, CAPT and greedy on the same fixed-seed start/goal sets, scored with lgpf_sim.world.metrics and
printed next to the paper's Table I (../shared/reference/paper_results.yaml).

Episodes: starts Poisson-disc at 2.1 R, goals Poisson-disc at 4.5 R (the authors' random training
goals) or, with --shapes, built-in shapes from lgpf_pattern_synth; 75 steps of the MPE dynamics.
Reported: mean over episodes of completion, collisions (pair-steps), inter-agent distance (R) and
time to formation (steps; 75 when never formed).

Run: python benchmarks/bench_baselines.py [--episodes 20] [--shapes "the letter R" "a circle"]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src" / "lgpf_sim"))
from lgpf_sim.world import metrics  # noqa: E402
from lgpf_sim.world.baselines import CaptController, GreedyController, OrcaController  # noqa: E402
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.controllers import run_episode  # noqa: E402
from lgpf_sim.world.sampling import poisson_disc  # noqa: E402

CONTROLLERS = {"ORCA": OrcaController, "CAPT": CaptController, "Greedy": GreedyController}


def paper_table_1():
    """Table I of the paper as {K: {method: (completion, collisions, distance_R)}}, or {} if absent."""
    shared = Path(os.environ.get("LGPF_SHARED", REPO.parent / "shared"))
    path = shared / "reference" / "paper_results.yaml"
    try:
        import yaml
        table = yaml.safe_load(path.read_text())["table_1"]
    except (OSError, KeyError, ImportError, ValueError) as error:
        print(f"# paper Table I not available ({type(error).__name__}: {error}); printing ours only")
        return {}
    return {int(key[1:]): {m: tuple(v) for m, v in row.items()}
            for key, row in table.items() if key.startswith("K")}


def episode_sets(k, episodes, cfg, shapes):
    """The fixed-seed (starts, goals) pairs for K robots: the same for every controller."""
    sets = []
    for e in range(episodes):
        rng = np.random.default_rng(10_000 * k + e)
        starts = poisson_disc(k, cfg.start_spacing, cfg.half_width, rng)
        if shapes:
            goals = shapes[e % len(shapes)]
        else:
            goals = poisson_disc(k, cfg.goal_spacing, cfg.half_width, rng)
        sets.append((starts, goals))
    return sets


def shape_goals(prompts, k, cfg):
    from lgpf_pattern_synth import SynthConfig, synthesize
    synth = SynthConfig(robots=k, half_width=cfg.half_width, radius=cfg.radius, backend="builtin")
    return [np.asarray(synthesize(p, synth)) for p in prompts]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--shapes", nargs="*", default=None, help="prompts for lgpf_pattern_synth (builtin)")
    args = parser.parse_args()
    cfg = WorldConfig()
    paper = paper_table_1()

    goals_note = f"shapes {args.shapes}" if args.shapes else "random Poisson-disc goals at 4.5R"
    print(f"{args.episodes} episodes per K, {cfg.episode_steps} steps, starts Poisson-disc at 2.1R, "
          f"{goals_note}; R = {cfg.radius}, arena half-width {cfg.half_width}")
    header = (f"{'K':>3} {'controller':<12} | {'completion':>10} {'collisions':>10} {'dist (R)':>8} "
              f"{'t_form':>6} {'s/ep':>5} | paper: {'completion':>10} {'collisions':>10} {'dist (R)':>8}")
    print(header)
    print("-" * len(header))
    for k in args.robots:
        shapes = shape_goals(args.shapes, k, cfg) if args.shapes else None
        sets = episode_sets(k, args.episodes, cfg, shapes)
        for name, make in CONTROLLERS.items():
            scores, start = [], time.perf_counter()
            for starts, goals in sets:
                traj = run_episode(make(cfg), starts, goals, cfg)
                scores.append((metrics.completion_rate(traj[-1], goals, cfg.radius),
                               metrics.collisions(traj, cfg.radius),
                               metrics.inter_agent_distance(traj, cfg.radius),
                               metrics.time_to_formation(traj, goals, cfg.radius)))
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
