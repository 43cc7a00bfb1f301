"""MPE dynamics against the closed-form update, the action mapping, config validation, diff drive."""
import numpy as np
import pytest
import torch

from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.diff_drive import (DiffDriveParams, diff_drive_step, follow_position_target,
                                 limit_wheel_speeds, unicycle_to_wheels)
from lgpf_sim.world.dynamics import actions_to_offset, contact_forces, mpe_step, offset_for_velocity


def test_actions_to_offset_is_right_minus_left_and_up_minus_down():
    a = np.array([[0.3, 1.0, 0.25, 0.0, 0.5]])
    np.testing.assert_allclose(actions_to_offset(a), [[0.75, -0.5]])
    t = actions_to_offset(torch.tensor(a))
    np.testing.assert_allclose(t.numpy(), [[0.75, -0.5]])
    with pytest.raises(ValueError, match="5 values"):
        actions_to_offset(np.zeros((2, 4)))


def test_mpe_step_matches_the_closed_form_update():
    cfg = WorldConfig()
    pos = np.array([[0.5, -1.0], [2.0, 2.0]])
    vel = np.array([[1.0, 0.0], [-0.4, 0.2]])
    u = np.array([[1.0, -0.5], [0.0, 0.3]])
    new_pos, new_vel = mpe_step(pos, vel, u, cfg)
    # v' = 0.75 v + 5 u * 0.1 / 1 ; p' = p + 0.1 v'
    expected_vel = 0.75 * vel + 0.5 * u
    np.testing.assert_allclose(new_vel, expected_vel)
    np.testing.assert_allclose(new_pos, pos + 0.1 * expected_vel)


def test_mpe_closed_form_over_many_steps_and_terminal_speed():
    cfg = WorldConfig()
    pos, vel = np.zeros((1, 2)), np.zeros((1, 2))
    u = np.array([[1.0, 0.0]])
    for _ in range(60):
        pos, vel = mpe_step(pos, vel, u, cfg)
    # geometric series v_n = (s dt / m) (1 - 0.75^n) / 0.25 -> terminal speed 2.0
    n = 60
    v_n = 0.5 * (1 - 0.75 ** n) / 0.25
    x_n = 0.1 * sum(0.5 * (1 - 0.75 ** i) / 0.25 for i in range(1, n + 1))
    assert vel[0, 0] == pytest.approx(v_n)
    assert pos[0, 0] == pytest.approx(x_n)
    assert cfg.terminal_speed == pytest.approx(2.0)
    assert vel[0, 0] == pytest.approx(cfg.terminal_speed, rel=1e-6)


def test_mpe_step_torch_matches_numpy_with_batch_dims():
    cfg = WorldConfig(contact_force=True)
    rng = np.random.default_rng(1)
    pos, vel = rng.uniform(-0.3, 0.3, (3, 6, 2)), rng.normal(size=(3, 6, 2))
    u = rng.uniform(-1, 1, (3, 6, 2))
    p_np, v_np = mpe_step(pos, vel, u, cfg)
    p_t, v_t = mpe_step(torch.tensor(pos), torch.tensor(vel), torch.tensor(u), cfg)
    np.testing.assert_allclose(p_t.numpy(), p_np, atol=1e-12)
    np.testing.assert_allclose(v_t.numpy(), v_np, atol=1e-12)


def test_contact_force_matches_mpe_formula_and_is_equal_and_opposite():
    cfg = WorldConfig(contact_force=True)
    pos = np.array([[0.0, 0.0], [0.25, 0.0], [5.0, 5.0]])
    f = contact_forces(pos, cfg)
    d, k = 0.25, cfg.contact_margin
    penetration = np.logaddexp(0, -(d - 2 * cfg.radius) / k) * k
    magnitude = cfg.contact_stiffness * penetration
    np.testing.assert_allclose(f[0], [-magnitude, 0.0])
    np.testing.assert_allclose(f[1], [magnitude, 0.0])
    np.testing.assert_allclose(f[2], [0.0, 0.0], atol=1e-12)
    # far apart robots feel (numerically) nothing
    assert np.abs(contact_forces(np.array([[0.0, 0.0], [1.0, 0.0]]), cfg)).max() < 1e-100


def test_contact_force_only_when_enabled():
    pos = np.array([[0.0, 0.0], [0.2, 0.0]])
    vel, u = np.zeros((2, 2)), np.zeros((2, 2))
    p_off, _ = mpe_step(pos, vel, u, WorldConfig())
    p_on, _ = mpe_step(pos, vel, u, WorldConfig(contact_force=True))
    np.testing.assert_allclose(p_off, pos)
    assert p_on[0, 0] < 0 < p_on[1, 0] - 0.2


def test_offset_for_velocity_inverts_the_velocity_update_and_clips():
    cfg = WorldConfig()
    vel = np.array([[1.0, -1.0]])
    target = np.array([[1.2, -0.5]])
    u = offset_for_velocity(vel, target, cfg)
    _, new_vel = mpe_step(np.zeros((1, 2)), vel, u, cfg)
    np.testing.assert_allclose(new_vel, target)
    assert np.abs(offset_for_velocity(vel, np.array([[9.0, -9.0]]), cfg)).max() == 1.0


@pytest.mark.parametrize("changes, message", [
    ({"radius": -1.0}, "radius"), ({"damping": 1.0}, "damping"), ({"k_nearest": 0}, "k_nearest"),
    ({"episode_steps": 2.5}, "episode_steps"), ({"alpha": float("nan")}, "alpha"),
    ({"goal_spacing": 0.0}, "goal_spacing"),
])
def test_world_config_rejects_bad_values_with_readable_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        WorldConfig(**changes)


def test_world_config_spacings_default_to_multiples_of_r():
    cfg = WorldConfig(radius=0.2)
    assert cfg.goal_spacing == pytest.approx(0.9) and cfg.start_spacing == pytest.approx(0.42)


def test_diff_drive_arc_integration_is_exact_for_a_full_circle():
    params = DiffDriveParams()
    pose = np.array([1.0, 0.0, np.pi / 2])
    # omega = 1, v = 1: circle of radius 1 about the origin; quarter turn lands on (0, 1)
    out = diff_drive_step(pose, 1.0, 1.0, np.pi / 2)
    np.testing.assert_allclose(out, [0.0, 1.0, np.pi], atol=1e-12)
    straight = diff_drive_step(np.array([0.0, 0.0, 0.0]), 0.5, 0.0, 2.0)
    np.testing.assert_allclose(straight, [1.0, 0.0, 0.0])
    assert params.wheel_base > 0


def test_wheel_limits_scale_both_wheels_and_keep_curvature():
    params = DiffDriveParams(wheel_base=0.1, max_wheel_speed=0.5)
    v, w = limit_wheel_speeds(1.0, 4.0, params)
    left, right = unicycle_to_wheels(v, w, params)
    assert max(abs(left), abs(right)) == pytest.approx(0.5)
    assert w / v == pytest.approx(4.0)


def test_position_follower_reaches_a_target_behind_it_and_halts():
    params = DiffDriveParams()
    pose = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.pi]])
    target = np.array([[0.3, 0.2], [0.3, 0.2]])
    moved = follow_position_target(pose, target, 0.1, params)
    # facing it: drives closer; facing away: turns on the spot first
    assert np.linalg.norm(moved[0, :2] - target[0]) < np.linalg.norm(target[0])
    np.testing.assert_allclose(moved[1, :2], [0.0, 0.0])
    bearing = np.arctan2(0.2, 0.3)
    assert abs(np.angle(np.exp(1j * (moved[1, 2] - bearing)))) < np.pi - bearing
    for _ in range(60):
        moved = follow_position_target(moved, target, 0.1, params)
    np.testing.assert_allclose(moved[:, :2], target, atol=5e-3)
