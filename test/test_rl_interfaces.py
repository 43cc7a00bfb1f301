"""The standard RL interfaces of the formation world (lgpf_sim.world.pettingzoo_env, lgpf_sim.world.gymnasium_env):
PettingZoo's and Gymnasium's own API checks, seeds, equality with VecFormationEnv, TorchRL's wrapper."""
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from pettingzoo.test import parallel_api_test, parallel_seed_test

from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.gymnasium_env import ENV_ID, FormationEnv, FormationVectorEnv
from lgpf_sim.world.pettingzoo_env import FormationParallelEnv
from lgpf_sim.world.vec_env import ShapeGoalSampler, VecFormationEnv

K = 4
SHORT = WorldConfig(episode_steps=12)   # episodes short enough to cross several boundaries


def random_actions(rng, *shape):
    return rng.uniform(0.0, 1.0, (*shape, 5)).astype(np.float32)


# ---------------------------------------------------------------- PettingZoo

def test_parallel_api_test_passes():
    env = FormationParallelEnv(K, SHORT, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # parallel_api_test reports API slips as warnings
        parallel_api_test(env, num_cycles=100)


def test_parallel_seed_test_passes():
    parallel_seed_test(lambda: FormationParallelEnv(K, SHORT), num_cycles=30)


def test_parallel_env_equals_vec_env_for_the_same_seed():
    env = FormationParallelEnv(K, SHORT)
    world = VecFormationEnv(1, K, SHORT, seed=11)
    obs, infos = env.reset(seed=11)
    assert env.agents == [f"robot_{i}" for i in range(K)]
    np.testing.assert_array_equal(np.stack([obs[a] for a in env.agents]), world.reset()[0].numpy())
    rng = np.random.default_rng(0)
    for t in range(1, SHORT.episode_steps + 1):
        acts = random_actions(rng, K)
        obs, rew, term, trunc, info = env.step({a: acts[i] for i, a in enumerate(env.agents)})
        next_obs, reward, done, vinfo = world.step(torch.from_numpy(acts)[None])
        np.testing.assert_array_equal(np.stack([obs[a] for a in obs]), next_obs[0].numpy())
        assert set(rew.values()) == {float(reward[0])}, "every robot gets the shared team reward"
        assert not any(term.values())
        assert set(trunc.values()) == {t == SHORT.episode_steps}
        assert info["robot_0"] == {"completion": float(vinfo["completion"][0]),
                                   "collisions": int(vinfo["collisions"][0])}
    assert env.agents == [], "truncated at the episode length"
    np.testing.assert_array_equal(env.state()[: 2 * K], next_obs[0, :, 2:4].numpy().reshape(-1))
    with pytest.raises(RuntimeError, match="reset"):
        env.step({a: acts[i] for i, a in enumerate(env.possible_agents)})
    # the next episode continues the same world's stream, as VecFormationEnv's auto-reset
    obs, _ = env.reset()
    assert obs["robot_0"].shape == (4 + 4 * SHORT.k_nearest,)


def test_parallel_env_seeds_reproduce_and_differ():
    a, b = FormationParallelEnv(K), FormationParallelEnv(K)
    first = a.reset(seed=3)[0]
    assert data_equivalence(first, b.reset(seed=3)[0], exact=True)
    assert not data_equivalence(first, b.reset(seed=4)[0])
    assert data_equivalence(first, a.reset(seed=3)[0], exact=True), "a seeded reset starts over"


def test_parallel_env_rejects_bad_input():
    env = FormationParallelEnv(K)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing"):
        env.step({"robot_0": np.zeros(5)})
    with pytest.raises(ValueError, match="finite"):
        env.step({a: np.full(5, np.nan) for a in env.agents})
    with pytest.raises(ValueError, match="int >= 0"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="seed must be an int"):
        env.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="render_mode"):
        FormationParallelEnv(K, render_mode="human")


def test_parallel_env_render_shows_the_last_frame_of_the_episode():
    env = FormationParallelEnv(K, SHORT, render_mode="rgb_array")
    env.reset(seed=1)
    first = env.render()
    assert first.ndim == 3 and first.shape[2] == 3 and first.dtype == np.uint8
    for _ in range(SHORT.episode_steps):
        env.step({a: np.full(5, 0.0, np.float32) + np.eye(5, dtype=np.float32)[1] for a in env.agents})
    assert not np.array_equal(env.render(), first), "the robots moved right; the frame shows it"


def test_parallel_env_with_shapes_keeps_the_shape():
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    env = FormationParallelEnv(K, goal_sampler=ShapeGoalSampler([square]))
    env.reset(seed=5)
    np.testing.assert_allclose(env.state()[4 * K:].reshape(K, 2), square)


# ---------------------------------------------------------------- Gymnasium

def test_gymnasium_check_env_passes_on_the_single_team_env():
    with warnings.catch_warnings():
        # the observation Box is unbounded on purpose: the arena has no walls (MPE)
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(gym.make(ENV_ID, num_robots=K, render_mode="rgb_array").unwrapped)
        warnings.filterwarnings("ignore", message=".*not having a spec.*")   # made without gym.make
        check_env(FormationEnv(K, SHORT))


def test_gym_make_and_make_vec_find_the_registered_env():
    env = gym.make(ENV_ID, num_robots=K)
    assert env.unwrapped.observation_space.shape == (K, 4 + 4 * 5)
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", num_robots=K)
    assert isinstance(vec, FormationVectorEnv) and vec.num_envs == 3


def test_single_team_env_equals_vec_env_and_truncates():
    env = FormationEnv(K, SHORT)
    world = VecFormationEnv(1, K, SHORT, seed=2)
    obs, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs, world.reset()[0].numpy())
    rng = np.random.default_rng(1)
    for t in range(1, SHORT.episode_steps + 1):
        acts = random_actions(rng, K)
        obs, reward, terminated, truncated, info = env.step(acts)
        next_obs, vreward, _, _ = world.step(torch.from_numpy(acts)[None])
        np.testing.assert_array_equal(obs, next_obs[0].numpy())
        assert reward == float(vreward[0]) and not terminated and truncated == (t == SHORT.episode_steps)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(acts)


def test_vector_env_api_and_equality_with_vec_env():
    batch = 3
    env = FormationVectorEnv(batch, K, SHORT)
    world = VecFormationEnv(batch, K, SHORT, seed=9)
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert env.single_observation_space.shape == (K, 24) and env.observation_space.shape == (batch, K, 24)
    assert env.single_action_space.shape == (K, 5) and env.action_space.shape == (batch, K, 5)
    obs, info = env.reset(seed=9)
    assert obs in env.observation_space and info == {}
    np.testing.assert_array_equal(obs, world.reset().numpy())
    env.action_space.seed(0)
    for t in range(1, 2 * SHORT.episode_steps + 1):
        acts = env.action_space.sample()
        assert acts in env.action_space
        obs, reward, terminated, truncated, info = env.step(acts)
        next_obs, vreward, done, vinfo = world.step(torch.from_numpy(acts))
        assert obs in env.observation_space
        assert reward.shape == (batch,) and terminated.dtype == bool and truncated.dtype == bool
        np.testing.assert_array_equal(obs, world.obs.numpy())   # same-step auto-reset
        np.testing.assert_array_equal(reward, vreward.numpy())
        assert not terminated.any()
        np.testing.assert_array_equal(truncated, done.numpy())
        np.testing.assert_array_equal(info["completion"], vinfo["completion"].numpy())
        ended = t % SHORT.episode_steps == 0
        assert truncated.all() == ended and ("final_obs" in info) == ended
        if ended:
            assert info["_final_obs"].all()
            for i in range(batch):
                np.testing.assert_array_equal(info["final_obs"][i], next_obs[i].numpy())
            assert not np.array_equal(info["final_obs"][0], obs[0]), "the new episode's observation"


def test_vector_env_info_follows_gymnasiums_sync_vector_env():
    """The same final_obs / final_info layout (keys, masks, types) as Gymnasium's own SyncVectorEnv in
    same-step auto-reset over the single-team env. (Ours also keeps this step's completion and
    collisions at the top level for the teams just reset; SyncVectorEnv holds only the reset's info
    there.)"""
    ours = FormationVectorEnv(2, K, SHORT)
    theirs = SyncVectorEnv([lambda: FormationEnv(K, SHORT)] * 2, autoreset_mode=AutoresetMode.SAME_STEP)
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    ours.reset(seed=0)
    theirs.reset(seed=0)
    acts = np.zeros((2, K, 5), np.float32)
    for _ in range(SHORT.episode_steps):
        step_ours, step_theirs = ours.step(acts), theirs.step(acts)
    for a, b in zip(step_ours, step_theirs):
        assert type(a) is type(b)
    info_ours, info_theirs = step_ours[4], step_theirs[4]
    assert set(info_theirs) == {"final_obs", "_final_obs", "final_info", "_final_info"}
    assert set(info_theirs) <= set(info_ours)
    np.testing.assert_array_equal(info_ours["_final_obs"], info_theirs["_final_obs"])
    assert sorted(info_ours["final_info"]) == sorted(info_theirs["final_info"])
    assert info_ours["final_obs"].dtype == info_theirs["final_obs"].dtype == object
    for key in ("completion", "collisions"):
        assert info_ours["final_info"][key].dtype == info_theirs["final_info"][key].dtype


def test_vector_env_seeds_reproduce():
    a, b = FormationVectorEnv(2, K), FormationVectorEnv(2, K)
    np.testing.assert_array_equal(a.reset(seed=5)[0], b.reset(seed=5)[0])
    acts = np.full((2, K, 5), 0.3, np.float32)
    np.testing.assert_array_equal(a.step(acts)[0], b.step(acts)[0])
    assert not np.array_equal(a.reset(seed=6)[0], b.reset(seed=5)[0])


def test_vector_env_rejects_bad_input():
    env = FormationVectorEnv(2, K)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, K, 5)))
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"reset_mask": np.ones(2, bool)})
    with pytest.raises(ValueError, match="seed must be an int"):
        env.reset(seed=[0, 1])
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((K, 5)))   # one team's actions for a batch of two
    with pytest.raises(ValueError, match="num_envs"):
        FormationVectorEnv(0, K)


def test_vector_env_clips_actions_to_the_space():
    a, b = FormationVectorEnv(1, K), FormationVectorEnv(1, K)
    a.reset(seed=1)
    b.reset(seed=1)
    wild = np.full((1, K, 5), 7.0, np.float32)
    wild[..., 2] = -3.0
    np.testing.assert_array_equal(a.step(wild)[0], b.step(np.clip(wild, 0, 1))[0])


def test_vector_env_renders_every_team():
    env = FormationVectorEnv(2, K, render_mode="rgb_array")
    env.reset(seed=0)
    frames = env.render()
    assert len(frames) == 2 and all(f.ndim == 3 for f in frames)


# ---------------------------------------------------------------- TorchRL

def test_torchrl_gym_wrapper_runs_the_vector_env_across_an_episode_end():
    pytest.importorskip("torchrl", reason="torchrl comes with requirements-rl.txt")
    from torchrl.envs.libs.gym import GymWrapper
    env = GymWrapper(FormationVectorEnv(2, K, SHORT))
    assert tuple(env.batch_size) == (2,)
    env.set_seed(3)
    td = env.rollout(SHORT.episode_steps + 3, break_when_any_done=False)
    truncated = td["next", "truncated"][..., 0]
    assert truncated[:, SHORT.episode_steps - 1].all() and truncated.sum() == 2
    last = SHORT.episode_steps - 1
    # TorchRL keeps the episode's true last observation under "next" and starts the next one after
    assert not torch.equal(td["next", "observation"][:, last], td["observation"][:, last + 1])
    assert torch.isfinite(td["next", "reward"]).all() and (td["next", "reward"] <= 0).all()


def test_torchrl_pettingzoo_wrapper_groups_the_robots():
    pytest.importorskip("torchrl", reason="torchrl comes with requirements-rl.txt")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*tested using version.*")   # TorchRL's pettingzoo note
        env = PettingZooWrapper(FormationParallelEnv(K, SHORT), use_mask=False)
    assert env.group_map == {"robot": [f"robot_{i}" for i in range(K)]}, "one group: the shared policy's"
    td = env.rollout(SHORT.episode_steps, break_when_any_done=False)
    assert td["robot", "observation"].shape == (SHORT.episode_steps, K, 24)
    assert td["next", "robot", "reward"].shape == (SHORT.episode_steps, K, 1)
    reward = td["next", "robot", "reward"][..., 0]
    assert torch.equal(reward, reward[:, :1].expand_as(reward)), "the shared team reward"
    assert td["next", "done"][-1].all() and not td["next", "done"][:-1].any()


# ---------------------------------------------------------------- the README's training example

def test_the_sb3_example_trains_a_shared_policy_briefly(capsys):
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 comes with requirements-rl.txt")
    pytest.importorskip("supersuit", reason="supersuit comes with requirements-rl.txt")
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "examples" / "train_sb3_ppo.py"
    spec = importlib.util.spec_from_file_location("train_sb3_ppo", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    before, after = example.main(["--robots", "3", "--steps", "512", "--copies", "1", "--episodes", "2"])
    out = capsys.readouterr().out
    assert "768 PPO timesteps" in out   # one rollout: 256 steps x 3 robots
    assert all(np.isfinite(before + after)) and before[0] < 0 and after[0] < 0
    assert before != after, "one PPO update changed the shared policy's actions"


def test_the_adapters_carry_the_observation_their_world_names():
    from lgpf_sim.world.config import WorldConfig
    from lgpf_sim.world.gymnasium_env import FormationVectorEnv
    from lgpf_sim.world.pettingzoo_env import FormationParallelEnv
    from lgpf_sim.world.sensed_observation import sensed_obs_dim
    cfg = WorldConfig(observation="sensed")
    env = FormationParallelEnv(num_robots=4, cfg=cfg)
    obs, _ = env.reset(seed=1)
    assert obs["robot_0"].shape == env.observation_space("robot_0").shape == (sensed_obs_dim(5),)
    venv = FormationVectorEnv(num_envs=2, num_robots=4, cfg=cfg)
    vobs, _ = venv.reset(seed=1)
    assert vobs.shape == venv.observation_space.shape == (2, 4, sensed_obs_dim(5))
