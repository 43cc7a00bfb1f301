"""The shared team reward of the paper, eq. (7)-(9): r = r_p + alpha r_c.

r_p = -sum over goals of the distance to the nearest robot;
r_c = -1/2 sum_i sum_{j != i} 1[d_ij <= 2R] (minus the number of robot pairs within 2R; note <=,
as in eq. 9, where the metrics use a strict <). Both from team_terms; numpy or torch, batched over leading
dimensions.
"""
from __future__ import annotations

from .team_terms import team_terms


def formation_reward_from_terms(nearest_robot_to_goal, pairs_within_2r, alpha: float):
    """Reward [...] from each goal's nearest-robot distance [..., G] and the pair count [...] within 2R."""
    return -nearest_robot_to_goal.sum(-1) - alpha * pairs_within_2r


def formation_reward(pos, goals, radius: float, alpha: float = 1.0, *, method: str = "auto"):
    """Reward [...] for robot positions [..., K, 2] and goals [..., G, 2]; method: team_terms'."""
    terms = team_terms(pos, goals, radius, method=method)
    return formation_reward_from_terms(terms.nearest, terms.within, alpha)
