"""The formation world behind Gymnasium's APIs: a vector env over VecFormationEnv's batch and a
single-team Env, for Stable-Baselines-style, TorchRL or RLlib users.

Both only adapt ``lgpf_sim.world.vec_env.VecFormationEnv`` (dynamics, the paper's observation and shared
reward, fixed-length episodes): numpy in, numpy out.

- ``FormationVectorEnv`` (``gymnasium.vector.VectorEnv``): B teams; one sub-environment is a team
  of K robots, its observation the K robots' observations [K, D] and its action their five action
  values [K, 5] in [0, 1] (idle, right, left, up, down, as MPE). Reward: the team reward
  r = r_p + alpha r_c. Episodes never terminate; they are truncated after ``cfg.episode_steps``
  and reset in the same step (``AutoresetMode.SAME_STEP``): ``step`` returns the new episode's
  observation and the last one in ``info["final_obs"]`` (with ``info["final_info"]``), masks under
  ``info["_final_obs"]``, as Gymnasium's own vector envs. ``info["completion"]`` and
  ``info["collisions"]`` are every team's values of this step (of the ended episode's last step,
  too, for a team that was just reset). TorchRL: ``GymWrapper(FormationVectorEnv(...))``.
- ``FormationEnv`` (``gymnasium.Env``): the same for one team (B = 1); ``step`` after the end of
  an episode needs a ``reset()``.

Seeds: ``reset(seed=s)`` rebuilds the world with ``VecFormationEnv(..., seed=s)``, so the
observations equal those of ``VecFormationEnv`` built with the same seed and fed the same actions.
``reset()`` without a seed continues the world's random stream (seeded from OS entropy at
construction). Actions outside [0, 1] are clipped to the action space; reset options are not used
(the vector env refuses any).
"""
from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .array_backend import to_numpy
from .config import WorldConfig
from .observation import world_obs_dim
from .vec_env import GoalSampler, VecFormationEnv

RENDER_FPS = 10   # 1 / dt of the default world: frames at the simulated speed


def robot_observation_space(cfg: WorldConfig) -> spaces.Box:
    """One robot's observation (lgpf_sim.observation): unbounded, as the arena has no walls."""
    return spaces.Box(-np.inf, np.inf, (world_obs_dim(cfg),), np.float32)


def robot_action_space() -> spaces.Box:
    """One robot's action: MPE's five values in [0, 1] (idle, right, left, up, down)."""
    return spaces.Box(0.0, 1.0, (5,), np.float32)


def fresh_seed() -> int:
    """A seed from OS entropy: the world that reset() without a seed continues."""
    return int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(2))


class WorldFactory:
    """Builds the VecFormationEnv an adapter wraps, again for every seeded reset."""

    def __init__(self, num_envs: int, num_robots: int, cfg: WorldConfig | None,
                 goal_sampler: GoalSampler | None, device, pool_size: int | None, symmetries: bool):
        self.cfg = cfg or WorldConfig()
        self.num_envs, self.num_robots = num_envs, num_robots
        self.build = functools.partial(VecFormationEnv, num_envs, num_robots, self.cfg,
                                       goal_sampler=goal_sampler, device=device, pool_size=pool_size,
                                       symmetries=symmetries)
        # built now, so bad sizes or samplers fail at construction; an unseeded first reset uses it
        self.world = self.build(seed=fresh_seed())

    @classmethod
    def one_team(cls, num_robots: int, cfg: WorldConfig | None, goal_sampler: GoalSampler | None,
                 pool_size: int | None, symmetries: bool, render_mode: str | None) -> "WorldFactory":
        """The factory of a one-team adapter (Gymnasium's Env, PettingZoo's ParallelEnv), on the CPU."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        return cls(1, num_robots, cfg, goal_sampler, "cpu", pool_size, symmetries)

    @staticmethod
    def check_seed(seed):
        if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
            raise ValueError(f"seed must be an int >= 0 or None (one seed for the whole batch), got {seed!r}")

    def reset(self, seed: int | None) -> torch.Tensor:
        self.check_seed(seed)
        if seed is not None:
            self.world = self.build(seed=int(seed))
        return self.world.reset()

    def step(self, actions) -> tuple:
        actions = np.asarray(actions, dtype=np.float32)
        shape = (self.num_envs, self.num_robots, 5)
        if actions.shape != shape and not (self.num_envs == 1 and actions.shape == shape[1:]):
            raise ValueError(f"actions must have shape {shape[1:] if self.num_envs == 1 else shape}, "
                             f"got {actions.shape}")
        if not np.isfinite(actions).all():
            raise ValueError("actions must be finite numbers (got NaN or inf)")
        actions = np.clip(actions, 0.0, 1.0)
        batch = torch.as_tensor(actions.reshape(shape), dtype=self.world.dtype, device=self.world.device)
        return self.world.step(batch)


def render_team(goals: np.ndarray, positions: np.ndarray, t: int, cfg: WorldConfig) -> np.ndarray:
    """An RGB frame [H, W, 3] of one team: goals hollow green, robots blue (red while colliding)."""
    from lgpf_sim.world.recording import draw_frame   # lgpf-up's frame, so the pictures match
    return np.asarray(draw_frame(goals, positions, f"t = {t}", cfg.half_width, cfg.radius))


class TeamView:
    """One team's state after the last step, kept across the world's auto-reset (positions and
    velocities from the observation, goals from the episode's start), so that the last frame and
    state of an episode are that episode's."""

    def __init__(self):
        self.goals = self.positions = self.velocities = None
        self.t = 0

    def after_reset(self, world: VecFormationEnv):
        self.goals, self.t = to_numpy(world.goals[0]).copy(), 0
        self.positions, self.velocities = to_numpy(world.positions[0]).copy(), to_numpy(world.velocities[0]).copy()

    def after_step(self, next_obs: torch.Tensor):
        rows = to_numpy(next_obs[0])   # observation layout: [v (2), p (2), ...]
        self.velocities, self.positions = rows[:, 0:2].copy(), rows[:, 2:4].copy()
        self.t += 1

    def frame(self, cfg: WorldConfig) -> np.ndarray:
        if self.goals is None:
            raise RuntimeError("nothing to render before reset()")
        return render_team(self.goals, self.positions, self.t, cfg)


class FormationVectorEnv(VectorEnv):
    """B formation teams of K robots as one Gymnasium vector env (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"],
                "render_fps": RENDER_FPS}

    def __init__(self, num_envs: int, num_robots: int = 10, cfg: WorldConfig | None = None,
                 goal_sampler: GoalSampler | None = None, device: str | torch.device = "cpu",
                 pool_size: int | None = None, symmetries: bool = True, render_mode: str | None = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._worlds = WorldFactory(num_envs, num_robots, cfg, goal_sampler, device, pool_size, symmetries)
        self.cfg = self._worlds.cfg
        self.num_envs, self.num_robots = num_envs, num_robots
        self.render_mode = render_mode
        self.autoreset_mode = AutoresetMode.SAME_STEP   # TorchRL reads the attribute
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (num_robots, world_obs_dim(self.cfg)),
                                                   np.float32)
        self.single_action_space = spaces.Box(0.0, 1.0, (num_robots, 5), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    @property
    def world(self) -> VecFormationEnv:
        """The wrapped VecFormationEnv (torch tensors of the current state)."""
        return self._worlds.world

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if options:
            raise ValueError(f"FormationVectorEnv.reset takes no options, got {sorted(options)}")
        self._worlds.check_seed(seed)
        super().reset(seed=seed)
        return to_numpy(self._worlds.reset(seed)).copy(), {}

    def step(self, actions):
        next_obs, reward, done, info = self._worlds.step(actions)
        truncated = to_numpy(done).astype(bool)
        infos = {"completion": to_numpy(info["completion"]).astype(np.float64),
                 "_completion": np.ones(self.num_envs, dtype=bool),
                 "collisions": to_numpy(info["collisions"]).astype(np.int64),
                 "_collisions": np.ones(self.num_envs, dtype=bool)}
        if truncated.any():
            final_obs = to_numpy(next_obs)
            for i in np.flatnonzero(truncated):
                self._add_info(infos, {"final_obs": final_obs[i].copy(),
                                       "final_info": {"completion": float(infos["completion"][i]),
                                                      "collisions": int(infos["collisions"][i])}}, int(i))
        return (to_numpy(self.world.obs).copy(), to_numpy(reward).astype(np.float64),
                np.zeros(self.num_envs, dtype=bool), truncated, infos)

    def render(self):
        """Frames of every team, a tuple of RGB arrays (as Gymnasium's vector envs)."""
        if self.render_mode != "rgb_array":
            return None
        world = self.world
        return tuple(render_team(to_numpy(world.goals[i]), to_numpy(world.positions[i]), int(world.t[i]), self.cfg)
                     for i in range(self.num_envs))


class FormationEnv(gym.Env):
    """One formation team of K robots as a Gymnasium Env (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, num_robots: int = 10, cfg: WorldConfig | None = None,
                 goal_sampler: GoalSampler | None = None, pool_size: int | None = None,
                 symmetries: bool = True, render_mode: str | None = None):
        self._worlds = WorldFactory.one_team(num_robots, cfg, goal_sampler, pool_size, symmetries, render_mode)
        self.cfg = self._worlds.cfg
        self.num_robots = num_robots
        self.render_mode = render_mode
        self.observation_space = spaces.Box(-np.inf, np.inf, (num_robots, world_obs_dim(self.cfg)),
                                            np.float32)
        self.action_space = spaces.Box(0.0, 1.0, (num_robots, 5), np.float32)
        self._ended = True
        self._view = TeamView()

    @property
    def world(self) -> VecFormationEnv:
        return self._worlds.world

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._worlds.check_seed(seed)
        super().reset(seed=seed)
        obs = to_numpy(self._worlds.reset(seed))[0].copy()
        self._ended = False
        self._view.after_reset(self.world)
        return obs, {}

    def step(self, action):
        if self._ended:
            raise RuntimeError("the episode has ended (or never began): call reset() first")
        next_obs, reward, done, info = self._worlds.step(action)
        truncated = bool(done[0])
        self._ended = truncated
        self._view.after_step(next_obs)
        infos = {"completion": float(info["completion"][0]), "collisions": int(info["collisions"][0])}
        return to_numpy(next_obs)[0].copy(), float(reward[0]), False, truncated, infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._view.frame(self.cfg)


ENV_ID = "lgpf/Formation-v0"
"""``gymnasium.make(ENV_ID, num_robots=K)`` and ``gymnasium.make_vec(ENV_ID, num_envs=B,
vectorization_mode="vector_entry_point", num_robots=K)`` once this module is imported."""

if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=f"{__name__}:FormationEnv",
                 vector_entry_point=f"{__name__}:FormationVectorEnv")
