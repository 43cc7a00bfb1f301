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
covers it first (the robot is stranded again after a new patience). Robots on goals and robots still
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
    """

    def __init__(self, cfg: WorldConfig | None = None, patience: float = 10.0, gain: float = 2.0,
                 damping_gain: float = 0.5):
        self.cfg = cfg or WorldConfig()
        for name, value in (("patience", patience), ("gain", gain), ("damping_gain", damping_gain)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"FinishingAssist.{name} must be a finite number >= 0, got {value!r}")
        if gain == 0:
            raise ValueError("FinishingAssist.gain must be > 0 (a zero pull moves no robot)")
        self.patience, self.gain, self.damping_gain = float(patience), float(gain), float(damping_gain)
        self.stats = {"assigned_now": 0, "assignments": 0, "arrivals": 0}
        self.reset()

    def reset(self, now: float | None = None) -> None:
        """A new goal set: every robot's patience starts again at now (or at the next call).
        apply also does this by itself when it is given goals other than the last ones."""
        self._off_since = None
        self._reset_at = now
        self._goals = None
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
        stranded = np.flatnonzero(active & ~on_goal & (self.target < 0) & (now - self._off_since >= self.patience))
        free = np.setdiff1d(np.flatnonzero(~covered), self.target[self.target >= 0])
        if len(stranded) and len(free):
            rows, cols = linear_sum_assignment(dist[np.ix_(stranded, free)])
            self.target[stranded[rows]] = free[cols]
            self.stats["assignments"] += len(rows)
        assigned = np.flatnonzero(self.target >= 0)
        if len(assigned):
            pull = self.gain * (goals[self.target[assigned]] - pos[assigned]) - self.damping_gain * vel[assigned]
            u[assigned] = np.clip(pull, -1.0, 1.0)
        self.stats["assigned_now"] = int(len(assigned))
        return u
