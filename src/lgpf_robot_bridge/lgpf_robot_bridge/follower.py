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
A robot the brake holds at a standing robot's clearance while its target lies beyond that robot would
stand there for good (the policy points it past the other robot closer than the clearance): it escapes
instead. It turns on the spot to the tangent of the standing robot's clearance circle on its target's
side, turned ESCAPE_OUTWARD away from that robot, and drives only along headings that do not close on
it, so the pair's gap never shrinks by its motion; it goes back to its target once the straight way
there clears the standing robot by the clearance, the other robot moves off by the clearance, or the
target falls where that robot stands (within contact of it) or within its clearance right by the robot (it
stands: the clearance circle's point nearest the target is within depart_tolerance of it). A robot moving at it keeps the plain brake (each robot's brake stops it
within its half of the gap).
Every command is reachable from the previous one: each wheel's rim speed changes by at most
`max_wheel_accel` per second (both wheels scaled together, so the path's curvature is kept) and never
exceeds `max_wheel_speed`, so a base with those limits executes the commands without clipping them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

ESCAPE_GAP = 0.02
"""m: a robot the clearance brake holds within this of a standing robot's clearance may escape round it."""
ESCAPE_OUTWARD = 0.35
"""rad beyond the tangent of a standing robot's clearance circle, away from it, that a robot escaping the
brake's hold heads; it drives the faster the nearer its heading is to that, not at all once it is this far
off (so it never heads inside the tangent: the bearing's error under 1 cm pose noise at 2R + clearance is
~2 deg)."""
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
        self.escaping: np.ndarray | None = None   # the standing robot's centre while escaping its hold

    @property
    def resting(self) -> bool:
        """True when the last command was a standstill."""
        return not np.any(self.wheels)

    def unicycle(self) -> tuple[float, float]:
        """(v m/s, omega rad/s) of the wheel speeds last commanded."""
        left, right = self.wheels
        return float(0.5 * (left + right)), float((right - left) / self.cfg.wheel_base)

    def drive(self, pose, target, t: float, others=(), contact: float = 0.0, age: float = 0.0,
              standing=None) -> tuple[float, float]:
        """The command at time t toward target (x, y) from pose (x, y, yaw), taken `age` s ago, with the
        clearance brake against the other robots' centres `others` [m, 2] (contact: the centre distance at
        which two robots touch, 2R); `standing` [bool per other robot]: which of them stand still (the
        robots a held robot may escape round; none when not given)."""
        v, omega = self._wanted(pose, target)
        others = np.asarray(others, dtype=float).reshape(-1, 2)
        if not len(others) or self.cfg.clearance <= 0:
            self.escaping = None
            return self._ramp((v, omega), t)
        standing = np.zeros(len(others), bool) if standing is None else np.asarray(standing, bool)
        escape = self._escape(pose, target, others, standing, contact, v, age)
        if escape is not None:
            v, omega = escape
        if v > 0:
            v = min(v, self.clear_speed(pose, others, contact, age))
        return self._ramp((v, omega), t)

    def _escape(self, pose, target, others, standing, contact: float, v: float, age: float = 0.0):
        """(v, omega) along the clearance circle of the standing robot whose clearance holds this one off
        a target beyond it, or None: no such robot (the escape entered, kept or left here)."""
        cfg = self.cfg
        here = np.asarray(pose[:2], dtype=float)
        to = np.asarray(target, dtype=float) - here
        reach = float(np.hypot(*to))
        keep = contact + cfg.clearance
        if self.seated or reach < 1e-9:
            self.escaping = None
            return None
        offsets = others - here
        distance = np.hypot(offsets[:, 0], offsets[:, 1])
        if self.escaping is not None:   # the same robot: the one nearest where it stood, until it moves away
            j = int(np.argmin(np.hypot(*(others - self.escaping).T)))
            if np.hypot(*(others[j] - self.escaping)) > cfg.clearance or distance[j] > keep + ESCAPE_GAP:
                self.escaping = None
        if self.escaping is None:       # held: driving ahead, the brake binds within ESCAPE_GAP of its clearance
            heading = np.array([math.cos(float(pose[2])), math.sin(float(pose[2]))])
            closing = offsets @ heading / np.maximum(distance, 1e-9)
            held = standing & (closing > 0) & (distance < keep + ESCAPE_GAP)
            if v <= 0 or not np.any(held) or self.clear_speed(pose, others, contact, age) >= v:
                return None
            j = int(np.flatnonzero(held)[np.argmin(distance[held])])
        towards = offsets[j] / max(distance[j], 1e-9)
        # the straight way to the target: its closest approach to robot j within the target's reach
        along = float(np.clip(to @ offsets[j] / reach, 0.0, reach))
        passing = float(np.hypot(*(here + to / reach * along - others[j])))
        # the straight way clears it; or the target lies where it stands, or within its clearance with the
        # robot already at the point of the clearance circle nearest the target (the brake holds it there)
        beyond = np.asarray(target, float) - others[j]
        spread = float(np.hypot(*beyond))
        nearest = others[j] + beyond / max(spread, 1e-9) * keep
        if passing >= keep or spread <= contact or (
                spread < keep and np.hypot(*(nearest - here)) <= cfg.depart_tolerance):
            self.escaping = None
            return None
        self.escaping = others[j].copy()
        side = 1.0 if towards[0] * to[1] - towards[1] * to[0] >= 0 else -1.0   # the target's side of j
        angle = math.atan2(towards[1], towards[0]) + side * (0.5 * math.pi + ESCAPE_OUTWARD)
        error = angle - float(pose[2])
        error = math.atan2(math.sin(error), math.cos(error))
        speed = min(self._approach_speed(reach), cfg.max_wheel_speed)
        # the bearing turns at speed / distance as it drives round: fed forward, the gain takes the rest
        omega = cfg.angular_gain * error + side * speed / max(distance[j], 1e-9)
        v = speed * max(0.0, 1.0 - abs(error) / ESCAPE_OUTWARD)   # on the spot until it heads out
        return self._within_wheel_speed(v, omega)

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
        v = 0.0 if self.turning else self._approach_speed(distance) * math.cos(error)
        return self._within_wheel_speed(v, omega)

    def _approach_speed(self, distance: float) -> float:
        """Forward speed toward a point this far: proportional to the distance, and low enough to stop on it
        at max_wheel_accel."""
        cfg = self.cfg
        return min(cfg.linear_gain * distance, math.sqrt(2.0 * cfg.max_wheel_accel * distance))

    def _within_wheel_speed(self, v: float, omega: float) -> tuple[float, float]:
        """(v, omega) scaled together so that neither wheel exceeds max_wheel_speed (the curvature kept)."""
        cfg = self.cfg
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
