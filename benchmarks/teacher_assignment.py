"""Decentralized teachers' goal assignment against CAPT on the same episodes (issue 29): time to formation (steps
and ratio to CAPT's), completion, collisions, and the robot that covers the last goal (formation_time_breakdown's
straight-line steps and path / straight) for free-goal ORCA (the shipped actor's teacher, at its DAgger settings)
and variants of the assigned-goal ORCA (lgpf_policy.assigned_orca).

    python benchmarks/teacher_assignment.py --robots 10 20 30 --episodes 30
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from lgpf_sim.world import episodes as lgpf_episodes
from lgpf_sim.world.baselines import CaptController, FreeGoalOrcaController
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.controllers import run_episode
from lgpf_sim.world.metrics import formation_metrics
from lgpf_sim.world.sensed_observation import remember_held
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from lgpf_policy.assigned_orca import AssignedGoalOrcaController

sys.path.insert(0, str(Path(__file__).resolve().parent))
from formation_time_breakdown import breakdown  # noqa: E402

TEACHER = dict(radius_margin=0.3, stall_margin=0.0, stall_turn=-45.0)   # config/train/imitation_claims.yaml's


class SeatedKeepController(FreeGoalOrcaController):
    """The first variant tried: a robot on a goal keeps it; a robot off every goal assigns the goals it does not know
    held (sensed/3 memory) to itself and the sensed robots off every goal, and takes its own."""

    def __init__(self, cfg, **kw):
        super().__init__(cfg, **kw)
        self.memory = None

    def reset(self, starts, goals):
        super().reset(starts, goals)
        self.memory = None

    def targets(self, pos, vel, goals, sensed=None):
        R, S = self.cfg.radius, self.sensing_radius
        goal_dist, robot_dist = cdist(pos, goals), cdist(pos, pos)
        np.fill_diagonal(robot_dist, np.inf)
        self.memory = remember_held(self.memory, goal_dist, robot_dist, R, S)
        seated = goal_dist.min(1) < R
        chosen = np.where(seated, goal_dist.argmin(1), -1)
        for i in np.flatnonzero(~seated):
            near = np.flatnonzero(robot_dist[i] <= S)
            group = np.concatenate(([i], near[~seated[near]]))
            open_goals = np.flatnonzero(~self.memory[i])
            if len(open_goals):
                rows, cols = linear_sum_assignment(goal_dist[np.ix_(group, open_goals)] ** 2)
                mine = np.flatnonzero(rows == 0)
                chosen[i] = open_goals[cols[mine[0]] if len(mine) else goal_dist[i, open_goals].argmin()]
        return np.where(chosen[:, None] >= 0, goals[np.maximum(chosen, 0)], pos)


VARIANTS = {
    "free_goal_orca (shipped teacher)": lambda cfg: FreeGoalOrcaController(cfg, **TEACHER),
    "assignment, seated keep goal": lambda cfg: SeatedKeepController(cfg, **TEACHER),
    "assignment, keep 0, horizon 1.0": lambda cfg: AssignedGoalOrcaController(cfg, time_horizon=1.0, keep=0.0),
    "assignment, keep 0.2, horizon 1.0": lambda cfg: AssignedGoalOrcaController(cfg, time_horizon=1.0),
    "assignment, keep 0, horizon 0.5": lambda cfg: AssignedGoalOrcaController(cfg, keep=0.0),
    "assigned_orca (keep 0.2, horizon 0.5)": lambda cfg: AssignedGoalOrcaController(cfg),
    "assigned_orca, margin 0.15": lambda cfg: AssignedGoalOrcaController(cfg, radius_margin=0.15),
    "assigned_orca, margin 0": lambda cfg: AssignedGoalOrcaController(cfg, radius_margin=0.0),
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--seed", type=int, default=4242)
    p.add_argument("--variants", nargs="*", default=list(VARIANTS), help="names of VARIANTS (default: all)")
    ns = p.parse_args(argv)
    unknown = [v for v in ns.variants if v not in VARIANTS]
    if unknown:
        p.error(f"unknown variants {unknown}; choose from {list(VARIANTS)}")
    cfg = WorldConfig(observation="sensed_claims", sensing_radius=4.0)   # imitation_claims' world (sensed/4)
    print(f"# {ns.episodes} episodes per K (lgpf-eval's, seed {ns.seed}), 75 steps, no shield, no assist; last robot: "
          "the one that covers the last goal, its start-to-goal distance in steps at full speed and path / straight line")
    print("| K | teacher | completion | collisions | time to formation | / CAPT | last robot: straight-line steps "
          "| path / straight |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for K in ns.robots:
        sets = lgpf_episodes.episode_sets(K, ns.episodes, cfg, ns.seed)
        capt = None
        for name, make in [("capt", CaptController), *((v, VARIANTS[v]) for v in ns.variants)]:
            rows = []
            for _, starts, goals in sets:
                traj = run_episode(make(cfg), starts, goals, cfg)
                m = {k: float(v) for k, v in formation_metrics(traj, goals, cfg.radius).items()}
                rows.append({**m, **breakdown(traj, starts, goals, cfg)})
            m = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
            capt = capt or m["time_to_formation"]
            print(f"| {K} | {name} | {m['completion']:.3f} | {m['collisions']:.2f} | {m['time_to_formation']:.1f} | "
                  f"{m['time_to_formation'] / capt:.2f} | {m['straight_steps']:.1f} | {m['path_ratio']:.2f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
