"""The four pattern-formation metrics of DESIGN.md, computed from a recorded trajectory.

Plain numpy functions so that any controller (learned, classical, real robots from a bag of poses)
is scored by the same code. "Closer than" is strict (<) everywhere.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist, pdist


def _as_points(name, array, ndim):
    array = np.asarray(array, dtype=np.float64)
    if array.ndim != ndim or array.shape[-1] != 2:
        expected = "[K, 2]" if ndim == 2 else "[T, K, 2]"
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    return array


def _goal_coverage(positions, goals, radius):
    """Per goal: is its nearest robot closer than R? positions [K, 2], goals [G, 2] -> bool [G]."""
    return cdist(goals, positions).min(axis=1) < radius


def completion_rate(final_positions, goals, radius) -> float:
    """Fraction of goals whose nearest robot (at the last step) is closer than R."""
    final_positions = _as_points("final_positions", final_positions, 2)
    goals = _as_points("goals", goals, 2)
    if len(goals) == 0 or len(final_positions) == 0:
        raise ValueError("completion_rate needs at least one robot and one goal")
    return float(_goal_coverage(final_positions, goals, radius).mean())


def collisions(trajectory, radius) -> int:
    """Robot pairs closer than 2R, summed over every step (pair-steps; a pair counts once a step)."""
    trajectory = _as_points("trajectory", trajectory, 3)
    return int(sum(int((pdist(step) < 2 * radius).sum()) for step in trajectory))


def nearest_other_distances(trajectory) -> np.ndarray:
    """[T, K] distance of each robot to its nearest other robot at each step."""
    trajectory = _as_points("trajectory", trajectory, 3)
    if trajectory.shape[1] < 2:
        raise ValueError("inter-robot distances need at least two robots")
    diff = trajectory[:, :, None, :] - trajectory[:, None, :, :]
    dist = np.sqrt((diff ** 2).sum(-1))
    k = trajectory.shape[1]
    dist[:, np.arange(k), np.arange(k)] = np.inf
    return dist.min(axis=2)


def inter_agent_distance(trajectory, radius) -> float:
    """Median over robots of each robot's 25th-percentile nearest-neighbour distance, in units of R."""
    per_robot = np.percentile(nearest_other_distances(trajectory), 25, axis=0)
    return float(np.median(per_robot) / radius)


def time_to_formation(trajectory, goals, radius) -> int:
    """0-based index of the first step at which completion is 1.0; T when it never is."""
    trajectory = _as_points("trajectory", trajectory, 3)
    goals = _as_points("goals", goals, 2)
    for t, step in enumerate(trajectory):
        if _goal_coverage(step, goals, radius).all():
            return t
    return len(trajectory)
