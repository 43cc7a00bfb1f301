"""Where the time to formation goes: for each controller, the robot that covers the last goal of an episode,
its straight-line distance to that goal at the start, the path it drove, and the steps it spent slow (below a
tenth of the terminal speed) off every goal; beside it the same for every robot. Same episodes as lgpf-eval.

    python benchmarks/formation_time_breakdown.py --robots 10 20 30 --episodes 30 --controllers imitation_claims capt
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
from lgpf_policy.evaluate import make_controller
from lgpf_sim.world import episodes as lgpf_episodes
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import run_episode


def breakdown(traj: np.ndarray, starts: np.ndarray, goals: np.ndarray, cfg: WorldConfig) -> dict:
    """Figures of one episode's trajectory [T, K, 2] (positions after each step)."""
    R, v_max = cfg.radius, cfg.terminal_speed * cfg.dt       # world units per step at full speed
    T = len(traj)
    d = np.linalg.norm(traj[:, :, None, :] - goals[None, None], axis=-1)     # [T, K, G]
    covered = d.min(axis=1) < R                                              # [T, G]
    formed = np.flatnonzero(covered.all(axis=1))
    t_form = int(formed[0]) if len(formed) else T
    # when each goal is covered for good (from then on to t_form); the last one decides t_form
    settle = np.array([next((t for t in range(t_form, -1, -1) if t < T and not covered[t, g]), -1) + 1
                       for g in range(len(goals))])
    last_goal = int(np.argmax(settle))
    t_last = min(t_form, T - 1)
    robot = int(np.argmin(d[t_last, :, last_goal]))
    path = np.concatenate([starts[None, robot], traj[:t_last + 1, robot]])
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    off_goal = d[:t_last + 1, robot].min(axis=1) >= R
    straight = float(np.linalg.norm(goals[last_goal] - starts[robot]))
    return {"t_form": t_form, "straight_steps": straight / v_max, "path_ratio": float(steps.sum()) / max(straight, 1e-9),
            "slow_off_goal": int(((steps < 0.1 * v_max) & off_goal).sum()),
            "last_speed": float(steps[off_goal].mean() / v_max) if off_goal.any() else 0.0,
            "all_mean_speed": float(np.linalg.norm(np.diff(traj[:t_last + 1], axis=0), axis=-1).mean() / v_max)
            if t_last > 0 else 0.0}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--controllers", nargs="+", default=["imitation_claims", "capt"])
    p.add_argument("--checkpoint", nargs="*", default=[], metavar="CTRL=PATH")
    p.add_argument("--seed", type=int, default=4242)
    ns = p.parse_args(argv)
    overrides = dict(kv.split("=", 1) for kv in ns.checkpoint)
    cfg = WorldConfig(observation="sensed_claims", sensing_radius=4.0)   # imitation_claims' world (sensed/4)
    print(f"# {ns.episodes} episodes per K (lgpf-eval's, seed {ns.seed}), 75 steps; the robot that covers the last "
          "goal: its start-to-goal distance in steps at full speed, path / straight line, steps slow off every goal")
    print("| K | controller | time to formation | last robot: straight-line steps | path / straight | slow steps off goal "
          "| last robot's speed off goal (of full) | mean speed, all robots (of full) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for K in ns.robots:
        sets = lgpf_episodes.episode_sets(K, ns.episodes, cfg, ns.seed)
        for name in ns.controllers:
            ctrl = make_controller(name, K, cfg, overrides, shield=False)
            rows = [breakdown(run_episode(ctrl, s, g, cfg), s, g, cfg) for _, s, g in sets]
            m = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
            print(f"| {K} | {name} | {m['t_form']:.1f} | {m['straight_steps']:.1f} | {m['path_ratio']:.2f} | "
                  f"{m['slow_off_goal']:.1f} | {m['last_speed']:.2f} | {m['all_mean_speed']:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
