"""Which robots are still live, for graceful degradation (ROS-free, so the rule is unit-testable).

A robot is lost when it was live once (a pose and a velocity offset seen) and then its pose or its
policy's offsets stay away for longer than a timeout: its host dropped off the network, its policy
died, or the tracker lost it. The synth node then re-plans the current shape for the robots still
live (K - 1 goals, the whole shape), and back to K when the robot speaks again. A robot never seen
counts as live: before the first goals no policy publishes, and a graph still starting up is not a
swarm that lost robots.
"""
from __future__ import annotations

import math


class RobotLiveness:
    """Last pose and last offset time of each of K robots, on one clock chosen by the caller."""

    def __init__(self, robots: int, timeout: float):
        self.timeout = float(timeout)
        self.pose_time: list[float | None] = []
        self.offset_time: list[float | None] = []
        self.resize(robots)

    def resize(self, robots: int) -> None:
        """K changed: new robots start unseen, robots beyond K are forgotten."""
        if robots < 0:
            raise ValueError(f"robots must be >= 0, got {robots!r}")
        grow = max(0, robots - len(self.pose_time))
        self.pose_time = self.pose_time[:robots] + [None] * grow
        self.offset_time = self.offset_time[:robots] + [None] * grow

    @property
    def robots(self) -> int:
        return len(self.pose_time)

    def on_pose(self, i: int, t: float) -> None:
        if 0 <= i < self.robots:
            self.pose_time[i] = t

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


def describe_loss(lost: list[int], robots: int, timeout: float) -> str:
    """'robot_3 lost (no pose or offset for > 2.0 s): shape re-planned for 9 of 10 robots' ('' when none)."""
    if not lost:
        return ""
    names = ", ".join(f"robot_{i}" for i in lost)
    return (f"{names} lost (no pose or offset for > {timeout:g} s): shape re-planned for "
            f"{robots - len(lost)} of {robots} robots")
