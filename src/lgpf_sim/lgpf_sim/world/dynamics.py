"""The MPE double-integrator dynamics of the holonomic robots and the action -> offset mapping.

One step, exactly as MPE's ``World.step`` for ``simple_spread`` (agents only, no landmarks collide):
    F = sensitivity * u (+ contact force);  v <- v (1 - damping) + F / m * dt;  p <- p + v * dt.
Works on numpy arrays and torch tensors, batched over leading dimensions.
"""
from __future__ import annotations

import numpy as np

from .array_backend import clip, constant_like, full_like, pairwise_distances, softplus, where
from .config import WorldConfig


_ACTION_TO_OFFSET = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def actions_to_offset(actions):
    """Five action values [..., 5] (idle, right, left, up, down) -> velocity offset u [..., 2]."""
    if actions.shape[-1] != 5:
        raise ValueError(f"actions need 5 values in the last axis (idle, right, left, up, down), "
                         f"got shape {tuple(actions.shape)}")
    # one matmul instead of two subtractions and a stack: rows idle, right, left, up, down
    return actions @ constant_like(actions, "action_to_offset", lambda: _ACTION_TO_OFFSET)


def contact_forces(pos, cfg: WorldConfig):
    """MPE's soft contact force on every robot [..., K, 2] from all others.

    MPE: penetration = k log(1 + exp(-(d - 2R) / k)), force on a = c * (p_a - p_b) / d * penetration.
    """
    dist = pairwise_distances(pos, pos)
    diff = pos[..., :, None, :] - pos[..., None, :, :]
    margin = cfg.contact_margin
    penetration = softplus(-(dist - 2 * cfg.radius) / margin) * margin
    safe = where(dist > 0, dist, full_like(dist, 1.0))
    # d = 0 is the robot itself (and coincident robots, which have no push direction)
    scale = cfg.contact_stiffness * penetration / safe * (dist > 0)
    return (scale[..., None] * diff).sum(-2)


def mpe_step(pos, vel, u, cfg: WorldConfig):
    """One MPE step: returns (new positions, new velocities), each [..., K, 2]."""
    force = cfg.sensitivity * u
    if cfg.contact_force:
        force = force + contact_forces(pos, cfg)
    new_vel = vel * (1.0 - cfg.damping) + force * (cfg.dt / cfg.mass)
    new_pos = pos + new_vel * cfg.dt
    return new_pos, new_vel


def offset_for_velocity(vel, desired_vel, cfg: WorldConfig):
    """The u in [-1, 1]^2 that brings the velocity closest to desired_vel in one step.

    Inverts v' = v (1 - damping) + sensitivity u dt / m per axis, then clips.
    """
    return clip((desired_vel - vel * (1.0 - cfg.damping)) / cfg.velocity_gain, -1.0, 1.0)
