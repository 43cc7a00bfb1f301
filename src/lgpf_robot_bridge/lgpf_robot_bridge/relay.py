"""ROS-free core of the pose relay: what crosses a robot's own link of the tracked swarm.

The tracker (or the sim node standing in for it) publishes robot_<j>/pose for every robot on the base
host. A one-robot bridge needs its own pose and the poses of the robots its observation senses (within
the world's sensing_radius; every robot for the paper's observation), and which of them still have a
policy that speaks (its shield and finishing assist). The relay, on the base, sends each robot exactly
that as one message per frame (robot_<i>/neighbours), instead of K pose topics and K - 1 offset topics
each (K^2 deliveries a frame leaving the base, K + K - 1 streams into each robot).

A message is a float32 table, one row per robot in COLUMNS: the robot's id, its tracked x, y, yaw, the
age of that pose on the base (s: the receiving bridge dates it by its own clock, now - age, so no clock
is compared across hosts) and 1.0 where the robot's velocity offset reached the base within
command_timeout. The receiving robot's own row comes first.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

COLUMNS = ("robot", "x", "y", "yaw", "age", "speaks")
"""The columns of a relayed row, in order (the message's layout label joins them with ',')."""
LABEL = ",".join(COLUMNS)


@dataclass(frozen=True)
class RelayConfig:
    """Who gets which robots, and when a pose or a policy counts as current."""

    robots: int
    reach: float = math.inf
    """m: a robot gets the robots within this of it (its sensing radius plus a margin; inf = every robot)."""
    pose_timeout: float = 0.5
    """s: a pose older than this on the base is not relayed (the bridge ages the last one it has)."""
    command_timeout: float = 0.5
    """s: a robot whose velocity offset reached the base within this speaks."""

    def __post_init__(self):
        if not (isinstance(self.robots, int) and self.robots >= 1):
            raise ValueError(f"robots must be an integer >= 1, got {self.robots!r}")
        if not self.reach > 0:
            raise ValueError(f"reach must be > 0 m (inf: every robot), got {self.reach!r}")
        for name in ("pose_timeout", "command_timeout"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number of seconds, got {value!r}")


class PoseRelay:
    """The base's latest pose and offset time of every robot; rows() gives each robot its table."""

    def __init__(self, cfg: RelayConfig):
        self.cfg = cfg
        self.pose = np.full((cfg.robots, 3), np.nan)       # x, y, yaw
        self.pose_time = np.full(cfg.robots, -np.inf)
        self.offset_time = np.full(cfg.robots, -np.inf)

    def on_pose(self, i: int, t: float, x: float, y: float, yaw: float) -> None:
        if t >= self.pose_time[i]:
            self.pose[i] = (x, y, yaw)
            self.pose_time[i] = t

    def on_offset(self, i: int, t: float) -> None:
        self.offset_time[i] = max(self.offset_time[i], t)

    def rows(self, t: float) -> dict[int, np.ndarray]:
        """robot i -> its table [n, len(COLUMNS)] (float32): itself first, then the other robots with a
        pose no older than pose_timeout within reach of it; only robots with a current pose get one."""
        cfg = self.cfg
        age = t - self.pose_time
        current = np.flatnonzero(age <= cfg.pose_timeout)
        if len(current) == 0:
            return {}
        table = np.empty((len(current), len(COLUMNS)), np.float32)
        table[:, 0] = current
        table[:, 1:4] = self.pose[current]
        table[:, 4] = np.maximum(age[current], 0.0)
        table[:, 5] = (t - self.offset_time[current]) <= cfg.command_timeout
        xy = self.pose[current, :2]
        d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        out = {}
        for n, i in enumerate(current):
            near = np.flatnonzero((d[n] <= cfg.reach) & (np.arange(len(current)) != n))
            out[int(i)] = table[np.concatenate(([n], near))]
        return out


def decode(data, columns: int = len(COLUMNS)) -> list[tuple[int, float, float, float, float, bool]]:
    """A relayed table's flat data -> [(robot, x, y, yaw, age, speaks)]; ValueError for a table that is not
    whole rows, or a row with a robot id that is not a whole number >= 0."""
    flat = np.asarray(data, dtype=np.float64)
    if flat.size % columns:
        raise ValueError(f"a relayed table has {flat.size} numbers, not whole rows of {columns}")
    out = []
    for robot, x, y, yaw, age, speaks in flat.reshape(-1, columns):
        if not (robot >= 0 and robot == int(robot)):
            raise ValueError(f"a relayed row names robot {robot!r}, not a robot id")
        out.append((int(robot), float(x), float(y), float(yaw), float(age), bool(speaks > 0.5)))
    return out
