"""The vacancy walk, beside the collision shield (beyond the paper): an empty goal enclosed by seated robots is
walked out to the formation's edge, one goal at a time, where a free robot can take it.

What for. A large formation fills from outside in: robots arrive from around it, the outer goals fill first, and
the last empty goals are its interior, enclosed by rows of seated robots. The shield keeps every pair 2R + margin
apart, so a free robot cannot push through those rows, and the actor does not try (benchmarks/results/
eval_k1000_shield_stranding.txt: the K = 1000 star ends at 0.962 with its interior empty).

The rule, each robot's own from what it senses. From the goal set alone (which every robot has) every goal gets a
depth: goals are neighbours within 1.5 times the goals' median nearest-neighbour spacing; a goal is on the edge
when its neighbours leave a gap of more than 120 degrees around it (or it has fewer than 3); depth is the number
of neighbour hops to the nearest edge goal. A seated robot (within R of its goal g, not already walking) steps
to an empty neighbouring goal h that is deeper than g (depth(h) > depth(g)) once h has stood empty for ``hold``
seconds, if it is the seated candidate nearest to a robot off every goal (within the sensing radius; else
the one nearest to h; index breaks ties), so the vacancy walks towards the robots that can take it. The hold
gives a robot on its way the time to arrive; one that arrives first ends the walk. Of several such h it takes the deepest, then the nearest. Walking, its offset is a
PD pull u = clip(gain (h - p) - damping_gain v, -1, 1) until it is within R of h, another robot covers h, or
``give_up`` seconds pass. Its old goal g, now empty and shallower, is then taken the same way from one row
further out, so the vacancy walks outward hop by hop and a robot only ever moves deeper: every walk ends. Every
robot involved stands within a few goal spacings of h, inside the sensing radius, so a robot can decide this
itself; here it is computed for the whole team at once (KD-trees over goals and robots, no K x K array).
Robots that are not walking keep the policy's offsets bit for bit. It runs before the shield, which keeps the
walking robots apart from the rest.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from lgpf_sim.world.config import WorldConfig


def goal_depths(goals, neighbour_factor: float = 1.5, edge_gap_deg: float = 120.0):
    """(depth [G] int, neighbour pairs [P, 2]): neighbour hops from each goal to the goal set's edge (module
    docstring); edge goals have depth 0. Fewer than 2 goals: depth 0, no pairs."""
    goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
    n = len(goals)
    if n < 2:
        return np.zeros(n, dtype=np.intp), np.zeros((0, 2), dtype=np.intp)
    tree = cKDTree(goals)
    spacing = np.median(tree.query(goals, k=2)[0][:, 1])
    pairs = tree.query_pairs(neighbour_factor * spacing, output_type="ndarray")
    both = np.concatenate([pairs, pairs[:, ::-1]])
    d = goals[both[:, 1]] - goals[both[:, 0]]
    angle = np.arctan2(d[:, 1], d[:, 0])
    order = np.lexsort((angle, both[:, 0]))
    owner, angle = both[order, 0], angle[order]
    count = np.bincount(owner, minlength=n)
    first = np.concatenate([[0], np.cumsum(count)[:-1]])
    gaps = np.diff(angle)
    gaps[np.diff(owner) != 0] = 0.0                      # only gaps between one goal's own neighbours
    largest = np.zeros(n)
    if len(gaps):
        np.maximum.at(largest, owner[:-1], gaps)
    has = count > 0
    wrap = np.zeros(n)
    last = first + count - 1
    wrap[has] = 2 * math.pi - (angle[last[has]] - angle[first[has]])   # from the last neighbour round to the first
    largest = np.maximum(largest, wrap)
    edge = (count < 3) | (largest > math.radians(edge_gap_deg))
    if not edge.any():
        return np.zeros(n, dtype=np.intp), pairs
    graph = csr_matrix((np.ones(len(both)), (both[:, 0], both[:, 1])), shape=(n, n))
    hops = dijkstra(graph, unweighted=True, indices=np.flatnonzero(edge), min_only=True)
    hops[~np.isfinite(hops)] = 0                          # a part with no edge goal of its own: not walked
    return hops.astype(np.intp), pairs


class VacancyWalk:
    """Seated robots step deeper into enclosed empty goals, walking the vacancy out (module docstring).

    cfg: the world (radius R). hold: seconds a goal stands empty before a neighbour steps into it.
    gain, damping_gain: the walking robot's PD pull. give_up: seconds a walk may last.
    """

    def __init__(self, cfg: WorldConfig | None = None, hold: float = 2.0, gain: float = 2.0,
                 damping_gain: float = 0.5, give_up: float = 10.0):
        self.cfg = cfg or WorldConfig()
        for name, value in (("hold", hold), ("gain", gain), ("damping_gain", damping_gain), ("give_up", give_up)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"VacancyWalk.{name} must be a finite number >= 0, got {value!r}")
        if gain == 0:
            raise ValueError("VacancyWalk.gain must be > 0 (a zero pull moves no robot)")
        self.hold, self.gain, self.damping_gain, self.give_up = float(hold), float(gain), float(damping_gain), float(give_up)
        self.stats = {"walking_now": 0, "steps_in": 0, "arrivals": 0}
        self.reset()

    def reset(self, now: float | None = None) -> None:
        """A new goal set (apply also notices one by itself)."""
        self._goals, self._reset_at = None, now
        self.target = None

    def apply(self, pos, vel, goals, u, now: float, active=None, busy=None) -> np.ndarray:
        """Offsets [K, 2]: u with the walking robots' rows replaced. pos, vel, u [K, 2]; goals [G, 2]; now in
        seconds; active bool [K] (default all): robots whose policy steers them; busy bool [K]: robots another
        stage already moves (the finishing assist's), which neither walk nor count as seated."""
        pos, vel = np.asarray(pos, dtype=np.float64), np.asarray(vel, dtype=np.float64)
        u = np.array(u, dtype=np.float64, copy=True)
        goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        k, radius = len(pos), self.cfg.radius
        if pos.shape != (k, 2) or vel.shape != (k, 2) or u.shape != (k, 2):
            raise ValueError(f"VacancyWalk.apply expects pos, vel, u [K, 2]; got {pos.shape}, {vel.shape}, {u.shape}")
        active = np.ones(k, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        busy = np.zeros(k, dtype=bool) if busy is None else np.asarray(busy, dtype=bool)
        if self._goals is None or self._goals.shape != goals.shape or not np.array_equal(self._goals, goals):
            self._goals = goals.copy()
            self._depth, pairs = goal_depths(goals)
            self._neighbours = np.concatenate([pairs, pairs[:, ::-1]])
            start = now if self._reset_at is None else self._reset_at
            self._empty_since = np.full(len(goals), float(start))
            self._reset_at = None
            self.target = np.full(k, -1)
            self._since = np.zeros(k)
        if len(self.target) != k:
            self.target, self._since = np.full(k, -1), np.zeros(k)
        if len(goals) < 2:
            self.stats["walking_now"] = 0
            return u
        dist, seat = cKDTree(goals).query(pos, k=1)
        seated = dist < radius
        covered = np.bincount(seat[seated], minlength=len(goals)) > 0
        self._empty_since[covered] = now
        # walks end: arrived, the goal covered by another robot, too long, or the robot silent / moved by another stage
        walking = np.flatnonzero(self.target >= 0)
        arrived = seated[walking] & (seat[walking] == self.target[walking])
        self.stats["arrivals"] += int(np.count_nonzero(arrived))
        others_on = covered[self.target[walking]] & ~arrived
        stop = arrived | others_on | (now - self._since[walking] > self.give_up) | ~active[walking] | busy[walking]
        self.target[walking[stop]] = -1
        # new steps in: an empty goal held empty for `hold`, a seated, shallower neighbour nearest to it
        sitter = active & seated & ~busy & (self.target < 0)
        claimed = np.zeros(len(goals), dtype=bool)
        claimed[self.target[self.target >= 0]] = True
        ripe = ~covered & ~claimed & (now - self._empty_since >= self.hold)
        if ripe.any() and sitter.any():
            self._step_in(pos, goals, seat, seated, sitter, ripe, now)
        walking = np.flatnonzero(self.target >= 0)
        if len(walking):
            pull = self.gain * (goals[self.target[walking]] - pos[walking]) - self.damping_gain * vel[walking]
            u[walking] = np.clip(pull, -1.0, 1.0)
        self.stats["walking_now"] = int(len(walking))
        return u

    def _step_in(self, pos, goals, seat, seated, sitter, ripe, now) -> None:
        """Start the walks of this step (the rule of the module docstring)."""
        nb = self._neighbours
        # (robot, empty goal) offers: the robot sits on g, h = a ripe neighbour of g deeper than g
        by_goal = np.full(len(goals), -1)
        robots = np.flatnonzero(sitter)
        # the nearest sitter of each goal stands for that goal (two robots within R of one goal: the nearer)
        d_own = np.linalg.norm(pos[robots] - goals[seat[robots]], axis=1)
        order = np.lexsort((robots, d_own))
        first = np.unique(seat[robots[order]], return_index=True)[1]
        by_goal[seat[robots[order[first]]]] = robots[order[first]]
        g, h = nb[:, 0], nb[:, 1]
        ok = ripe[h] & (by_goal[g] >= 0) & (self._depth[h] > self._depth[g])
        if not ok.any():
            return
        robot, h = by_goal[g[ok]], h[ok]
        d = np.linalg.norm(pos[robot] - goals[h], axis=1)
        # each empty goal goes to the candidate nearest a free robot it senses, else to the one nearest to it
        free = np.flatnonzero(~seated)
        to_free = np.full(len(robot), np.inf)
        if len(free):
            to_free = cKDTree(pos[free]).query(pos[robot], k=1, distance_upper_bound=self.cfg.sensing_radius)[0]
        order = np.lexsort((robot, d, to_free, h))
        win = np.unique(h[order], return_index=True)[1]
        robot, h, d = robot[order[win]], h[order[win]], d[order[win]]
        # each robot takes one goal: the deepest, then the nearest
        order = np.lexsort((d, -self._depth[h], robot))
        one = np.unique(robot[order], return_index=True)[1]
        robot, h = robot[order[one]], h[order[one]]
        self.target[robot], self._since[robot] = h, now
        self.stats["steps_in"] += int(len(robot))
