"""A step of the sensed/5 observation at large K: the neighbourhood assignment against each group's candidate goals
(lgpf_sim.world.assignment.neighbourhood_assignment) and against every goal (neighbourhood_assignment_dense), and
WorldObserver's whole sensed/5 step beside sensed/4's, along an episode of the shipped sensed/5 actor
(imitation_assigned) in the arena grown at K = 30's density; the two assignments' choices compared on every
step timed.

    python benchmarks/bench_assigned_k1000.py --robots 1000 --steps 20 --dense-steps 3
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np
from lgpf_policy.checkpoint import load_actor
from lgpf_sim.world.assignment import neighbourhood_assignment, neighbourhood_assignment_dense
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.observation import WorldObserver
from lgpf_sim.world.observation_kinds import KINDS
from lgpf_sim.world.sampling import poisson_disc
from scipy.spatial import cKDTree


def timed(fn, *args):
    start = time.process_time()
    out = fn(*args)
    return out, time.process_time() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, default=1000)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--dense-steps", type=int, default=3, help="steps on which the full version is timed too")
    args = p.parse_args()
    cfg = deployed_world().replace(observation="sensed_assigned", sensing_radius=4.0).for_robots(args.robots, 30)
    rng = np.random.default_rng(0)
    pos = poisson_disc(args.robots, cfg.start_spacing, cfg.half_width, rng)
    goals = poisson_disc(args.robots, cfg.goal_spacing, cfg.half_width, rng)
    vel = np.zeros_like(pos)
    actor = load_actor("imitation_assigned", cfg=cfg)
    assigned, claims = WorldObserver(cfg), WorldObserver(cfg.replace(observation="sensed_claims"))
    keep = KINDS["sensed_assigned"].keep
    rows = []
    for t in range(args.steps):
        previous = None if assigned._previous is None else assigned._previous.copy()
        obs, t_obs = timed(assigned.observe, pos, vel, goals)
        _, t_claims = timed(claims.observe, pos, vel, goals)
        held = assigned._memory
        local, t_local = timed(neighbourhood_assignment, pos, goals, held, cfg.radius, cfg.sensing_radius,
                               previous, keep)
        same = ""
        t_dense = float("nan")
        if t < args.dense_steps:
            dense, t_dense = timed(neighbourhood_assignment_dense, pos, goals, held, cfg.radius,
                                   cfg.sensing_radius, previous, keep)
            same = str(bool((dense == local).all()))
        group = np.mean([len(g) for g in cKDTree(pos).query_ball_point(pos, cfg.sensing_radius)])
        rows.append((t, t_obs, t_claims, t_local, t_dense, same, group))
        pos, vel = mpe_step(pos, vel, actor.offset(obs).astype(np.float64), cfg)
    print(f"# K = {args.robots}, half_width {cfg.half_width:.2f}, sensing radius {cfg.sensing_radius}, keep {keep}; "
          f"CPU s (process_time) per call; load average {os.getloadavg()[0]:.1f} at the end")
    print("| step | sensed/5 observe | sensed/4 observe | assignment (candidates) | assignment (every goal) | "
          "same choices | mean group size |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for t, a, b, c, d, same, group in rows:
        print(f"| {t} | {a:.3f} | {b:.3f} | {c:.3f} | {'–' if np.isnan(d) else f'{d:.3f}'} | {same or '–'} | "
              f"{group:.1f} |")
    mean = np.mean([r[1:4] for r in rows], axis=0)
    print(f"mean over {len(rows)} steps: sensed/5 {mean[0]:.3f} s, sensed/4 {mean[1]:.3f} s, assignment "
          f"{mean[2]:.3f} s; every goal {np.nanmean([r[4] for r in rows]):.3f} s")


if __name__ == "__main__":
    main()
