"""Graceful degradation (ROS-free, so the rules are unit-testable): which robots are still live, and
where the goals for the live ones go so that the lost ones, halted where they stood, block none.

A robot is lost when it was live once (a pose and a velocity offset seen) and then its pose or its
policy's offsets stay away for longer than a timeout: its host dropped off the network, its policy
died, or the tracker lost it. The synth node then re-plans the current shape for the robots still
live (K - 1 goals, the whole shape), and back to K when the robot speaks again. A robot never seen
counts as live: before the first goals no policy publishes, and a graph still starting up is not a
swarm that lost robots.

A lost robot stays where it halted, often on the shape's outline; a goal of the re-planned set next to
it is one no live robot can cover (docs/DEPLOYMENT.md: the run that showed it). clear_of moves the whole goal set by the smallest translation that keeps
every goal 3R from every lost robot: the shape stays the same shape.
"""
from __future__ import annotations

import math

import numpy as np


class RobotLiveness:
    """Last pose and last offset time of each of K robots, on one clock chosen by the caller."""

    def __init__(self, robots: int, timeout: float):
        self.timeout = float(timeout)
        self.pose_time: list[float | None] = []
        self.offset_time: list[float | None] = []
        self.position: list[tuple[float, float] | None] = []
        self.resize(robots)

    def resize(self, robots: int) -> None:
        """K changed: new robots start unseen, robots beyond K are forgotten."""
        if robots < 0:
            raise ValueError(f"robots must be >= 0, got {robots!r}")
        grow = max(0, robots - len(self.pose_time))
        self.pose_time = self.pose_time[:robots] + [None] * grow
        self.offset_time = self.offset_time[:robots] + [None] * grow
        self.position = self.position[:robots] + [None] * grow

    @property
    def robots(self) -> int:
        return len(self.pose_time)

    def on_pose(self, i: int, t: float, x: float | None = None, y: float | None = None) -> None:
        if 0 <= i < self.robots:
            self.pose_time[i] = t
            if x is not None and y is not None and math.isfinite(x) and math.isfinite(y):
                self.position[i] = (float(x), float(y))

    def on_offset(self, i: int, t: float) -> None:
        if 0 <= i < self.robots:
            self.offset_time[i] = t

    def lost(self, t: float) -> list[int]:
        """Robots seen live once whose pose or offset is older than the timeout (none when timeout <= 0)."""
        if not (self.timeout > 0 and math.isfinite(self.timeout)):
            return []
        out = []
        for i, (pose, offset) in enumerate(zip(self.pose_time, self.offset_time)):
            if pose is None or offset is None:
                continue
            if t - pose > self.timeout or t - offset > self.timeout:
                out.append(i)
        return out

    def live(self, t: float) -> int:
        """How many robots the goals are for now: K less the lost ones."""
        return self.robots - len(self.lost(t))

    def positions(self, robots: list[int]) -> np.ndarray:
        """Last tracked (x, y) of those robots that have one, [n, 2]."""
        return np.array([self.position[i] for i in robots if self.position[i] is not None], float).reshape(-1, 2)


def clear_of(goals, obstacles, half_width: float, radius: float, clearance: float | None = None,
             max_shift: float = 0.6, step: float = 0.05) -> np.ndarray:
    """goals [G, 2] moved by the smallest translation (on a step grid, at most max_shift per axis) that
    keeps every goal at least clearance (default 3R, the goal spacing) from every obstacle and inside the
    arena (|x|, |y| <= half_width - radius); where none does, the translation that keeps the obstacles
    farthest from the goals. Goals unchanged when no obstacle is near.

    Only the (goal, obstacle) pairs a shift can bring within clearance are measured (a KD-tree finds
    them), every shift at once, not the G x O distances for each shift."""
    goals = np.asarray(goals, float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, float).reshape(-1, 2)
    clearance = 3.0 * radius if clearance is None else float(clearance)
    if len(goals) == 0 or len(obstacles) == 0:
        return goals
    from scipy.spatial import cKDTree

    # a pair farther apart than clearance + the longest shift stays clear under every shift
    reach = clearance + max_shift * math.sqrt(2.0) + 1e-9
    near = cKDTree(goals).query_ball_tree(cKDTree(obstacles), reach)
    pairs = [(g, o) for g, row in enumerate(near) for o in row]
    if not pairs:
        return goals
    g_index, o_index = np.array(pairs).T
    apart = goals[g_index] - obstacles[o_index]                                   # [P, 2]
    if float(np.hypot(apart[:, 0], apart[:, 1]).min()) >= clearance:
        return goals
    n = int(round(max_shift / step))
    steps = np.arange(-n, n + 1) * step
    shifts = np.array([(dx, dy) for dx in steps for dy in steps])
    shifts = shifts[np.argsort(np.hypot(shifts[:, 0], shifts[:, 1]), kind="stable")]   # the zero shift first
    gaps = np.concatenate([np.hypot(*(apart[None] + part[:, None]).transpose(2, 0, 1)).min(axis=1)
                           for part in np.array_split(shifts, -(-len(shifts) * len(apart) // 1_000_000))])
    lo, hi = goals.min(axis=0), goals.max(axis=0)
    inside = np.maximum(np.abs(lo + shifts), np.abs(hi + shifts)).max(axis=1) <= half_width - radius
    clear = np.flatnonzero(inside & (gaps >= clearance))
    if len(clear):
        return goals + shifts[clear[0]]
    inside[0] = True                               # where nothing clears, staying put is the fallback
    return goals + shifts[int(np.argmax(np.where(inside, gaps, -np.inf)))]


def describe_loss(lost: list[int], robots: int, timeout: float) -> str:
    """'robot_3 lost (no pose or offset for > 2.0 s): shape re-planned for 9 of 10 robots' ('' when none;
    every robot lost means the base's own tracking or network is gone: no re-plan)."""
    if not lost:
        return ""
    names = ", ".join(f"robot_{i}" for i in lost)
    if len(lost) >= robots:
        return (f"every robot lost (no pose or offset for > {timeout:g} s): tracking or the network of the base "
                f"is down; the goals stay for {robots} robots")
    return (f"{names} lost (no pose or offset for > {timeout:g} s): shape re-planned for "
            f"{robots - len(lost)} of {robots} robots")
