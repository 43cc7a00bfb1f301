"""The vacancy walk, beside the collision shield (beyond the paper): an empty goal that no free robot can reach
(enclosed by seated robots, or far from every free robot) is walked, one goal at a time, to where one can.

What for. A large formation fills from outside in: robots arrive from around it, the outer goals fill first, and
the last empty goals are its interior, enclosed by rows of seated robots. The shield keeps every pair 2R + margin
apart, so a free robot cannot push through those rows, and the actor does not try (benchmarks/results/
eval_k1000_shield_stranding.txt: the K = 1000 star ends at 0.962 with its interior empty).

The rule, each robot's own from what it and its neighbours sense. Goals are neighbours within 1.5 times the
goals' median nearest-neighbour spacing (the goal set is every robot's). A goal is at the frontier when a robot
off every goal (a free robot) stands within that distance of it with no seated robot (but the goal's own) within
2R + margin of the straight line between them: there a free robot can take it. Every goal has
a distance to the frontier, f, in neighbour hops; each seated robot can keep f of its own goal by hearing its
neighbours' (f = 0 at the frontier, else 1 + the least of its neighbour goals'), a gradient that settles within
the formation's diameter in steps; here it is computed exactly each step (scipy's dijkstra over the goal graph).
A seated robot (within R of its goal g, not already walking) steps to an empty neighbouring goal h that is
farther from the frontier (f(h) > f(g)) once h has stood empty for ``hold`` seconds, if of h's seated
neighbours its goal is the nearest to the frontier (then the nearest to h, then the lowest index). Of several
such h it takes the one farthest from the frontier, then the nearest. The hold gives a free robot on its way
the time to arrive; one that arrives first ends the walk. Walking, its offset is a PD pull
u = clip(gain (h - p) - damping_gain v, -1, 1) until it is within R of h, another robot covers h, or
``give_up`` seconds pass. Its old goal g, now empty and nearer the frontier, is then taken the same way, so
the vacancy walks hop by hop to the free robots (an enclosed interior out to the edge, an edge goal that no
free robot comes to along the edge to where they stand). No free robot, no frontier: nothing walks.
Everything is found with KD-trees over goals and robots, no K x K array. Robots that are not walking keep
the policy's offsets bit for bit. It runs before the shield, which keeps the
walking robots apart from the rest.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from lgpf_sim.world.config import WorldConfig


def goal_graph(goals, neighbour_factor: float = 1.5):
    """(pairs [P, 2], reach): goal pairs closer than reach = `neighbour_factor` times the goals' median
    nearest-neighbour spacing (neighbours). Fewer than 2 goals: no pairs, reach 0."""
    goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
    if len(goals) < 2:
        return np.zeros((0, 2), dtype=np.intp), 0.0
    tree = cKDTree(goals)
    reach = neighbour_factor * float(np.median(tree.query(goals, k=2)[0][:, 1]))
    return tree.query_pairs(reach, output_type="ndarray").astype(np.intp), reach


def hops_to(graph, sources, n: int) -> np.ndarray:
    """[n] float: neighbour hops from each goal to the nearest goal of `sources` (inf where none connects)."""
    if len(sources) == 0:
        return np.full(n, np.inf)
    return dijkstra(graph, unweighted=True, indices=sources, min_only=True)


class VacancyWalk:
    """Seated robots step into empty goals farther from the free robots, walking the vacancy to them (module
    docstring).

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
        self.hold, self.gain = float(hold), float(gain)
        self.damping_gain, self.give_up = float(damping_gain), float(give_up)
        self.stats = {"walking_now": 0, "steps_in": 0, "arrivals": 0}
        self.reset()

    def reset(self, now: float | None = None) -> None:
        """A new goal set (apply also notices one by itself, and a clock that goes back)."""
        self._goals, self._reset_at, self._last_now = None, now, None
        self.target = None
        self.frontier_hops = None

    def apply(self, pos, vel, goals, u, now: float, active=None, busy=None, reserved=None) -> np.ndarray:
        """Offsets [K, 2]: u with the walking robots' rows replaced. pos, vel, u [K, 2]; goals [G, 2]; now in
        seconds; active bool [K] (default all): robots whose policy steers them; busy bool [K]: robots another
        stage already moves (the finishing assist's), which neither walk nor count as seated; reserved: indices
        of the goals that stage moves them to, which no robot walks into."""
        if self._last_now is not None and now < self._last_now:
            self.reset(now)   # the clock went back (a simulation started again): its times are from before
        self._last_now = now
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
            pairs, self._reach = goal_graph(goals)
            self._neighbours = np.concatenate([pairs, pairs[:, ::-1]])
            self._graph = csr_matrix((np.ones(len(self._neighbours)), (self._neighbours[:, 0], self._neighbours[:, 1])),
                                     shape=(len(goals), len(goals)))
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
        # new steps in: an empty goal held empty for `hold`, a seated neighbour nearer the frontier steps in
        sitter = active & seated & ~busy & (self.target < 0)
        claimed = np.zeros(len(goals), dtype=bool)
        claimed[self.target[self.target >= 0]] = True
        if reserved is not None:
            claimed[np.asarray(reserved, dtype=np.intp)] = True
        ripe = ~covered & ~claimed & (now - self._empty_since >= self.hold)
        # free robots: off every goal, steered by their policy, moved by no stage
        free = np.flatnonzero(active & ~seated & ~busy & (self.target < 0))
        if ripe.any() and sitter.any() and len(free):
            frontier = self._frontier(pos, goals, free, np.flatnonzero(seated), seat)
            self.frontier_hops = hops_to(self._graph, frontier, len(goals))
            self._step_in(pos, goals, seat, sitter, ripe, now)
        walking = np.flatnonzero(self.target >= 0)
        if len(walking):
            pull = self.gain * (goals[self.target[walking]] - pos[walking]) - self.damping_gain * vel[walking]
            u[walking] = np.clip(pull, -1.0, 1.0)
        self.stats["walking_now"] = int(len(walking))
        return u

    def _frontier(self, pos, goals, free, seated, seat) -> np.ndarray:
        """Goals with a free robot within reach and a clear line to it (module docstring)."""
        clearance = 2.1 * self.cfg.radius
        pairs = cKDTree(pos[free]).sparse_distance_matrix(cKDTree(goals), self._reach, output_type="ndarray")
        robot, goal = free[pairs["i"]], pairs["j"].astype(np.intp)
        if len(robot) == 0 or len(seated) == 0:
            return np.unique(goal)
        start, seg = pos[robot], goals[goal] - pos[robot]
        length = np.sqrt((seg ** 2).sum(axis=1))
        mid = start + 0.5 * seg
        near = cKDTree(mid).sparse_distance_matrix(cKDTree(pos[seated]), 0.5 * self._reach + clearance,
                                                   output_type="ndarray")
        e, other = near["i"].astype(np.intp), seated[near["j"]]
        unit = seg[e] / np.maximum(length[e], 1e-12)[:, None]
        rel = pos[other] - start[e]
        along = rel[:, 0] * unit[:, 0] + rel[:, 1] * unit[:, 1]
        across = np.abs(rel[:, 0] * unit[:, 1] - rel[:, 1] * unit[:, 0])
        blocks = (along > 0) & (along < length[e]) & (across < clearance) & (seat[other] != goal[e])
        clear = np.ones(len(robot), dtype=bool)
        clear[e[blocks]] = False
        return np.unique(goal[clear])

    def _step_in(self, pos, goals, seat, sitter, ripe, now) -> None:
        """Start the walks of this step (the rule of the module docstring)."""
        nb = self._neighbours
        # (robot, empty goal) offers: the robot sits on g, h = a ripe neighbour of g farther from the frontier
        by_goal = np.full(len(goals), -1)
        robots = np.flatnonzero(sitter)
        # the nearest sitter of each goal stands for that goal (two robots within R of one goal: the nearer)
        d_own = np.linalg.norm(pos[robots] - goals[seat[robots]], axis=1)
        order = np.lexsort((robots, d_own))
        first = np.unique(seat[robots[order]], return_index=True)[1]
        by_goal[seat[robots[order[first]]]] = robots[order[first]]
        g, h = nb[:, 0], nb[:, 1]
        f = self.frontier_hops
        ok = ripe[h] & (by_goal[g] >= 0) & (f[h] > f[g])
        if not ok.any():
            return
        robot, g, h = by_goal[g[ok]], g[ok], h[ok]
        d = np.linalg.norm(pos[robot] - goals[h], axis=1)
        # each empty goal goes to the candidate whose goal is nearest the frontier, then nearest to it
        order = np.lexsort((robot, d, f[g], h))
        win = np.unique(h[order], return_index=True)[1]
        robot, h, d = robot[order[win]], h[order[win]], d[order[win]]
        # each robot takes one goal: the deepest, then the nearest
        order = np.lexsort((d, -f[h], robot))
        one = np.unique(robot[order], return_index=True)[1]
        robot, h = robot[order[one]], h[order[one]]
        self.target[robot], self._since[robot] = h, now
        self.stats["steps_in"] += int(len(robot))
