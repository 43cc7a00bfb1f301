"""The one episode generator of evaluation and benchmarks: fixed-seed start and goal sets, the same
for every controller, so controllers are compared on the same episodes."""
from __future__ import annotations

import numpy as np

from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.sampling import poisson_disc


def episode_sets(robots: int, episodes: int, cfg: WorldConfig, seed: int = 0, goal_sets=()) -> list:
    """[(label, starts [K, 2], goals [G, 2])] for the episodes: starts Poisson-disc cfg.start_spacing
    apart; goals Poisson-disc cfg.goal_spacing apart (label 'random') or, with goal_sets [(label, goals)],
    those in turn. Episode e draws from numpy's generator seeded [seed, robots, e]."""
    out = []
    for e in range(episodes):
        rng = np.random.default_rng([seed, robots, e])
        starts = poisson_disc(robots, cfg.start_spacing, cfg.half_width, rng)
        if goal_sets:
            label, goals = goal_sets[e % len(goal_sets)]
        else:
            label, goals = "random", poisson_disc(robots, cfg.goal_spacing, cfg.half_width, rng)
        out.append((label, starts, goals))
    return out
