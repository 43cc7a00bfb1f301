"""The four pattern-formation metrics of DESIGN.md and the tests they are made of, in one place.

Plain numpy functions so that any controller (learned, classical, real robots from a bag of poses)
and every consumer (lgpf-eval, the trainer's evaluation, the sim node's live figures, lgpf-up) is
scored by the same code. "Closer than" is strict (<) everywhere: a goal is covered by a robot closer
than R, two robots collide when closer than 2R. Coverage and collision counts are team_terms'; every search is
array_backend's (dense for small teams, a spatial index above DENSE_MAX_K robots).
"""
from __future__ import annotations

from collections import deque

import numpy as np

from .array_backend import mask_own_entries, nearest_k, pairs_within, pairwise_distances, search_method
from .team_terms import team_terms


def _as_points(name, array, ndim):
    array = np.asarray(array, dtype=np.float64)
    if array.ndim != ndim or array.shape[-1] != 2:
        expected = "[K, 2]" if ndim == 2 else "[T, K, 2]"
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    return array


METRICS = ("completion", "collisions", "inter_agent_distance", "time_to_formation")
"""The four metrics, in the order every table prints them."""


def goals_covered(positions, goals, radius) -> np.ndarray:
    """bool [G]: goals whose nearest robot is closer than R."""
    return team_terms(_as_points("positions", positions, 2), _as_points("goals", goals, 2), radius).nearest < radius


def is_formed(positions, goals, radius) -> bool:
    """Every goal covered (completion 1.0)."""
    return bool(goals_covered(positions, goals, radius).all())


def colliding_pairs(positions, radius) -> np.ndarray:
    """[n, 2] index pairs (i < j) of robots closer than 2R, in pdist order (by i, then j): which robots collide
    (team_terms counts them)."""
    step = _as_points("positions", positions, 2)
    if search_method("auto", step, step) == "kdtree":
        i, j, _ = pairs_within(step, 2 * radius, strict=True)
        order = np.lexsort((j, i))
        return np.column_stack([i[order], j[order]])
    i, j = np.triu_indices(len(step), 1)
    close = pairwise_distances(step, step)[i, j] < 2 * radius
    return np.column_stack([i[close], j[close]])


def colliding_robots(positions, radius) -> np.ndarray:
    """bool [K]: robots closer than 2R to some other robot (drawn red in recordings)."""
    positions = _as_points("positions", positions, 2)
    hit = np.zeros(len(positions), dtype=bool)
    hit[colliding_pairs(positions, radius).ravel()] = True
    return hit


def completion_rate(final_positions, goals, radius) -> float:
    """Fraction of goals whose nearest robot (at the last step) is closer than R."""
    final_positions = _as_points("final_positions", final_positions, 2)
    goals = _as_points("goals", goals, 2)
    if len(goals) == 0 or len(final_positions) == 0:
        raise ValueError("completion_rate needs at least one robot and one goal")
    return float(goals_covered(final_positions, goals, radius).mean())


def collisions(trajectory, radius) -> int:
    """Robot pairs closer than 2R, summed over every step (pair-steps; a pair counts once a step)."""
    trajectory = _as_points("trajectory", trajectory, 3)
    return int(team_terms(trajectory, None, radius).colliding.sum())


def _nearest_other(step) -> np.ndarray:
    """[K] distance of each robot to its nearest other robot (K >= 2)."""
    if search_method("auto", step, step) == "kdtree":
        return nearest_k(step, step, 1, exclude_self=True)[1][:, 0]
    return mask_own_entries(pairwise_distances(step, step), 0).min(axis=1)


def nearest_other_distances(trajectory) -> np.ndarray:
    """[T, K] distance of each robot to its nearest other robot at each step."""
    trajectory = _as_points("trajectory", trajectory, 3)
    if trajectory.shape[1] < 2:
        raise ValueError("inter-robot distances need at least two robots")
    if len(trajectory) == 0:
        return np.empty(trajectory.shape[:2])
    return np.stack([_nearest_other(step) for step in trajectory])


def _inter_agent_from_nearest(nearest, radius) -> float:
    per_robot = np.percentile(nearest, 25, axis=0)
    return float(np.median(per_robot) / radius)


def inter_agent_distance(trajectory, radius) -> float:
    """Median over robots of each robot's 25th-percentile nearest-neighbour distance, in units of R."""
    return _inter_agent_from_nearest(nearest_other_distances(trajectory), radius)


def _first_formed(covered) -> int:
    """0-based index of the first step whose goals are all covered (covered [T, G]); T when none is."""
    formed = covered.all(axis=-1)
    return int(formed.argmax()) if formed.any() else len(formed)


def time_to_formation(trajectory, goals, radius) -> int:
    """0-based index of the first step at which completion is 1.0; T when it never is."""
    terms = team_terms(_as_points("trajectory", trajectory, 3), _as_points("goals", goals, 2), radius)
    return _first_formed(terms.nearest < radius)


def formation_metrics(trajectory, goals, radius) -> dict:
    """The four metrics of one recorded goal set, {name: value} in METRICS order (the team terms of every step
    at once); inter_agent_distance is None for a single robot (it has no neighbour)."""
    trajectory, goals = _as_points("trajectory", trajectory, 3), _as_points("goals", goals, 2)
    terms = team_terms(trajectory, goals, radius)
    return {"completion": completion_rate(trajectory[-1], goals, radius),
            "collisions": int(terms.colliding.sum()),
            "inter_agent_distance": inter_agent_distance(trajectory, radius) if trajectory.shape[1] > 1 else None,
            "time_to_formation": _first_formed(terms.nearest < radius)}


class FormationRecord:
    """The four metrics of a goal set while it runs: positions are added a step at a time, collisions,
    the formation step and each robot's nearest-other distance computed as they come (so a summary
    costs no search, and a record capped at max_steps still counts every step), the distance metric
    over the steps kept."""

    def __init__(self, goals, radius: float, max_steps: int | None = None):
        self.goals = _as_points("goals", goals, 2)
        self.radius, self.max_steps = float(radius), max_steps
        self.last: np.ndarray | None = None
        # per kept step, [K] (an empty array for a lone robot); the oldest drop out past max_steps
        self.nearest_other: deque[np.ndarray] = deque(maxlen=max_steps)
        self.collisions = 0
        self.added = 0                      # every step added, kept or not
        self.formed_step: int | None = None

    def add(self, positions) -> None:
        positions = _as_points("positions", positions, 2).copy()
        self.last = positions
        self.nearest_other.append(_nearest_other(positions) if len(positions) > 1 else np.empty(0))
        terms = team_terms(positions, self.goals, self.radius)
        self.collisions += int(terms.colliding)
        self.added += 1
        if self.formed_step is None and bool((terms.nearest < self.radius).all()):
            self.formed_step = self.added - 1

    def summary(self) -> dict:
        """{} before the first step; else the four metrics (time_to_formation: the steps so far while not
        formed; counted over every step added, as collisions are) and steps (those kept)."""
        if self.last is None:
            return {}
        last = self.last
        return {"completion": completion_rate(last, self.goals, self.radius),
                "collisions": self.collisions,
                "inter_agent_distance": (_inter_agent_from_nearest(np.stack(self.nearest_other), self.radius)
                                         if len(last) > 1 else None),
                "time_to_formation": self.added if self.formed_step is None else self.formed_step,
                "steps": len(self.nearest_other)}
