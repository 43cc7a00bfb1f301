"""The shared team reward of the paper, eq. (7)-(9): r = r_p + alpha r_c.

r_p = -sum over goals of the distance to the nearest robot;
r_c = -1/2 sum_i sum_{j != i} 1[d_ij <= 2R] (minus the number of robot pairs within 2R; note <=,
as in eq. 9, where the metrics use a strict <). numpy or torch, batched over leading dimensions.
"""
from __future__ import annotations

from .array_backend import eye_mask_inf, pairwise_distances


def formation_reward_from_terms(nearest_robot_to_goal, pairs_within_2r, alpha: float):
    """Reward [...] from each goal's nearest-robot distance [..., G] and the pair count [...] within 2R."""
    return -nearest_robot_to_goal.sum(-1) - alpha * pairs_within_2r


def formation_reward_from_distances(goal_dist, robot_dist, radius: float, alpha: float):
    """Reward [...] from robot-goal distances [..., K, G] and robot-robot distances [..., K, K]."""
    nearest = goal_dist.min(-2)
    nearest = nearest.values if hasattr(nearest, "values") else nearest   # torch returns (values, indices)
    close = (robot_dist + eye_mask_inf(robot_dist, robot_dist.shape[-1])) <= 2 * radius
    return formation_reward_from_terms(nearest, 0.5 * close.sum((-2, -1)), alpha)


def formation_reward(pos, goals, radius: float, alpha: float = 1.0):
    """Reward [...] for robot positions [..., K, 2] and goals [..., G, 2]."""
    return formation_reward_from_distances(pairwise_distances(pos, goals),
                                           pairwise_distances(pos, pos), radius, alpha)
