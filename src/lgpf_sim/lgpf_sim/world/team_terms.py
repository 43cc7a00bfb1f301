"""The team terms of a formation: each goal's nearest robot, and the robot pairs within 2R.

The reward (paper eq. 7-9) and the metrics are made of them: r_p sums the nearest-robot distances, r_c counts
the pairs with d <= 2R (eq. 9's <=), a goal is covered when its nearest robot is closer than R and a collision is
a pair closer than 2R (the metrics' strict <). Every consumer (reward.py, metrics.py and each step path of
vec_env.py) takes them from here. numpy or torch, batched over leading dimensions; the search is
array_backend's (dense matrices, or the spatial index world by world; the vec env's blocks of distance rows
add up in RowTerms).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .array_backend import (amin, batch_size, count_at_most, distances, like, minimum, nearest_distance, pairs_within,
                            search_method, to_numpy, zeros_like_shape)


class TeamTerms(NamedTuple):
    """The team terms of a batch of worlds [...]."""

    nearest: object
    """[..., G] each goal's distance to its nearest robot (+inf without robots)."""
    within: object
    """[...] integer count of the robot pairs with d <= 2R (r_c of eq. 9)."""
    colliding: object
    """[...] integer count of the robot pairs with d < 2R (the collisions metric)."""


class RowTerms:
    """TeamTerms summed over blocks of distance rows (a block of robots against every goal and robot, each
    robot's own entry +inf): add every block once, then terms(). One block of every row is the dense path."""

    def __init__(self, radius: float):
        self.radius = float(radius)
        self.nearest = self._within = self._colliding = None

    def add(self, goal_dist_rows, robot_dist_rows) -> None:
        """goal_dist_rows [..., n, G] and robot_dist_rows [..., n, K] of n robots."""
        nearest = amin(goal_dist_rows, -2)
        # ordered pairs: each pair is counted from both of its robots' rows, halved in terms()
        within = count_at_most(robot_dist_rows, 2 * self.radius)
        colliding = count_at_most(robot_dist_rows, 2 * self.radius, strict=True)
        if self.nearest is None:
            self.nearest, self._within, self._colliding = nearest, within, colliding
        else:
            self.nearest = minimum(self.nearest, nearest)
            self._within, self._colliding = self._within + within, self._colliding + colliding

    def terms(self) -> TeamTerms:
        return TeamTerms(self.nearest, self._within // 2, self._colliding // 2)


def terms_of_distances(goal_dist, robot_dist, radius: float) -> TeamTerms:
    """TeamTerms from dense distances, robot_dist with +inf on its diagonal (array_backend.distances): one block
    of every robot's rows."""
    rows = RowTerms(radius)
    rows.add(goal_dist, robot_dist)
    return rows.terms()


def _indexed(pos, goals, radius: float) -> TeamTerms:
    """TeamTerms from the spatial index, world by world (tensors through numpy and back)."""
    p, g = to_numpy(pos), to_numpy(goals)
    lead, n = p.shape[:-2], batch_size(p)
    g = np.broadcast_to(g, (*lead, *g.shape[-2:]))
    flat_p, flat_g = p.reshape(n, *p.shape[-2:]), g.reshape(n, *g.shape[-2:])
    nearest = (np.stack([nearest_distance(a, b) for a, b in zip(flat_p, flat_g)]).reshape(*lead, g.shape[-2])
               if g.shape[-2] else np.zeros((*lead, 0), p.dtype))
    within, colliding = np.zeros(n, np.int64), np.zeros(n, np.int64)
    for b, a in enumerate(flat_p):
        _, _, d = pairs_within(a, 2 * radius)
        within[b], colliding[b] = len(d), np.count_nonzero(d < 2 * radius)
    return TeamTerms(like(nearest, pos), like(within.reshape(lead), pos), like(colliding.reshape(lead), pos))


def team_terms(pos, goals, radius: float, *, goal_dist=None, robot_dist=None, method: str = "auto") -> TeamTerms:
    """The team terms of robots pos [..., K, 2] and goals [..., G, 2] (None: the pair counts alone, nearest None).

    goal_dist [..., K, G] and robot_dist [..., K, K] may be passed when already computed (distances of these very
    positions; robot_dist's diagonal is ignored): the dense path. method: 'dense', 'kdtree' (the spatial index) or
    'auto' (array_backend.search_method: dense for small worlds, the index beyond)."""
    if goals is None:
        return team_terms(pos, pos[..., :0, :], radius, robot_dist=robot_dist, method=method)._replace(nearest=None)
    method = search_method(method, pos, goals, blocks=False)
    if method == "kdtree" and goal_dist is None and robot_dist is None:
        return _indexed(pos, goals, radius)
    goal_dist, robot_dist = distances(pos, goals, goal_dist, robot_dist)
    if pos.shape[-2] == 0:   # no robots: no goal has a nearest one
        goal_dist = zeros_like_shape(goal_dist, (*goal_dist.shape[:-2], 1, goal_dist.shape[-1])) + float("inf")
    return terms_of_distances(goal_dist, robot_dist, radius)
