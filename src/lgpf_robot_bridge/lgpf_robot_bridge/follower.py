"""The bridge's cmd_vel follower: one differential-drive base driven to a position target within its
wheel-speed and wheel-acceleration limits, holding still once seated (ROS-free; SI units: m, s, rad).

Two deadbands with hysteresis keep a robot under pose noise from chasing the noise:
- arrival: a robot within `arrive_tolerance` of its target is seated and commanded nothing; it moves
  again only for a target more than `depart_tolerance` away (noisy poses jitter the distance to a target
  a few cm away across the first threshold, not across both);
- heading: a robot turns on the spot once its heading error exceeds `heading_tolerance` and drives again
  only when the error is below `heading_resume`.
A clearance brake keeps it off the other robots: its forward speed toward a tracked robot is capped so
that, braking at `max_wheel_accel`, it stops within its half of the gap left beyond `clearance` (the
other robot's follower takes the other half), from where its own pose puts it now (the pose's age times
its own speed, along its heading). A differential-drive base cannot sidestep: the policy's avoidance,
learned on holonomic robots, turns it in place while a robot driving at it keeps coming.
Every command is reachable from the previous one: each wheel's rim speed changes by at most
`max_wheel_accel` per second (both wheels scaled together, so the path's curvature is kept) and never
exceeds `max_wheel_speed`, so a base with those limits executes the commands without clipping them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

MAX_STEP = 0.02
"""s: the longest time one command step is taken to span (a base at rest gets a first step, not a jump)."""


@dataclass(frozen=True)
class FollowerConfig:
    """A TurtleBot-class base (TurtleBot3 Burger: wheel base 0.16 m, 0.22 m/s) and the follower's gains."""

    wheel_base: float = 0.16
    """m between the two wheels' contact points."""
    max_wheel_speed: float = 0.22
    """m/s: the largest rim speed commanded to either wheel."""
    max_wheel_accel: float = 1.0
    """m/s^2: the largest change of either wheel's rim speed per second (half the ~2 m/s^2 a torque-limited
    1 kg base reaches, so a loaded base still follows)."""
    linear_gain: float = 5.0
    """1/s: forward speed per metre of distance to the target."""
    angular_gain: float = 4.0
    """1/s: turn rate per radian of heading error."""
    heading_tolerance: float = 1.0
    """rad: above this heading error the robot stops driving and turns on the spot."""
    heading_resume: float = 0.3
    """rad: a robot turning on the spot drives again once its heading error is below this."""
    arrive_tolerance: float = 0.02
    """m: a robot this close to its target is seated and held still."""
    depart_tolerance: float = 0.05
    """m: a seated robot moves again only for a target farther than this."""
    clearance: float = 0.05
    """m of gap kept beyond contact to every tracked robot by the clearance brake (0 = no brake): 1 cm pose
    noise on either robot and the distance a robot covers while its pose is a frame and the delay old, with
    room to spare."""

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            zero = f.name == "clearance"   # 0 turns the brake off
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0 or (value == 0 and not zero):
                raise ValueError(f"{f.name} must be a {'non-negative' if zero else 'positive'} finite number, "
                                 f"got {value!r}")
        if self.heading_resume > self.heading_tolerance:
            raise ValueError(f"heading_resume {self.heading_resume} must not exceed heading_tolerance "
                             f"{self.heading_tolerance} (the hysteresis band)")
        if self.depart_tolerance < self.arrive_tolerance:
            raise ValueError(f"depart_tolerance {self.depart_tolerance} must not be below arrive_tolerance "
                             f"{self.arrive_tolerance} (the hysteresis band)")

    @property
    def max_angular_speed(self) -> float:
        """rad/s: turning on the spot with both wheels at max_wheel_speed."""
        return 2.0 * self.max_wheel_speed / self.wheel_base


class Follower:
    """One robot's follower state: the wheel speeds last commanded, seated, turning on the spot."""

    def __init__(self, cfg: FollowerConfig):
        self.cfg = cfg
        self.wheels = np.zeros(2)        # (left, right) rim speeds last commanded, m/s
        self.time: float | None = None   # when they were commanded
        self.seated = False
        self.turning = False

    @property
    def resting(self) -> bool:
        """True when the last command was a standstill."""
        return not np.any(self.wheels)

    def unicycle(self) -> tuple[float, float]:
        """(v m/s, omega rad/s) of the wheel speeds last commanded."""
        left, right = self.wheels
        return float(0.5 * (left + right)), float((right - left) / self.cfg.wheel_base)

    def drive(self, pose, target, t: float, others=(), contact: float = 0.0, age: float = 0.0) -> tuple[float, float]:
        """The command at time t toward target (x, y) from pose (x, y, yaw), taken `age` s ago, with the
        clearance brake against the other robots' centres `others` [m, 2] (contact: the centre distance at
        which two robots touch, 2R)."""
        v, omega = self._wanted(pose, target)
        if v > 0 and len(others) and self.cfg.clearance > 0:
            v = min(v, self.clear_speed(pose, others, contact, age))
        return self._ramp((v, omega), t)

    def clear_speed(self, pose, others, contact: float, age: float = 0.0) -> float:
        """The fastest forward speed (m/s) from which the robot, braking at max_wheel_accel, stops within
        half of each gap ahead of it (centre distance - contact - clearance, from where it is now: its pose
        advanced age s at its last commanded speed); a robot beside or behind it does not limit it."""
        cfg = self.cfg
        heading = np.array([math.cos(float(pose[2])), math.sin(float(pose[2]))])
        here = np.asarray(pose[:2], dtype=float) + heading * max(self.unicycle()[0], 0.0) * age
        offsets = np.asarray(others, dtype=float).reshape(-1, 2) - here
        distance = np.hypot(offsets[:, 0], offsets[:, 1])
        closing = offsets @ heading / np.maximum(distance, 1e-9)     # cos of the angle between heading and it
        ahead = closing > 0
        if not np.any(ahead):
            return math.inf
        gap = np.maximum(distance[ahead] - contact - cfg.clearance, 0.0)
        # forward speed v closes at v cos; braking at a stops it within (v cos)^2 / (2 a cos) = v^2 cos / (2 a)
        return float(np.min(np.sqrt(cfg.max_wheel_accel * gap / closing[ahead])))

    def stop(self, t: float) -> tuple[float, float]:
        """The command at time t toward a standstill, as fast as the acceleration limit allows."""
        return self._ramp((0.0, 0.0), t)

    def halt(self) -> None:
        """An immediate standstill (the watchdog's: the base brakes as hard as it can)."""
        self.wheels[:] = 0.0

    def _wanted(self, pose, target) -> tuple[float, float]:
        cfg = self.cfg
        dx, dy = float(target[0]) - float(pose[0]), float(target[1]) - float(pose[1])
        distance = math.hypot(dx, dy)
        if self.seated and distance > cfg.depart_tolerance:
            self.seated = False
        elif not self.seated and distance < cfg.arrive_tolerance:
            self.seated, self.turning = True, False
        if self.seated:
            return 0.0, 0.0
        error = math.atan2(dy, dx) - float(pose[2])
        error = math.atan2(math.sin(error), math.cos(error))
        if self.turning and abs(error) < cfg.heading_resume:
            self.turning = False
        elif not self.turning and abs(error) > cfg.heading_tolerance:
            self.turning = True
        omega = cfg.angular_gain * error
        # forward speed: proportional to the distance, and low enough to stop on the target at max_wheel_accel
        v = 0.0 if self.turning else min(cfg.linear_gain * distance,
                                         math.sqrt(2.0 * cfg.max_wheel_accel * distance)) * math.cos(error)
        half = 0.5 * cfg.wheel_base * omega
        peak = max(abs(v - half), abs(v + half))
        scale = min(1.0, cfg.max_wheel_speed / peak) if peak > 0 else 1.0
        return v * scale, omega * scale

    def _ramp(self, wanted, t: float) -> tuple[float, float]:
        cfg = self.cfg
        v, omega = wanted
        half = 0.5 * cfg.wheel_base * omega
        goal = np.array([v - half, v + half])
        dt = MAX_STEP if self.time is None else min(max(t - self.time, 0.0), MAX_STEP)
        change = goal - self.wheels
        largest = float(np.max(np.abs(change)))
        allowed = cfg.max_wheel_accel * dt
        if largest > allowed:
            change *= allowed / largest
        self.wheels = np.clip(self.wheels + change, -cfg.max_wheel_speed, cfg.max_wheel_speed)
        if np.all(np.abs(self.wheels) < 1e-12):
            self.wheels[:] = 0.0
        self.time = t
        return self.unicycle()
