"""A finishing assist between the policy and the robots (beyond the paper): robots stranded off
every goal are sent to the goals nobody covers.

Why. The learned policy sees only its k nearest goals. When those are all taken, a robot hovers a
few R from them while a free goal further away stays empty: at K = 30 about one shape in four ends
with 29 or more of its 30 goals covered, however long it runs (lgpf_policy README). No local rule
fixes that without knowing which far goals are free, and whoever tracks every robot (the sim node,
the bridge with motion capture) does know.

The rule. A robot is stranded when it has been farther than R from every goal for ``patience``
seconds (counted from the goal set's arrival, or from when it last left a goal), so the policy
gets the time it was trained for (7.5 s episodes) before anything changes. Stranded robots are
matched to the goals no robot covers and no assisted robot is heading to (Hungarian assignment on
distance, scipy.optimize.linear_sum_assignment), and while assigned their velocity offset is replaced
by a PD pull towards that goal, u = clip(gain (g - p) - damping_gain v, -1, 1). An assignment ends when
the robot covers its goal (the policy takes over again: that goal is now its nearest) or another robot
covers it first (the robot is stranded again after a new patience). The straight pull can be blocked:
robots seated on a stroke 3.6 R apart leave no gap a robot can pass (it needs 2R + margin from each),
and the shield then stops it dead in front of them (seen: two assisted robots at rest 4 and 12 R from
their goals for 60 s). So an assisted robot that has not come 0.5 R closer for ``stall_time`` seconds
sidesteps: a full push perpendicular to its line to the goal, backing off a little, until no robot sits
within 2R + margin of that line; it keeps one side and takes the other when it has not moved 0.5 R in
``stall_time`` seconds (a wall, a corner). Robots on goals and robots still
within patience keep the policy's offsets bit for bit. Put the collision shield after the assist
(as the sim node and lgpf-eval do): the assisted robots cross the formation.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from .config import WorldConfig


class FinishingAssist:
    """Replaces the offsets of stranded robots with a pull to an uncovered goal (module docstring).

    cfg: the world (radius R). patience: seconds off every goal before a robot is stranded.
    gain: offset per unit of distance to the assigned goal (2: full speed beyond half a unit).
    damping_gain: offset per unit of velocity subtracted, so the robot arrives instead of overshooting.
    stall_time: seconds without 0.5 R of progress before an assisted robot sidesteps, and that a
    sidestepping robot may stay within 0.5 R before it turns to the other side.
    """

    def __init__(self, cfg: WorldConfig | None = None, patience: float = 10.0, gain: float = 2.0,
                 damping_gain: float = 0.5, stall_time: float = 2.0):
        self.cfg = cfg or WorldConfig()
        for name, value in (("patience", patience), ("gain", gain), ("damping_gain", damping_gain),
                            ("stall_time", stall_time)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"FinishingAssist.{name} must be a finite number >= 0, got {value!r}")
        if gain == 0:
            raise ValueError("FinishingAssist.gain must be > 0 (a zero pull moves no robot)")
        self.patience, self.gain, self.damping_gain = float(patience), float(gain), float(damping_gain)
        self.stall_time = float(stall_time)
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
        radius = self.cfg.radius
        dist = cdist(pos, goals)
        on_goal = (dist < radius).any(axis=1)
        covered = (dist < radius).any(axis=0)
        self._off_since[on_goal] = now
        # end assignments: arrived, taken by another robot, or the robot's policy went silent
        for i in np.flatnonzero(self.target >= 0):
            g = self.target[i]
            if dist[i, g] < radius:
                self.stats["arrivals"] += 1
                self.target[i] = -1
            elif covered[g] or not active[i]:
                self.target[i] = -1
                self._off_since[i] = now
        # the assisted and the newly stranded robots are matched again whenever either set changes: a
        # goal freed later (its robot pushed off) would otherwise leave two assignments crossed for good;
        # matching only then keeps robots from swapping targets back and forth on the way
        stranded = active & ~on_goal & (self.target < 0) & (now - self._off_since >= self.patience)
        candidates = np.flatnonzero(stranded | (self.target >= 0))
        free = np.flatnonzero(~covered)
        key = (tuple(candidates), tuple(free))
        if len(candidates) and key != self._matched:
            self._matched = key
            new_target = np.full(len(candidates), -1)
            if len(free):
                rows, cols = linear_sum_assignment(dist[np.ix_(candidates, free)])
                new_target[rows] = free[cols]
            changed = candidates[new_target != self.target[candidates]]
            self.stats["assignments"] += int(np.count_nonzero(new_target[np.isin(candidates, changed)] >= 0))
            self.target[candidates] = new_target
            self._side[changed], self._best[changed], self._best_at[changed] = 0.0, np.inf, now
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
                if self._side[i] != 0 and not self._line_blocked(i, pos, unit[n], d[n]):
                    self._side[i], self._best[i], self._best_at[i] = 0.0, d[n], now   # past the blockers
                    continue
                self._detour_side(i, pos[i], now)
                # sideways along the blocking robots, backing off a little so as not to wedge between two
                side = self._side[i] * np.array([-unit[n, 1], unit[n, 0]])
                pull[n] = side - 0.3 * unit[n] - self.damping_gain * vel[i]
            u[assigned] = np.clip(pull, -1.0, 1.0)
        self.stats["assigned_now"] = int(len(assigned))
        return u

    def _line_blocked(self, i, pos, unit, length) -> bool:
        """Does another robot sit within 2R + margin of robot i's straight line to its goal?"""
        rel = np.delete(pos, i, axis=0) - pos[i]
        along = rel @ unit
        across = np.abs(rel[:, 0] * unit[1] - rel[:, 1] * unit[0])
        clearance = 2.1 * self.cfg.radius
        return bool(np.any((along > 0) & (along < length + clearance) & (across < clearance)))

    def _detour_side(self, i, p, now) -> None:
        """Keep robot i's detour side; start one (+1), or turn when it has not moved 0.5 R for stall_time."""
        if self._side[i] == 0:
            self._side[i], self._anchor[i], self._anchor_at[i] = 1.0, p, now
            self.stats["detours"] += 1
        elif np.linalg.norm(p - self._anchor[i]) >= 0.5 * self.cfg.radius:
            self._anchor[i], self._anchor_at[i] = p, now
        elif now - self._anchor_at[i] >= self.stall_time:
            self._side[i], self._anchor[i], self._anchor_at[i] = -self._side[i], p, now
