"""VecFormationEnv: reset and auto-reset semantics, rewards and info against the core functions,
goal samplers, and the large-K step path against the dense one."""
import numpy as np
import pytest
import torch
from scipy.spatial.distance import pdist

from lgpf_sim.world import metrics
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.dynamics import actions_to_offset, mpe_step
from lgpf_sim.world.observation import observe
from lgpf_sim.world.reward import formation_reward
from lgpf_sim.world.vec_env import MixedGoalSampler, RandomGoalSampler, ShapeGoalSampler, VecFormationEnv

CFG = WorldConfig(episode_steps=5)


def test_reset_places_spaced_starts_and_goals_at_rest():
    env = VecFormationEnv(num_envs=4, num_robots=10, cfg=CFG, seed=1, pool_size=8)
    obs = env.reset()
    assert obs.shape == (4, 10, env.obs_dim)
    assert not env.velocities.any() and not env.t.any()
    for b in range(4):
        # symmetries of the square keep the spacing (up to float32 rounding)
        assert pdist(env.positions[b].numpy()).min() >= CFG.start_spacing - 1e-5
        assert pdist(env.goals[b].numpy()).min() >= CFG.goal_spacing - 1e-5
        assert env.positions[b].abs().max() <= CFG.half_width + 1e-5
    np.testing.assert_allclose(obs.numpy(), observe(env.positions, env.velocities, env.goals, 5).numpy())


def test_step_matches_dynamics_reward_and_metrics():
    env = VecFormationEnv(num_envs=3, num_robots=6, cfg=CFG, seed=2, dtype=torch.float64)
    env.reset()
    actions = torch.rand(3, 6, 5, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    pos0, vel0, goals = env.positions.clone(), env.velocities.clone(), env.goals.clone()
    next_obs, reward, done, info = env.step(actions)
    pos1, vel1 = mpe_step(pos0, vel0, actions_to_offset(actions), CFG)
    torch.testing.assert_close(env.positions, pos1)
    torch.testing.assert_close(next_obs, observe(pos1, vel1, goals, 5))
    torch.testing.assert_close(reward, formation_reward(pos1, goals, CFG.radius, CFG.alpha))
    for b in range(3):
        p, g = pos1[b].numpy(), goals[b].numpy()
        assert info["completion"][b].item() == pytest.approx(metrics.completion_rate(p, g, CFG.radius))
        assert info["collisions"][b].item() == metrics.collisions(p[None], CFG.radius)
    assert not done.any() and (env.t == 1).all()


def test_auto_reset_after_episode_steps_keeps_terminal_obs_in_next_obs():
    env = VecFormationEnv(num_envs=2, num_robots=4, cfg=CFG, seed=3)
    env.reset()
    push = torch.zeros(2, 4, 5)
    push[..., 1] = 1.0   # everyone drives right
    for step in range(1, CFG.episode_steps):
        _, _, done, _ = env.step(push)
        assert not done.any() and (env.t == step).all()
    before = env.positions.clone()
    next_obs, _, done, _ = env.step(push)
    assert done.all() and (env.t == 0).all() and not env.velocities.any()
    # next_obs is the terminal observation (moved right from `before`), env.obs the fresh episode
    terminal_pos = next_obs[..., 2:4]
    assert (terminal_pos[..., 0] > before[..., 0]).all()
    torch.testing.assert_close(env.obs, observe(env.positions, env.velocities, env.goals, 5))
    assert not torch.equal(env.obs, next_obs)


def test_partial_reset_touches_only_the_chosen_envs():
    env = VecFormationEnv(num_envs=3, num_robots=5, cfg=CFG, seed=4)
    env.reset()
    env.step(torch.rand(3, 5, 5))
    kept_pos, kept_obs = env.positions[[0, 2]].clone(), env.obs[[0, 2]].clone()
    env.reset(torch.tensor([1]))
    assert env.t.tolist() == [1, 0, 1]
    torch.testing.assert_close(env.positions[[0, 2]], kept_pos)
    torch.testing.assert_close(env.obs[[0, 2]], kept_obs)
    assert not env.velocities[1].any()


def test_same_seed_same_episodes():
    a = VecFormationEnv(num_envs=2, num_robots=5, cfg=CFG, seed=9).reset()
    b = VecFormationEnv(num_envs=2, num_robots=5, cfg=CFG, seed=9).reset()
    torch.testing.assert_close(a, b)


@pytest.mark.parametrize("large_path", ["kdtree", "blocks"])   # CPU default, CUDA default
def test_large_k_step_path_matches_dense(large_path):
    actions = torch.rand(2, 40, 5, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    dense = VecFormationEnv(num_envs=2, num_robots=40, cfg=CFG, seed=5, dtype=torch.float64)
    assert dense.step_path == "dense"    # 'auto' at this size
    dense.reset()
    # blocks of 200 distances: a few robots' rows at a time
    large = VecFormationEnv(num_envs=2, num_robots=40, cfg=CFG, seed=5, dtype=torch.float64,
                            step_path=large_path, block_entries=200)
    torch.testing.assert_close(large.reset(), dense.obs)
    a, b = dense.step(actions), large.step(actions)
    for x, y in zip(a[:3], b[:3]):
        torch.testing.assert_close(x, y)
    torch.testing.assert_close(a[3]["completion"], b[3]["completion"])
    torch.testing.assert_close(a[3]["collisions"], b[3]["collisions"])


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_every_step_path_rewards_and_observes_as_the_world_functions_do_bit_for_bit(dtype):
    """K = 40 (above the 25 points where torch.cdist's default switches to its matrix-product form): each path's
    reward, observation and counts are exactly formation_reward's, observe's and team_terms' of the same state
    (array_backend.pairwise_distances everywhere), and the kdtree path's exactly numpy's."""
    from lgpf_sim.world.team_terms import team_terms
    actions = torch.rand(2, 40, 5, generator=torch.Generator().manual_seed(3), dtype=dtype)
    for path in ("dense", "blocks", "kdtree"):
        env = VecFormationEnv(num_envs=2, num_robots=40, cfg=CFG, seed=6, dtype=dtype, step_path=path,
                              block_entries=300)
        env.reset()
        for _ in range(3):
            obs, reward, _, info = env.step(actions)
            pos, goals = env.positions, env.goals
            if path == "kdtree":     # the spatial index runs on numpy
                p, g = pos.numpy(), goals.numpy()
                terms = team_terms(p, g, CFG.radius, method="kdtree")
                assert np.array_equal(obs.numpy(), observe(p, env.velocities.numpy(), g, 5, method="kdtree"))
                assert np.array_equal(info["collisions"].numpy(), terms.colliding)
                continue
            assert torch.equal(reward, formation_reward(pos, goals, CFG.radius, CFG.alpha))
            assert torch.equal(obs, observe(pos, env.velocities, goals, 5))
            assert torch.equal(info["collisions"], team_terms(pos, goals, CFG.radius).colliding)


def test_goal_samplers_shapes_mixtures_and_errors():
    rng = np.random.default_rng(0)
    line = np.stack([np.linspace(-2, 2, 6), np.zeros(6)], axis=1)
    shapes = ShapeGoalSampler([line, line[:4]])
    out = shapes(5, 6, rng)
    assert out.shape == (5, 6, 2) and all(np.array_equal(o, line) for o in out)
    with pytest.raises(ValueError, match="no shape has 7 goals"):
        shapes(1, 7, rng)
    mixed = MixedGoalSampler([shapes, RandomGoalSampler(CFG)], weights=[1.0, 0.0])
    assert all(np.array_equal(o, line) for o in mixed(4, 6, rng))
    with pytest.raises(ValueError, match="weight"):
        MixedGoalSampler([shapes], weights=[-1.0])
    env = VecFormationEnv(num_envs=3, num_robots=6, cfg=CFG, goal_sampler=shapes)   # shapes keep orientation
    env.reset()
    for b in range(3):
        np.testing.assert_allclose(env.goals[b].numpy(), line, atol=1e-6)


def test_impossible_spacing_fails_at_construction_with_sampling_error():
    with pytest.raises(ValueError, match="larger arena"):
        VecFormationEnv(num_envs=1, num_robots=200, cfg=WorldConfig())


def test_env_step_is_permutation_equivariant():
    rng = np.random.default_rng(6)
    pos = rng.uniform(-1, 1, (2, 8, 2))
    goals = rng.uniform(-1, 1, (2, 8, 2))
    actions = torch.rand(2, 8, 5, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    robot_perm, goal_perm = rng.permutation(8), rng.permutation(8)
    env = VecFormationEnv(num_envs=2, num_robots=8, cfg=CFG, dtype=torch.float64)
    env.set_state(pos, goals)
    obs, reward, _, info = env.step(actions)
    env.set_state(pos[:, robot_perm], goals[:, goal_perm])
    obs_p, reward_p, _, info_p = env.step(actions[:, robot_perm])
    torch.testing.assert_close(obs_p, obs[:, robot_perm])
    torch.testing.assert_close(reward_p, reward)
    torch.testing.assert_close(info_p["completion"], info["completion"])
    torch.testing.assert_close(info_p["collisions"], info["collisions"])


def test_the_env_computes_the_observation_its_world_names():
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.sensed_observation import observe_sensed, sensed_obs_dim
    cfg = WorldConfig(observation="sensed", sensing_radius=1.0)
    env = VecFormationEnv(num_envs=3, num_robots=6, cfg=cfg, seed=2)
    obs = env.reset()
    assert env.obs_dim == sensed_obs_dim(5) and obs.shape == (3, 6, env.obs_dim)
    next_obs, _, _, info = env.step(torch.full((3, 6, 5), 0.2))
    expected = observe_sensed(info["positions"], env.velocities, env.goals, 5, radius=cfg.radius,
                              half_width=cfg.half_width, sensing_radius=1.0)
    torch.testing.assert_close(next_obs, expected)
    torch.testing.assert_close(info["positions"], env.positions)


def test_info_keeps_the_terminal_positions_across_the_auto_reset():
    from lgpf_sim.world.config import WorldConfig
    env = VecFormationEnv(num_envs=2, num_robots=4, cfg=WorldConfig(episode_steps=3), seed=0)
    env.reset()
    for _ in range(3):
        next_obs, _, done, info = env.step(torch.full((2, 4, 5), 0.2))
    assert done.all()
    torch.testing.assert_close(info["positions"], next_obs[..., 2:4])      # paper obs: own position
    assert not torch.equal(info["positions"], env.positions)                # env.positions: new episode


def test_world_config_refuses_an_unknown_observation():
    from lgpf_sim.world.config import WorldConfig
    with pytest.raises(ValueError, match="observation must be one of paper, sensed"):
        WorldConfig(observation="lidar")
    with pytest.raises(ValueError, match="sensing_radius"):
        WorldConfig(sensing_radius=0)


@pytest.mark.parametrize("observation", ["sensed_memory", "sensed_claims"])
def test_a_remembering_env_carries_each_worlds_memory_and_a_reset_forgets_it(observation):
    """The batched torch observation (memory, and claims for sensed_claims) is each world's numpy one."""
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.observation import WorldObserver, observe_world
    cfg = WorldConfig(observation=observation, sensing_radius=1.0)
    env = VecFormationEnv(num_envs=2, num_robots=6, cfg=cfg, seed=3)
    observers = [WorldObserver(cfg) for _ in range(2)]

    def expected(e):
        return observers[e].observe(env.positions[e].numpy(), env.velocities[e].numpy(), env.goals[e].numpy())

    env.reset()
    env.set_state(env.goals.clone() + 0.05, env.goals.clone())     # every robot starts beside its goal
    right = torch.tensor([0.0, 1.0, 0.0, 0.0, 0.0]).expand(2, 6, 5)   # all drive off their goals, out of view
    differs = 0
    for step in range(20):
        if step == 10:
            obs = env.reset(torch.tensor([1]))
            observers[1].reset()
            torch.testing.assert_close(obs[1], torch.from_numpy(expected(1)))
        obs, _, done, _ = env.step(right)
        assert not done.any()
        for e in range(2):
            torch.testing.assert_close(obs[e], torch.from_numpy(expected(e)))
        differs += int(not torch.equal(obs, observe_world(env.positions, env.velocities, env.goals, cfg)))
    assert differs >= 2    # the memory was at work, not only what the robots see now
