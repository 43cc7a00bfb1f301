"""Observation layout, ordering and padding; numpy/torch agreement; the large-K paths; reward;
permutation equivariance of observation, reward and metrics."""
import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st

from lgpf_sim.world import metrics
from lgpf_sim.world.observation import obs_dim, observe
from lgpf_sim.world.reward import formation_reward

R = 0.15


def test_layout_ordering_and_zero_padding_for_one_robot_team():
    pos = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 1.0]])
    vel = np.array([[0.1, -0.2], [0.0, 0.0], [0.0, 0.0]])
    goals = np.array([[0.0, -2.0], [0.5, 0.0]])
    obs = observe(pos, vel, goals, k=3)
    assert obs.shape == (3, obs_dim(3)) == (3, 16)
    np.testing.assert_allclose(obs[0, :4], [0.1, -0.2, 0.0, 0.0])
    # goals nearest first: (0.5, 0) at 0.5 then (0, -2) at 2; third slot padded with zeros
    np.testing.assert_allclose(obs[0, 4:10], [0.5, 0.0, 0.0, -2.0, 0.0, 0.0])
    # other robots nearest first: (0, 1) then (3, 0); the third slot is padding (only 2 others)
    np.testing.assert_allclose(obs[0, 10:16], [0.0, 1.0, 3.0, 0.0, 0.0, 0.0])
    # robot 1 sees goal (0.5,0) at 2.5, then (0,-2) at 3.6; robots (0,0) at 3, (0,1) at 3.16
    np.testing.assert_allclose(obs[1, 4:8], [-2.5, 0.0, -3.0, -2.0])
    np.testing.assert_allclose(obs[1, 10:14], [-3.0, 0.0, -3.0, 1.0])


def test_nearest_is_euclidean_not_manhattan_or_per_axis():
    pos = np.zeros((1, 2))
    goals = np.array([[0.9, 0.9], [0.0, 1.2]])   # L1: 1.8 vs 1.2; L2: 1.27 vs 1.2; Linf: 0.9 vs 1.2
    obs = observe(pos, np.zeros((1, 2)), goals, k=1)
    np.testing.assert_allclose(obs[0, 4:6], [0.0, 1.2])


def test_single_robot_has_all_robot_slots_padded():
    obs = observe(np.array([[1.0, 1.0]]), np.zeros((1, 2)), np.array([[0.0, 0.0]]), k=5)
    np.testing.assert_allclose(obs[0, 4:6], [-1.0, -1.0])
    assert not obs[0, 6:].any()


def test_batched_equals_one_by_one_and_rejects_bad_shapes():
    rng = np.random.default_rng(2)
    pos, vel, goals = rng.normal(size=(4, 3, 8, 2)), rng.normal(size=(4, 3, 8, 2)), rng.normal(size=(4, 3, 8, 2))
    batched = observe(pos, vel, goals, 5)
    for i in range(4):
        for j in range(3):
            np.testing.assert_array_equal(batched[i, j], observe(pos[i, j], vel[i, j], goals[i, j], 5))
    with pytest.raises(ValueError, match="observe expects"):
        observe(pos, vel[..., :1], goals, 5)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 6), st.integers(0, 10_000))
def test_numpy_and_torch_observe_agree(n_robots, n_goals, k, seed):
    rng = np.random.default_rng(seed)
    pos, vel = rng.uniform(-3, 3, (2, n_robots, 2)), rng.normal(size=(2, n_robots, 2))
    goals = rng.uniform(-3, 3, (2, n_goals, 2))
    expected = observe(pos, vel, goals, k)
    got = observe(torch.tensor(pos), torch.tensor(vel), torch.tensor(goals), k).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_float32_torch_observe_agrees_with_float64_numpy():
    # fixed seed: float32 rounding could reorder a near-tie, which this set does not have
    rng = np.random.default_rng(5)
    pos, vel, goals = rng.uniform(-3, 3, (8, 20, 2)), rng.normal(size=(8, 20, 2)), rng.uniform(-3, 3, (8, 20, 2))
    got32 = observe(*(torch.tensor(a, dtype=torch.float32) for a in (pos, vel, goals)), 5).numpy()
    np.testing.assert_allclose(got32, observe(pos, vel, goals, 5), atol=1e-5)


def test_large_k_paths_match_the_dense_path():
    rng = np.random.default_rng(3)
    pos, vel, goals = rng.uniform(-3, 3, (2, 60, 2)), rng.normal(size=(2, 60, 2)), rng.uniform(-3, 3, (2, 45, 2))
    dense = observe(pos, vel, goals, 5, method="dense")
    few = [a[:, :n] for a, n in ((pos, 3), (vel, 3), (goals, 2))]    # padding: 3 robots, 2 goals, k = 5
    few_dense = observe(*few, 5, method="dense")
    tensors = [torch.tensor(a) for a in (pos, vel, goals)]
    few_tensors = [torch.tensor(a) for a in few]
    np.testing.assert_allclose(observe(pos, vel, goals, 5, method="kdtree"), dense, atol=1e-12)
    np.testing.assert_allclose(observe(*tensors, 5, method="kdtree").numpy(), dense, atol=1e-12)   # torch CPU
    # the CUDA path, with blocks of a few robots' rows (block_entries 1: one robot a block)
    for entries in (1, 500):
        blocks = observe(*tensors, 5, method="blocks", block_entries=entries).numpy()
        np.testing.assert_allclose(blocks, dense, atol=1e-12)
    np.testing.assert_allclose(observe(*few, 5, method="kdtree"), few_dense)
    np.testing.assert_allclose(observe(*few_tensors, 5, method="kdtree").numpy(), few_dense)
    np.testing.assert_allclose(observe(*few_tensors, 5, method="blocks", block_entries=1).numpy(), few_dense)
    with pytest.raises(ValueError, match="blocks method works on torch"):
        observe(pos, vel, goals, 5, method="blocks")
    with pytest.raises(ValueError, match="method must be one of"):
        observe(pos, vel, goals, 5, method="fast")


def test_reward_hand_case_uses_nearest_robot_per_goal_and_inclusive_2r():
    pos = np.array([[0.0, 0.0], [2 * R, 0.0], [3.0, 0.0]])   # pair (0,1) exactly 2R apart: penalised
    goals = np.array([[0.0, 1.0], [3.0, 0.5]])
    # r_p = -(1.0 + 0.5); r_c = -1 (one pair within <= 2R)
    assert formation_reward(pos, goals, R, alpha=2.0) == pytest.approx(-1.5 - 2.0)
    pos[1, 0] = 2 * R + 1e-9
    assert formation_reward(pos, goals, R, alpha=2.0) == pytest.approx(-1.5)
    three_close = np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]])
    assert formation_reward(three_close, np.zeros((1, 2)), R) == pytest.approx(-3.0)


def test_reward_batched_numpy_and_torch_agree():
    rng = np.random.default_rng(4)
    pos, goals = rng.uniform(-1, 1, (5, 9, 2)), rng.uniform(-1, 1, (5, 9, 2))
    r = formation_reward(pos, goals, R, 1.0)
    assert r.shape == (5,)
    np.testing.assert_allclose(formation_reward(torch.tensor(pos), torch.tensor(goals), R, 1.0).numpy(), r)


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 15), st.integers(0, 10_000))
def test_shuffling_robots_and_goals_permutes_obs_and_keeps_reward_and_metrics(n, seed):
    rng = np.random.default_rng(seed)
    traj = rng.uniform(-1.5, 1.5, (6, n, 2))
    vel = rng.normal(size=(n, 2))
    goals = rng.uniform(-1.5, 1.5, (n, 2))
    robot_perm, goal_perm = rng.permutation(n), rng.permutation(n)
    traj_p, vel_p, goals_p = traj[:, robot_perm], vel[robot_perm], goals[goal_perm]

    np.testing.assert_allclose(observe(traj_p[-1], vel_p, goals_p, 5),
                               observe(traj[-1], vel, goals, 5)[robot_perm], atol=1e-12)
    assert formation_reward(traj_p[-1], goals_p, R) == pytest.approx(formation_reward(traj[-1], goals, R))
    assert metrics.completion_rate(traj_p[-1], goals_p, R) == metrics.completion_rate(traj[-1], goals, R)
    assert metrics.collisions(traj_p, R) == metrics.collisions(traj, R)
    assert metrics.inter_agent_distance(traj_p, R) == pytest.approx(metrics.inter_agent_distance(traj, R))
    assert metrics.time_to_formation(traj_p, goals_p, R) == metrics.time_to_formation(traj, goals, R)
