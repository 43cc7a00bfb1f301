"""A finishing assist between the policy and the robots (beyond the paper): robots stranded off
every goal are sent to the goals nobody covers.

What for. A learned policy that sees only its k nearest goals can leave a robot hovering a few R
from them when those are all taken, while a free goal further away stays empty, however long it runs
(without and with the assist: benchmarks/results/eval_assist.txt). No local rule fixes that without
knowing which far goals are free, and whoever tracks every robot (the sim node, the bridge with
motion capture) does know.

The rule. A robot is stranded when it has been farther than R from every goal for ``patience``
seconds (counted from the goal set's arrival, or from when it last left a goal), so the policy
gets the time it was trained for (7.5 s episodes) before anything changes. Stranded robots are then
matched to the goals no robot holds (Hungarian assignment, scipy.optimize.linear_sum_assignment), and
the seated robots take part in that matching: a seated robot may stay (cost 0) or move up to another
goal, and a path costs its length plus ``blocker_cost`` for every seated robot it would have to pass.
In open space that sends the stranded robot straight to the free goal; when the free goal lies inside
a dense stroke (the inner corner of a thick L, a row against the wall: neighbours 3.6 R apart, a robot
needs 2 R from each to pass) the stroke's robots slide one goal along it each and the stranded robot
takes the goal freed at the stroke's open end (a shift chain). While assigned, a robot's velocity
offset is replaced by a PD pull towards its goal, u = clip(gain (g - p) - damping_gain v, -1, 1). An
assignment ends when the robot covers its goal (the policy takes over again: that goal is now its
nearest) or another robot that is staying there covers it first (the robot is stranded again after a
new patience). A pull can still be blocked (a robot left off a seat crossing a moving crowd; a
robot in the way that the matching did not price, such as one that has not yet arrived): an assisted
robot that has not come 0.5 R closer for ``stall_time`` seconds sidesteps, a full push perpendicular
to its line to the goal, backing off a little, until no robot the assist is not moving sits within
2R + margin of that line; it keeps one side and takes the other when it has not moved 0.5 R in
``stall_time`` seconds (a wall, a corner). Until some robot is stranded, and for every robot the
matching leaves where it is, the policy's offsets pass bit for bit. Put the collision shield after
the assist (as the sim node and lgpf-eval do): the assisted robots cross the formation.

At scale. Who stands on which goal comes from a KD-tree over the goals (scipy's cKDTree), never a
[K, G] matrix. The matching prices every path against every seated robot while the problem is small
(rows x goals x seated robots <= ``dense_cells``: up to K of about 125); above that it runs on a sparse
graph: each row is priced only against its ``neighbours`` nearest goals (its own among them), each
stranded or assisted robot also against the free goals (all of them while candidates x free goals <=
``free_edges``, else its nearest ones), each path's blockers found by KD-tree queries along the
segment, and the assignment solved by scipy's sparse min_weight_full_bipartite_matching (every row
may also stay unmatched, at a price above any full matching's, as a rectangular dense assignment
leaves the surplus rows unmatched). Memory and time then grow with K times ``neighbours``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import min_weight_full_bipartite_matching
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from lgpf_sim.world.config import WorldConfig


class _Near:
    """Which robots stand within R of which goals: (robot, goal) pairs from a KD-tree over the goals."""

    def __init__(self, pos, goals, radius):
        k, self.n_goals = len(pos), len(goals)
        pairs = cKDTree(pos).sparse_distance_matrix(cKDTree(goals), radius, output_type="ndarray")
        robot, goal = pairs["i"].astype(np.intp), pairs["j"].astype(np.intp)
        keep = np.sqrt(((pos[robot] - goals[goal]) ** 2).sum(axis=1)) < radius    # strictly within R
        self.robot, self.goal = robot[keep], goal[keep]
        self._keys = np.sort(self.robot * self.n_goals + self.goal)
        self.on_goal = np.bincount(self.robot, minlength=k) > 0

    def has(self, robots, goals) -> np.ndarray:
        """bool, broadcast over robots and goals (index arrays): is that robot within R of that goal?"""
        return np.isin(np.asarray(robots) * self.n_goals + np.asarray(goals), self._keys)

    def held_by(self, robots_mask) -> np.ndarray:
        """bool [G]: goals some robot of robots_mask [K] stands within R of."""
        return np.bincount(self.goal[robots_mask[self.robot]], minlength=self.n_goals) > 0


class FinishingAssist:
    """Replaces the offsets of stranded robots with a pull to an uncovered goal (module docstring).

    cfg: the world (radius R). patience: seconds off every goal before a robot is stranded.
    gain: offset per unit of distance to the assigned goal (2: full speed beyond half a unit).
    damping_gain: offset per unit of velocity subtracted, so the robot arrives instead of overshooting.
    stall_time: seconds without 0.5 R of progress before an assisted robot sidesteps, and that a
    sidestepping robot may stay within 0.5 R before it turns to the other side.
    blocker_cost: world units added to a path's length in the matching for each seated robot it
    passes within 2R + margin of (2.0: three goal spacings; 0 prices paths by length alone).
    dense_cells: the largest rows x goals x seated robots priced densely; above it the sparse matching.
    neighbours: goals each row is priced against in the sparse matching (its nearest).
    free_edges: in the sparse matching, the most candidate-to-free-goal paths priced (all of them up to
    this; above it each candidate's nearest free goals, at least ``neighbours``).
    """

    def __init__(self, cfg: WorldConfig | None = None, patience: float = 10.0, gain: float = 2.0,
                 damping_gain: float = 0.5, stall_time: float = 2.0, blocker_cost: float = 2.0,
                 dense_cells: int = 2_000_000, neighbours: int = 16, free_edges: int = 4000):
        self.cfg = cfg or WorldConfig()
        for name, value in (("patience", patience), ("gain", gain), ("damping_gain", damping_gain),
                            ("stall_time", stall_time), ("blocker_cost", blocker_cost)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"FinishingAssist.{name} must be a finite number >= 0, got {value!r}")
        if gain == 0:
            raise ValueError("FinishingAssist.gain must be > 0 (a zero pull moves no robot)")
        for name, value, least in (("dense_cells", dense_cells, 0), ("neighbours", neighbours, 1),
                                   ("free_edges", free_edges, 0)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
                raise ValueError(f"FinishingAssist.{name} must be an integer >= {least}, got {value!r}")
        self.patience, self.gain, self.damping_gain = float(patience), float(gain), float(damping_gain)
        self.stall_time, self.blocker_cost = float(stall_time), float(blocker_cost)
        self.dense_cells, self.neighbours, self.free_edges = int(dense_cells), int(neighbours), int(free_edges)
        self.stats = {"assigned_now": 0, "assignments": 0, "arrivals": 0, "detours": 0}
        self.reset()

    def reset(self, now: float | None = None) -> None:
        """A new goal set: every robot's patience starts again at now (or at the next call).
        apply also does this by itself when it is given goals other than the last ones."""
        self._off_since = None
        self._reset_at = now
        self._goals = None
        self._matched = None
        self.target = None

    def apply(self, pos, vel, goals, u, now: float, active=None) -> np.ndarray:
        """Offsets [K, 2]: u with the stranded robots' rows replaced. pos, vel, u [K, 2]; goals [G, 2];
        now in seconds; active bool [K] (default all): robots that may be assisted (a robot whose
        policy went silent is held by the sim or the bridge and stays held)."""
        pos, vel = np.asarray(pos, dtype=np.float64), np.asarray(vel, dtype=np.float64)
        u = np.array(u, dtype=np.float64, copy=True)
        goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        k = len(pos)
        if pos.shape != (k, 2) or vel.shape != (k, 2) or u.shape != (k, 2):
            raise ValueError(f"FinishingAssist.apply expects pos, vel, u [K, 2]; got {pos.shape}, {vel.shape}, {u.shape}")
        active = np.ones(k, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if self._goals is not None and (self._goals.shape != goals.shape or not np.array_equal(self._goals, goals)):
            self.reset(now)
        self._goals = goals.copy()
        if self._off_since is None or len(self._off_since) != k:
            start = now if self._reset_at is None else self._reset_at
            self._off_since = np.full(k, float(start))
            self.target = np.full(k, -1)
            self._side = np.zeros(k)                  # detour: 0 none, +1 / -1 perpendicular side
            self._best = np.full(k, np.inf)          # closest to the target since the last progress
            self._best_at = np.full(k, float(start))
            self._anchor = np.zeros((k, 2))           # where a detouring robot last moved 0.5 R from
            self._anchor_at = np.full(k, float(start))
        if len(goals) == 0:
            self.stats["assigned_now"] = 0
            return u
        near = _Near(pos, goals, self.cfg.radius)
        on_goal = near.on_goal
        self._off_since[on_goal] = now
        # end assignments: arrived, or the robot's policy went silent
        assigned = np.flatnonzero(self.target >= 0)
        arrived = near.has(assigned, self.target[assigned])
        self.stats["arrivals"] += int(np.count_nonzero(arrived))
        silent = assigned[~arrived & ~active[assigned]]
        self.target[assigned[arrived]] = -1
        self.target[silent] = -1
        self._off_since[silent] = now
        # a goal is held by a robot on it that is not being moved to another goal; an assignment to a goal
        # someone else now holds (a policy robot got there first) ends
        held = near.held_by(self.target < 0)
        assigned = np.flatnonzero(self.target >= 0)
        taken = assigned[held[self.target[assigned]]]
        self.target[taken] = -1
        self._off_since[taken] = now
        # the assisted and the newly stranded robots are matched again whenever either set changes: a
        # goal freed later (its robot pushed off) would otherwise leave two assignments crossed for good;
        # matching only then keeps robots from swapping targets back and forth on the way
        stranded = active & ~on_goal & (self.target < 0) & (now - self._off_since >= self.patience)
        candidates = np.flatnonzero(stranded | (self.target >= 0))
        free = np.flatnonzero(~held)
        key = (tuple(candidates), tuple(free))
        if len(candidates) and key != self._matched:
            self._matched = key
            self._match(pos, goals, near, held, active, candidates, now)
        assigned = np.flatnonzero(self.target >= 0)
        if len(assigned):
            to_goal = goals[self.target[assigned]] - pos[assigned]
            d = np.linalg.norm(to_goal, axis=1)
            unit = to_goal / np.maximum(d, 1e-12)[:, None]
            pull = self.gain * to_goal - self.damping_gain * vel[assigned]
            for n, i in enumerate(assigned):
                if d[n] < self._best[i] - 0.5 * self.cfg.radius:
                    self._best[i], self._best_at[i] = d[n], now
                if self._side[i] == 0 and now - self._best_at[i] < self.stall_time:
                    continue                                   # making progress: the straight pull
                if self._side[i] != 0 and not self._line_blocked(i, pos, goals[self.target[i]]):
                    self._side[i], self._best[i], self._best_at[i] = 0.0, d[n], now   # past the blockers
                    continue
                self._detour_side(i, pos[i], now)
                # sideways along the blocking robots, backing off a little so as not to wedge between two
                side = self._side[i] * np.array([-unit[n, 1], unit[n, 0]])
                pull[n] = side - 0.3 * unit[n] - self.damping_gain * vel[i]
            u[assigned] = np.clip(pull, -1.0, 1.0)
        self.stats["assigned_now"] = int(len(assigned))
        return u

    def _match(self, pos, goals, near, held, active, candidates, now) -> None:
        """Assign goals to the candidates, letting seated robots move up one goal (a shift chain).

        A free goal inside a dense stroke (the inner corner of a thick L, a row against the wall) has no
        straight way in: its neighbours sit 3.6 R apart and a robot needs 2R from each to pass. So the
        seated robots take part in the matching too, each free to stay (cost 0) or move to another goal,
        and a path costs its length plus ``blocker_cost`` for every seated robot within 2R + margin of
        the segment (the robot on the destination goal excepted: it moves on in the same matching).
        In open space the direct pull is cheapest; behind a stroke, the stroke's robots slide one goal
        along it each and the stranded robot takes the goal freed at the stroke's open end."""
        on_goal = near.on_goal
        seated = np.flatnonzero(active & on_goal & (self.target < 0))
        rows = np.union1d(candidates, seated)
        # goals held by silent robots stay theirs; the sim or the bridge holds those robots still
        cols = np.flatnonzero(~near.held_by(~active))
        obstacles = np.flatnonzero(on_goal)
        if len(rows) * len(cols) * len(obstacles) <= self.dense_cells:
            cost = cdist(pos[rows], goals[cols]) + self.blocker_cost * self._blockers(
                pos, goals, near, obstacles, rows, cols)
            cost[near.has(rows[:, None], cols[None, :])] = 0.0         # staying on its own goal is free
            r, c = linear_sum_assignment(cost)
        else:
            r, c = self._sparse_assignment(pos, goals, near, held, obstacles, rows, cols, candidates)
        new_target = np.full(len(rows), -1)
        new_target[r] = cols[c]
        new_target[(new_target >= 0) & near.has(rows, np.maximum(new_target, 0))] = -1   # stays: the policy's
        moved = new_target != self.target[rows]
        changed = rows[moved]
        self.stats["assignments"] += int(np.count_nonzero(moved & (new_target >= 0)))
        self.target[rows] = new_target
        self._side[changed], self._best[changed], self._best_at[changed] = 0.0, np.inf, now

    def _blockers(self, pos, goals, near, obstacles, rows, cols) -> np.ndarray:
        """[len(rows), len(cols)]: seated robots (obstacles: every robot on a goal) within 2R + margin of
        each row's segment to each goal, not counting the robot itself or the robots on the destination goal."""
        ends = np.broadcast_to(goals[cols][None, :, :], (len(rows), len(cols), 2))
        blocking = self._in_the_way(pos[rows], ends, pos[obstacles])
        blocking &= obstacles[None, None, :] != rows[:, None, None]
        blocking &= ~near.has(obstacles[:, None], cols[None, :]).T[None, :, :]   # the destination's own robot moves on
        return blocking.sum(axis=2)

    def _sparse_assignment(self, pos, goals, near, held, obstacles, rows, cols, candidates):
        """The matching of _match on a sparse graph (module docstring): (row positions, column positions)."""
        n_rows, n_cols = len(rows), len(cols)
        if n_cols == 0:
            return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
        row_at = np.full(len(pos), -1)
        row_at[rows] = np.arange(n_rows)
        col_at = np.full(len(goals), -1)
        col_at[cols] = np.arange(n_cols)
        k = min(self.neighbours, n_cols)
        _, nearest = cKDTree(goals[cols]).query(pos[rows], k=k)
        edge_rows = [np.repeat(np.arange(n_rows), k), np.reshape(nearest, -1)]
        own = (row_at[near.robot] >= 0) & (col_at[near.goal] >= 0)          # each row's own goal
        edge_rows = [np.concatenate([edge_rows[0], row_at[near.robot[own]]]),
                     np.concatenate([edge_rows[1], col_at[near.goal[own]]])]
        free = np.flatnonzero(~held[cols])
        if len(free) and len(candidates):
            cand = row_at[candidates]
            kf = min(len(free), max(self.neighbours, self.free_edges // len(candidates)))
            if kf == len(free):
                fr, fc = np.repeat(cand, kf), np.tile(free, len(cand))
            else:
                _, pick = cKDTree(goals[cols[free]]).query(pos[candidates], k=kf)
                fr, fc = np.repeat(cand, kf), free[np.reshape(pick, -1)]
            edge_rows = [np.concatenate([edge_rows[0], fr]), np.concatenate([edge_rows[1], fc])]
        key = np.unique(edge_rows[0] * n_cols + edge_rows[1])
        er, ec = key // n_cols, key % n_cols
        robots, ends = rows[er], cols[ec]
        cost = np.sqrt(((pos[robots] - goals[ends]) ** 2).sum(axis=1))
        cost = cost + self.blocker_cost * self._blockers_along(pos, goals, near, obstacles, robots, ends)
        cost[near.has(robots, ends)] = 0.0                                   # staying on its own goal is free
        # every row may stay unmatched, in a column of its own priced above any matching of real goals, and
        # every price is raised by 1 (each row is matched once: the optimum is unchanged; no zero weights)
        unmatched = n_rows * (cost.max(initial=0.0) + 1.0) + 1.0
        graph = csr_matrix((np.concatenate([cost + 1.0, np.full(n_rows, unmatched + 1.0)]),
                            (np.concatenate([er, np.arange(n_rows)]),
                             np.concatenate([ec, n_cols + np.arange(n_rows)]))),
                           shape=(n_rows, n_cols + n_rows))
        r, c = min_weight_full_bipartite_matching(graph)
        real = c < n_cols
        return r[real], c[real]

    def _blockers_along(self, pos, goals, near, obstacles, robots, ends) -> np.ndarray:
        """[E]: for each path robots[e] -> goals[ends[e]], what _blockers counts, found by KD-tree queries at
        points at most 2 (2R + margin) apart along the segment (radius sqrt(2) (2R + margin) covers the
        corridor), so the work grows with the paths' length, not with K."""
        clearance = 2.1 * self.cfg.radius
        if len(robots) == 0 or len(obstacles) == 0:
            return np.zeros(len(robots), dtype=np.intp)
        start, end = pos[robots], goals[ends]
        seg = end - start
        length = np.sqrt((seg ** 2).sum(axis=1))
        steps = np.ceil(length / (2 * clearance)).astype(np.intp)
        edge = np.repeat(np.arange(len(robots)), steps + 1)
        first = np.concatenate([[0], np.cumsum(steps + 1)[:-1]])
        j = np.arange(len(edge)) - first[edge]
        frac = np.where(steps[edge] > 0, j / np.maximum(steps[edge], 1), 0.0)
        samples = start[edge] + frac[:, None] * seg[edge]
        ball = clearance * math.sqrt(2.0) * (1 + 1e-9)
        found = cKDTree(samples).sparse_distance_matrix(cKDTree(pos[obstacles]), ball, output_type="ndarray")
        key = np.unique(edge[found["i"]] * len(obstacles) + found["j"])
        e, point = key // len(obstacles), obstacles[key % len(obstacles)]
        unit = seg[e] / np.maximum(length[e], 1e-12)[:, None]
        rel = pos[point] - start[e]
        along = rel[:, 0] * unit[:, 0] + rel[:, 1] * unit[:, 1]
        across = np.abs(rel[:, 0] * unit[:, 1] - rel[:, 1] * unit[:, 0])
        blocking = (along > 0) & (along < length[e]) & (across < clearance)
        blocking &= point != robots[e]
        blocking &= ~near.has(point, ends[e])                 # the destination's own robot moves on
        return np.bincount(e[blocking], minlength=len(robots))

    def _line_blocked(self, i, pos, goal) -> bool:
        """Does a robot the assist is not moving sit within 2R + margin of robot i's straight line to its
        goal, or just beyond it? (The assisted ones ahead of it in a shift chain are leaving.)"""
        others = (np.arange(len(pos)) != i) & (self.target < 0)
        return bool(self._in_the_way(pos[i][None], goal[None, None], pos[others], beyond=True).any())

    def _in_the_way(self, starts, ends, points, beyond: bool = False) -> np.ndarray:
        """[A, B, P] bool: points within 2R + margin of the segment from starts[a] [A, 2] to ends[a, b]
        [A, B, 2], ahead of the start and short of the end (or up to 2R + margin past it, ``beyond``)."""
        clearance = 2.1 * self.cfg.radius
        seg = ends - starts[:, None, :]
        length = np.linalg.norm(seg, axis=2)
        unit = seg / np.maximum(length, 1e-12)[..., None]
        rel = points[None, :, :] - starts[:, None, :]                      # [A, P, 2]
        along = np.einsum("apk,abk->abp", rel, unit)
        across = np.abs(rel[:, None, :, 0] * unit[..., 1:2] - rel[:, None, :, 1] * unit[..., 0:1])
        reach = length[..., None] + (clearance if beyond else 0.0)
        return (along > 0) & (along < reach) & (across < clearance)

    def _detour_side(self, i, p, now) -> None:
        """Keep robot i's detour side; start one (+1), or turn when it has not moved 0.5 R for stall_time."""
        if self._side[i] == 0:
            self._side[i], self._anchor[i], self._anchor_at[i] = 1.0, p, now
            self.stats["detours"] += 1
        elif np.linalg.norm(p - self._anchor[i]) >= 0.5 * self.cfg.radius:
            self._anchor[i], self._anchor_at[i] = p, now
        elif now - self._anchor_at[i] >= self.stall_time:
            self._side[i], self._anchor[i], self._anchor_at[i] = -self._side[i], p, now
