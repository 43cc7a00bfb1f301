"""The neighbourhood assignment: each robot's goal of the optimal assignment among itself and the robots it senses,
from what it knows alone (decentralized: no messages, no central solver).

Robot i, every step, assigns the goals open to it (all but those it remembers held by a robot it does not sense
now: sensed_observation.remember_held's memory) to itself and every robot within its sensing radius, minimising
the sum of squared distances (scipy's linear_sum_assignment, as CAPT's), and takes its own goal of that
assignment. Its previous choice costs (1 - keep) of its squared distance, so it does not dither between two goals
of nearly equal cost; where more robots are near than goals are open, it takes its nearest open goal. Robots that
sense the same robots compute the same assignment, so neighbours split the goals among themselves consistently.
A robot that is not a member (members: a robot whose policy has gone silent, left out of the re-planned shape) is no
one's group member: it stays an obstacle in the observation and still holds a goal it stands on (through held:
remember_held counts every robot), but no robot plans a goal for it. Counted in, a silent robot standing off every
goal at the edge of a robot's sensing range would move that robot off its goal whenever it came into range and back
when it left.
The assigned_orca teacher (lgpf_policy.assigned_orca) heads for it; the sensed_assigned observation (sensed/5)
carries it in its free-goal slot.

Two problems give the same choices: neighbourhood_assignment_dense solves each robot's problem against every open
goal ([K, G] distances), neighbourhood_assignment_per_robot against only the goals that can be in its solution. A
robot of a group of n has one of its n nearest open goals free whatever the others take, and moving to it lowers
the sum, so in an optimal assignment every member holds one of its own n nearest open goals: the union of those
lists (and the robot's previous choice, which its discount may favour) is the whole problem, looked up in
KD-trees: each robot's problem is n x (at most n^2) instead of n x G.

neighbourhood_assignment solves neighbourhood_assignment_per_robot's problems, the same matrices handed to the same
solver, so its choices are that path's in every case, ties included; what is shared between robots (the sensed
sets, the goals held by sensed robots, each robot's open goals, the squared distances) is built once for all of
them, and where the first n goals of every member's nearest list are open (the common case) the candidates are
their union, read off one mask. held is taken as bool in every path.
"""
from __future__ import annotations

from itertools import chain

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

UNPLANNED_AFTER = 3.0
"""s a robot's policy may stay silent and still be a member (planned for by the others): the base's loss_timeout as
shipped (synth.yaml's default), after which the base re-plans the shape without that robot. A shorter silence (a
lost burst on its link, a stalled process) leaves it in, so the others' goals do not flip with each one. The bridge
and the sim node use it."""

UNPLANNED_RETURN = 2.0
"""s a robot left out must be heard again before it is a member once more: the base's return_time as shipped
(synth.yaml's default), the least it keeps a robot that came back out of the goal set."""

DENSE_DISTANCES = 4_000_000
"""neighbourhood_assignment keeps every robot's squared distance to every goal ([K, G] float64, 32 MB at this many
entries) up to K * G this large, and computes each group's block instead above it."""


def _check_keep(keep: float) -> None:
    if not 0.0 <= keep < 1.0:
        raise ValueError(f"keep must be in [0, 1), got {keep!r}")


def _checked_inputs(pos, goals, keep: float) -> tuple:
    """pos and goals as float64 and every robot's choice at -1, once keep is checked: both KD-tree paths' start."""
    _check_keep(keep)
    pos, goals = np.asarray(pos, dtype=np.float64), np.asarray(goals, dtype=np.float64)
    return pos, goals, np.full(len(pos), -1)


def _members(members, n_robots: int) -> np.ndarray | None:
    """members as a [K] bool array, or None where every robot is one (nothing to leave out)."""
    if members is None:
        return None
    members = np.asarray(members, dtype=bool)
    if members.shape != (n_robots,):
        raise ValueError(f"members must be one bool per robot ({n_robots}), got shape {members.shape}")
    return None if members.all() else members


def _sensed_members(sensed: list, members) -> list:
    """Each robot's sensed list (KD-tree ball queries, itself included) without the robots that are not members
    (members as _members gives it; None: every list as it is); the order of each list is kept."""
    if members is None:
        return sensed
    return [[j for j in s if members[j] or j == i] for i, s in enumerate(sensed)]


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
                                   keep: float = 0.0, members=None) -> np.ndarray:
    """neighbourhood_assignment against every open goal: the reference, O(K G) distances a step."""
    _check_keep(keep)
    goal_dist = cdist(pos, goals)
    robot_dist = cdist(pos, pos)
    np.fill_diagonal(robot_dist, np.inf)
    senses = robot_dist <= sensing_radius
    members = _members(members, len(pos))
    if members is not None:
        senses &= members[None, :]
    held_by_sensed = (senses.astype(float) @ (goal_dist < radius).astype(float)) > 0.5
    chosen = np.full(len(pos), -1)
    for i in range(len(pos)):
        open_goals = np.flatnonzero(~(np.asarray(held[i], dtype=bool) & ~held_by_sensed[i]))
        if len(open_goals):
            group = np.concatenate(([i], np.flatnonzero(senses[i])))
            chosen[i] = _solve(i, group, open_goals, pos, goals, previous, keep)
    return chosen


def neighbourhood_assignment_per_robot(pos: np.ndarray, goals: np.ndarray, held: np.ndarray, radius: float,
                                       sensing_radius: float, previous: np.ndarray | None = None,
                                       keep: float = 0.0, members=None) -> np.ndarray:
    """neighbourhood_assignment robot by robot, each building its own group, open goals and candidates: the
    reference the shared path is checked against. The same choices as neighbourhood_assignment_dense, from each
    group's candidate goals only (the module's docstring)."""
    pos, goals, chosen = _checked_inputs(pos, goals, keep)
    n_robots, n_goals = len(pos), len(goals)
    if n_robots == 0 or n_goals == 0:
        return chosen
    robot_tree, goal_tree = cKDTree(pos), cKDTree(goals)
    sensed = _sensed_members(robot_tree.query_ball_point(pos, sensing_radius), _members(members, n_robots))
    on_goal = goal_tree.query_ball_point(pos, radius)        # <= R; held_goals counts < R: checked below
    ask = min(n_goals, 2 * max(len(s) for s in sensed) + 4)  # every robot's nearest goals, in one query
    nearest = np.asarray(goal_tree.query(pos, k=ask)[1]).reshape(n_robots, ask)
    for i in range(n_robots):
        group = np.array([i] + sorted(j for j in sensed[i] if j != i))
        occupied = [g for j in group[1:] for g in on_goal[j]]
        is_open = ~np.asarray(held[i], dtype=bool)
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


def neighbourhood_assignment(pos: np.ndarray, goals: np.ndarray, held: np.ndarray, radius: float,
                             sensing_radius: float, previous: np.ndarray | None = None,
                             keep: float = 0.0, members=None) -> np.ndarray:
    """Goal index [K] each robot picks (-1: no goal open to it).

    pos [K, 2], goals [G, 2]; held [K, G]: the goals each robot knows or remembers held (remember_held);
    previous [K]: each robot's choice of the step before (-1 none); keep in [0, 1): its discount; members [K] bool
    (None: all): the robots that are others' group members (the module's docstring).
    neighbourhood_assignment_per_robot's choices, what the robots share built once (the module's docstring)."""
    pos, goals, chosen = _checked_inputs(pos, goals, keep)
    n_robots, n_goals = len(pos), len(goals)
    if n_robots == 0 or n_goals == 0:
        return chosen
    robot_tree, goal_tree = cKDTree(pos), cKDTree(goals)
    sensed = _sensed_members(robot_tree.query_ball_point(pos, sensing_radius, return_sorted=True),
                             _members(members, n_robots))
    sizes = np.fromiter(map(len, sensed), dtype=np.intp, count=n_robots)
    start, groups = _groups(sensed, sizes)
    is_open = _open_goals(held, pos, goals, goal_tree, radius, start, groups)
    ask = min(n_goals, 2 * int(sizes.max()) + 4)           # every robot's nearest goals, in one query
    nearest = np.asarray(goal_tree.query(pos, k=ask)[1]).reshape(n_robots, ask)
    block = _squared_distances(pos, goals)
    kept = [-1] * n_robots if not keep or previous is None else np.asarray(previous).tolist()
    bounds = start.tolist()
    mask = np.zeros(n_goals, dtype=bool)                  # one robot's candidates at a time, cleared after
    order = robot_tree.indices[is_open.any(axis=1)[robot_tree.indices]]   # neighbours in turn: warm caches
    for i in order.tolist():
        group, own, mine = groups[bounds[i]:bounds[i + 1]], is_open[i], kept[i]
        if ask >= n_goals:
            mask[own] = True
        else:
            _mark_candidates(mask, group, own, nearest, pos, goal_tree)
        discounted = mine >= 0 and own[mine]
        if discounted:
            mask[mine] = True
        candidates = mask.nonzero()[0]
        mask[candidates] = False
        c = block(group, candidates)
        if discounted:
            c[0, candidates.searchsorted(mine)] *= 1.0 - keep
        rows, cols = linear_sum_assignment(c)
        if rows[0] == 0:
            chosen[i] = candidates[cols[0]]
        else:                                             # more robots than goals, and i got none
            chosen[i] = candidates[cdist(pos[i:i + 1], goals[candidates])[0].argmin()]
    return chosen


def _mark_candidates(mask, group, is_open, nearest, pos, goal_tree) -> None:
    """Sets mask [G] True at _candidates(group, is_open, nearest, ...): each member's len(group) nearest open goals,
    looked for among the first len(group) + 16 of its list, then the whole list, then (_candidates) a wider search."""
    need = len(group)
    for width in (min(need + 16, nearest.shape[1]), nearest.shape[1]):
        index = nearest[group, :width]
        opened = is_open[index]
        rank = opened.cumsum(axis=1)
        if (rank[:, -1] >= need).all():       # beyond width, an open goal of a row ranks past need
            mask[index[opened & (rank <= need)]] = True
            return
    mask[_candidates(group, is_open, nearest, pos, goal_tree)] = True


def _groups(sensed, sizes: np.ndarray) -> tuple:
    """(start [K + 1], members): robot i's group members[start[i]:start[i + 1]] is [i, the others it senses in
    increasing order], from sensed (robot i's list: every robot within the sensing radius, itself included,
    sorted) and sizes (the lists' lengths)."""
    n_robots = len(sizes)
    flat = np.fromiter(chain.from_iterable(sensed), dtype=np.intp, count=int(sizes.sum()))
    owner = np.repeat(np.arange(n_robots), sizes)
    others = flat != owner
    start = np.zeros(n_robots + 1, dtype=np.intp)
    np.cumsum(1 + np.bincount(owner[others], minlength=n_robots), out=start[1:])
    members = np.empty(start[-1], dtype=np.intp)
    is_self = np.zeros(start[-1], dtype=bool)
    is_self[start[:-1]] = True
    members[is_self] = np.arange(n_robots)
    members[~is_self] = flat[others]
    return start, members


def _open_goals(held, pos, goals, goal_tree, radius: float, start, members) -> np.ndarray:
    """[K, G] bool: the goals open to each robot, those it does not know held (held) and those a robot it senses
    holds. As neighbourhood_assignment_per_robot tests it, a sensed robot holds the goals the KD-tree finds within
    radius of some sensed robot that are nearer than radius (cdist's distance) to some sensed robot."""
    shape = (len(pos), len(goals))
    is_self = np.zeros(len(members), dtype=bool)
    is_self[start[:-1]] = True
    owner = np.repeat(np.arange(len(pos)), np.diff(start))[~is_self]
    sensed = members[~is_self]
    within = _held_by_sensed(owner, sensed, *_flat(goal_tree.query_ball_point(pos, radius)), shape)
    robot, goal = _flat(goal_tree.query_ball_point(pos, radius * (1.0 + 1e-6)))
    dx, dy = pos[robot, 0] - goals[goal, 0], pos[robot, 1] - goals[goal, 1]
    nearer = np.sqrt(dx * dx + dy * dy) < radius           # cdist's value, bit for bit
    nearer = _held_by_sensed(owner, sensed, robot[nearer], goal[nearer], shape)
    return ~np.asarray(held, dtype=bool) | (within & nearer)


def _flat(lists) -> tuple:
    """(robot, goal): every entry of lists (robot i's goals at lists[i]) as two flat arrays, robot by robot."""
    sizes = np.fromiter(map(len, lists), dtype=np.intp, count=len(lists))
    return (np.repeat(np.arange(len(lists)), sizes),
            np.fromiter(chain.from_iterable(lists), dtype=np.intp, count=int(sizes.sum())))


def _held_by_sensed(owner, sensed, robot, goal, shape) -> np.ndarray:
    """[K, G] bool: True at (i, g) where a robot i senses (sensed[n] for owner[n] == i) is paired with goal g in
    (robot, goal), whose robots are in increasing order."""
    counts = np.bincount(robot, minlength=shape[0])
    first = np.cumsum(counts) - counts                    # where each robot's goals start in goal
    reps = counts[sensed]
    before = np.cumsum(reps) - reps
    at = np.repeat(first[sensed] - before, reps) + np.arange(int(reps.sum()))
    marks = np.zeros(shape, dtype=bool)
    marks[np.repeat(owner, reps), goal[at]] = True
    return marks


def _squared_distances(pos, goals):
    """block(group, goal indices) -> cdist(pos[group], goals[goal indices]) ** 2 (_solve's matrix, bit for bit),
    looked up in one [K, G] table up to DENSE_DISTANCES entries, computed block by block above that."""
    n_goals = len(goals)
    if len(pos) * n_goals > DENSE_DISTANCES:
        return lambda group, index: cdist(pos[group], goals[index]) ** 2
    table = (cdist(pos, goals) ** 2).ravel()
    return lambda group, index: table.take(np.add.outer(group * n_goals, index))


def write_assigned_slot(obs, pos, goals, held, slots: dict, radius: float, sensing_radius: float, keep: float,
                        previous=None, members=None):
    """(observations, choices): a copy of sensed observations obs [..., K, D] (numpy or torch) with the free-goal
    slot (slots["free_rel"], slots["free_exists"]) each robot's goal of neighbourhood_assignment - its position,
    and whether one is open to it; choices [..., K] (-1: none), the next step's previous. World by world from
    numpy copies of pos, goals [..., G, 2], held [..., K, G], previous [..., K] (None: no choice before) and members
    [..., K] (None: every robot is a member)."""
    from .array_backend import like, to_numpy
    out = np.array(to_numpy(obs), copy=True)
    p, g, h = to_numpy(pos), to_numpy(goals), to_numpy(held)
    lead, n, n_goals = p.shape[:-2], p.shape[-2], g.shape[-2]
    flat_p, flat_h = p.reshape(-1, n, 2), h.reshape(-1, n, n_goals)
    flat_g = np.broadcast_to(g, (*lead, n_goals, 2)).reshape(-1, n_goals, 2)
    flat_prev = None if previous is None else np.asarray(previous).reshape(-1, n)
    flat_members = None if members is None else np.broadcast_to(np.asarray(members, bool), (*lead, n)).reshape(-1, n)
    flat_out = out.reshape(-1, n, out.shape[-1])
    choices = np.full((len(flat_p), n), -1)
    for b in range(len(flat_p)):
        choice = neighbourhood_assignment(flat_p[b], flat_g[b], flat_h[b], radius, sensing_radius,
                                          None if flat_prev is None else flat_prev[b], keep,
                                          None if flat_members is None else flat_members[b])
        left = choice >= 0
        rel = np.where(left[:, None], flat_g[b][np.maximum(choice, 0)] - flat_p[b], 0.0)
        flat_out[b][:, slots["free_rel"]] = rel
        flat_out[b][:, slots["free_exists"]] = left[:, None]
        choices[b] = choice
    return like(out, obs), choices.reshape(*lead, n)
