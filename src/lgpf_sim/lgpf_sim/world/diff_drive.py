"""A differential-drive (unicycle) robot with wheel-speed limits, and a position-target follower.

The model behind the bridge's position-control mode (paper IV-E): a target point arrives, the robot
turns and drives toward it, and halts after a fixed time (0.1 s in the paper). numpy, batched over
leading dimensions; a pose is (x, y, yaw).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiffDriveParams:
    """Geometry, limits and follower gains of a differential-drive robot (world units, seconds)."""

    wheel_base: float = 0.1
    """Distance between the two wheels."""
    max_wheel_speed: float = 0.5
    """Largest rim speed of either wheel."""
    linear_gain: float = 10.0
    """Forward speed per unit of distance to the target (before the wheel limit). 10 /s = 1 / dt: a
    robot behind the bridge covers its per-step target offset gain * u at 2u units/s, the speed an
    MPE robot reaches under u (force 5 u, damping 0.25, dt 0.1), so the policy's small offsets near a
    goal move it as in training (lgpf_robot_bridge README: what a lower gain does)."""
    angular_gain: float = 4.0
    """Turn rate per radian of heading error."""
    heading_tolerance: float = 1.0
    """Heading error (rad) above which the robot turns on the spot instead of driving."""
    arrive_tolerance: float = 1e-3
    """Distance at which the target counts as reached and the robot stops."""

    def __post_init__(self):
        for name in ("wheel_base", "max_wheel_speed", "linear_gain", "angular_gain",
                     "heading_tolerance", "arrive_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"DiffDriveParams.{name} must be a positive finite number, got {value!r}")


def unicycle_to_wheels(v, omega, params: DiffDriveParams):
    """(forward speed, turn rate) -> (left, right) wheel rim speeds."""
    half = 0.5 * params.wheel_base * np.asarray(omega)
    return np.asarray(v) - half, np.asarray(v) + half


def wheels_to_unicycle(left, right, params: DiffDriveParams):
    """(left, right) wheel rim speeds -> (forward speed, turn rate)."""
    left, right = np.asarray(left), np.asarray(right)
    return 0.5 * (left + right), (right - left) / params.wheel_base


def limit_wheel_speeds(v, omega, params: DiffDriveParams):
    """Scale (v, omega) down so neither wheel exceeds max_wheel_speed, keeping the path's curvature."""
    left, right = unicycle_to_wheels(v, omega, params)
    peak = np.maximum(np.abs(left), np.abs(right))
    scale = np.where(peak > params.max_wheel_speed, params.max_wheel_speed / np.maximum(peak, 1e-12), 1.0)
    return np.asarray(v) * scale, np.asarray(omega) * scale


def diff_drive_step(pose, v, omega, dt: float):
    """Exact integration of the unicycle over dt at constant (v, omega): pose [..., 3] -> pose [..., 3]."""
    pose = np.asarray(pose, dtype=np.float64)
    v, omega = np.asarray(v, dtype=np.float64), np.asarray(omega, dtype=np.float64)
    x, y, yaw = pose[..., 0], pose[..., 1], pose[..., 2]
    turn = omega * dt
    straight = np.abs(turn) < 1e-9
    safe_omega = np.where(straight, 1.0, omega)
    # on an arc: chord along the mean heading; straight: plain v dt
    dx = np.where(straight, v * dt * np.cos(yaw), v / safe_omega * (np.sin(yaw + turn) - np.sin(yaw)))
    dy = np.where(straight, v * dt * np.sin(yaw), -v / safe_omega * (np.cos(yaw + turn) - np.cos(yaw)))
    new_yaw = np.arctan2(np.sin(yaw + turn), np.cos(yaw + turn))
    return np.stack([x + dx, y + dy, new_yaw], axis=-1)


def position_target_command(pose, target, params: DiffDriveParams):
    """(v, omega) that turn a robot at pose [..., 3] toward target [..., 2] and drive onto it.

    Turns on the spot while the heading error exceeds heading_tolerance, otherwise drives with the
    speed scaled by cos(error) so it never drives away from the target; wheel limits applied.
    """
    pose = np.asarray(pose, dtype=np.float64)
    delta = np.asarray(target, dtype=np.float64) - pose[..., :2]
    distance = np.hypot(delta[..., 0], delta[..., 1])
    error = np.arctan2(delta[..., 1], delta[..., 0]) - pose[..., 2]
    error = np.arctan2(np.sin(error), np.cos(error))
    arrived = distance < params.arrive_tolerance
    omega = np.where(arrived, 0.0, params.angular_gain * error)
    drive = (~arrived) & (np.abs(error) <= params.heading_tolerance)
    v = np.where(drive, params.linear_gain * distance * np.cos(error), 0.0)
    return limit_wheel_speeds(v, omega, params)


def follow_position_target(pose, target, duration: float, params: DiffDriveParams, dt: float = 0.01):
    """Pose [..., 3] after following position_target_command toward target for duration, then halting."""
    steps = int(round(duration / dt))
    for _ in range(steps):
        v, omega = position_target_command(pose, target, params)
        pose = diff_drive_step(pose, v, omega, dt)
    return pose
