"""The controller interface every team controller implements (learned policy, ORCA, CAPT, greedy)
and the numpy episode runner that records a trajectory for the metrics."""
from __future__ import annotations

import numpy as np

from .config import WorldConfig
from .dynamics import mpe_step
from .observation import WorldObserver


class Controller:
    """A team controller: velocity offsets u [K, 2] in [-1, 1]^2 for all robots each step.

    Decentralized controllers (the learned policy) read only obs; centralized baselines may use
    the full state. reset is called once per episode with the start positions and goals.
    """

    name = "controller"

    def reset(self, starts: np.ndarray, goals: np.ndarray) -> None:
        """Called before the first act of an episode."""

    def act(self, pos: np.ndarray, vel: np.ndarray, goals: np.ndarray, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError(f"{type(self).__name__} must implement act(pos, vel, goals, obs)")


def run_episode(controller: Controller, starts, goals, cfg: WorldConfig | None = None,
                steps: int | None = None) -> np.ndarray:
    """Run one episode from rest at starts; returns the trajectory [T, K, 2].

    trajectory[t] holds the positions after the (t+1)-th action, so T = steps (cfg.episode_steps
    by default) states are scored, matching the states the vec env rewards.
    """
    cfg = cfg or WorldConfig()
    steps = cfg.episode_steps if steps is None else steps
    pos = np.array(starts, dtype=np.float64)
    goals = np.asarray(goals, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2 or goals.ndim != 2 or goals.shape[1] != 2:
        raise ValueError(f"starts and goals must be [K, 2] and [G, 2], got {pos.shape}, {goals.shape}")
    vel = np.zeros_like(pos)
    observer = WorldObserver(cfg)
    controller.reset(pos.copy(), goals.copy())
    trajectory = np.empty((steps, len(pos), 2))
    for t in range(steps):
        obs = observer.observe(pos, vel, goals)
        u = np.asarray(controller.act(pos.copy(), vel.copy(), goals, obs), dtype=np.float64)
        if u.shape != pos.shape:
            raise ValueError(f"{type(controller).__name__}.act returned shape {u.shape}, expected {pos.shape}")
        pos, vel = mpe_step(pos, vel, np.clip(u, -1.0, 1.0), cfg)
        trajectory[t] = pos
    return trajectory
