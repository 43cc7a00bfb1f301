"""The neighbourhood assignment: each robot's goal of the optimal assignment among itself and the robots it senses,
from what it knows alone (decentralized: no messages, no central solver).

Robot i, every step, assigns the goals open to it (all but those it remembers held by a robot it does not sense
now: sensed_observation.remember_held's memory) to itself and every robot within its sensing radius, minimising
the sum of squared distances (scipy's linear_sum_assignment, as CAPT's), and takes its own goal of that
assignment. Its previous choice costs (1 - keep) of its squared distance, so it does not dither between two goals
of nearly equal cost; where more robots are near than goals are open, it takes its nearest open goal. Robots that
sense the same robots compute the same assignment, so neighbours split the goals among themselves consistently.
The assigned_orca teacher (lgpf_policy.assigned_orca) heads for it; the sensed_assigned observation (sensed/5)
carries it in its free-goal slot.

Two paths give the same choices: neighbourhood_assignment_dense solves each robot's problem against every open
goal ([K, G] distances), neighbourhood_assignment against only the goals that can be in its solution. A robot
of a group of n has one of its n nearest open goals free whatever the others take, and moving to it lowers the
sum, so in an optimal assignment every member holds one of its own n nearest open goals: the union of those
lists (and the robot's previous choice, which its discount may favour) is the whole problem, looked up in
KD-trees. A step costs O(K n^3) instead of O(K G n^2).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist


def _check_keep(keep: float) -> None:
    if not 0.0 <= keep < 1.0:
        raise ValueError(f"keep must be in [0, 1), got {keep!r}")


def _solve(i: int, group, open_goals, pos, goals, previous, keep: float) -> int:
    """Robot i's goal of the optimal assignment of open_goals (sorted goal indices) to group ([i, sensed...])."""
    c = cdist(pos[group], goals[open_goals]) ** 2
    if keep and previous is not None and previous[i] >= 0:
        c[0] = np.where(open_goals == previous[i], c[0] * (1.0 - keep), c[0])
    rows, cols = linear_sum_assignment(c)
    mine = np.flatnonzero(rows == 0)
    if len(mine):
        return int(open_goals[cols[mine[0]]])
    return int(open_goals[cdist(pos[i:i + 1], goals[open_goals])[0].argmin()])   # more robots than goals


def neighbourhood_assignment_dense(pos: np.ndarray, goals: np.ndarray, held: np.ndarray, radius: float,
                                   sensing_radius: float, previous: np.ndarray | None = None,
                                   keep: float = 0.0) -> np.ndarray:
    """neighbourhood_assignment against every open goal: the reference, O(K G) distances a step."""
    _check_keep(keep)
    goal_dist = cdist(pos, goals)
    robot_dist = cdist(pos, pos)
    np.fill_diagonal(robot_dist, np.inf)
    senses = robot_dist <= sensing_radius
    held_by_sensed = (senses.astype(float) @ (goal_dist < radius).astype(float)) > 0.5
    chosen = np.full(len(pos), -1)
    for i in range(len(pos)):
        open_goals = np.flatnonzero(~(held[i] & ~held_by_sensed[i]))
        if len(open_goals):
            group = np.concatenate(([i], np.flatnonzero(senses[i])))
            chosen[i] = _solve(i, group, open_goals, pos, goals, previous, keep)
    return chosen


def neighbourhood_assignment(pos: np.ndarray, goals: np.ndarray, held: np.ndarray, radius: float,
                             sensing_radius: float, previous: np.ndarray | None = None,
                             keep: float = 0.0) -> np.ndarray:
    """Goal index [K] each robot picks (-1: no goal open to it).

    pos [K, 2], goals [G, 2]; held [K, G]: the goals each robot knows or remembers held (remember_held);
    previous [K]: each robot's choice of the step before (-1 none); keep in [0, 1): its discount. The same choices
    as neighbourhood_assignment_dense, from each group's candidate goals only (the module's docstring)."""
    _check_keep(keep)
    pos, goals = np.asarray(pos, dtype=np.float64), np.asarray(goals, dtype=np.float64)
    n_robots, n_goals = len(pos), len(goals)
    chosen = np.full(n_robots, -1)
    if n_robots == 0 or n_goals == 0:
        return chosen
    robot_tree, goal_tree = cKDTree(pos), cKDTree(goals)
    sensed = robot_tree.query_ball_point(pos, sensing_radius)
    on_goal = goal_tree.query_ball_point(pos, radius)        # <= R; held_goals counts < R: checked below
    ask = min(n_goals, 2 * max(len(s) for s in sensed) + 4)  # every robot's nearest goals, in one query
    nearest = np.asarray(goal_tree.query(pos, k=ask)[1]).reshape(n_robots, ask)
    for i in range(n_robots):
        group = np.array([i] + sorted(j for j in sensed[i] if j != i))
        occupied = [g for j in group[1:] for g in on_goal[j]]
        is_open = ~held[i].copy()
        if occupied:
            occupied = np.unique(occupied)
            occupied = occupied[(cdist(pos[group[1:]], goals[occupied]) < radius).any(axis=0)]
            is_open[occupied] = True
        if not is_open.any():
            continue
        candidates = _candidates(group, is_open, nearest, pos, goal_tree)
        if keep and previous is not None and previous[i] >= 0 and is_open[previous[i]]:
            candidates = np.union1d(candidates, [previous[i]])
        chosen[i] = _solve(i, group, candidates, pos, goals, previous, keep)
    return chosen


def _candidates(group, is_open, nearest, pos, goal_tree) -> np.ndarray:
    """Sorted goal indices: the union of each group member's len(group) nearest open goals (is_open [G]), from
    nearest [K, M] (every robot's M nearest goals); where a member has fewer open ones among them, the search
    widens for the group, to every open goal at most."""
    need, n_goals, index = len(group), len(is_open), nearest[group]
    while True:
        opened = is_open[index]
        if index.shape[1] >= n_goals or (opened.sum(axis=1) >= need).all():
            break
        ask = min(n_goals, 2 * index.shape[1])
        index = np.asarray(goal_tree.query(pos[group], k=ask)[1]).reshape(need, ask)
    if index.shape[1] >= n_goals:
        return np.flatnonzero(is_open)
    rank = np.cumsum(opened, axis=1)
    return np.unique(index[opened & (rank <= need)])


def write_assigned_slot(obs, pos, goals, held, slots: dict, radius: float, sensing_radius: float, keep: float,
                        previous=None):
    """(observations, choices): a copy of sensed observations obs [..., K, D] (numpy or torch) with the free-goal
    slot (slots["free_rel"], slots["free_exists"]) each robot's goal of neighbourhood_assignment - its position,
    and whether one is open to it; choices [..., K] (-1: none), the next step's previous. World by world from
    numpy copies of pos, goals [..., G, 2], held [..., K, G] and previous [..., K] (None: no choice before)."""
    from .array_backend import like, to_numpy
    out = np.array(to_numpy(obs), copy=True)
    p, g, h = to_numpy(pos), to_numpy(goals), to_numpy(held)
    lead, n, n_goals = p.shape[:-2], p.shape[-2], g.shape[-2]
    flat_p, flat_h = p.reshape(-1, n, 2), h.reshape(-1, n, n_goals)
    flat_g = np.broadcast_to(g, (*lead, n_goals, 2)).reshape(-1, n_goals, 2)
    flat_prev = None if previous is None else np.asarray(previous).reshape(-1, n)
    flat_out = out.reshape(-1, n, out.shape[-1])
    choices = np.full((len(flat_p), n), -1)
    for b in range(len(flat_p)):
        choice = neighbourhood_assignment(flat_p[b], flat_g[b], flat_h[b], radius, sensing_radius,
                                          None if flat_prev is None else flat_prev[b], keep)
        left = choice >= 0
        rel = np.where(left[:, None], flat_g[b][np.maximum(choice, 0)] - flat_p[b], 0.0)
        flat_out[b][:, slots["free_rel"]] = rel
        flat_out[b][:, slots["free_exists"]] = left[:, None]
        choices[b] = choice
    return like(out, obs), choices.reshape(*lead, n)
