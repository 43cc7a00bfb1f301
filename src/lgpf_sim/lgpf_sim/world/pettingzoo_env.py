"""The formation world as a PettingZoo ParallelEnv: one agent per robot, for BenchMARL, RLlib,
SuperSuit + Stable-Baselines3 and other multi-agent RL users.

It only adapts ``lgpf_sim.world.vec_env.VecFormationEnv`` (one team, B = 1): agents ``robot_0`` ..
``robot_{K-1}``; each observes the paper's local observation (``lgpf_sim.observation``, D = 4 + 4k,
a Box of float32) and acts with MPE's five values in [0, 1] (idle, right, left, up, down; clipped to
the space); every agent gets the shared team reward r = r_p + alpha r_c (paper eq. 7-9), as in
MPE's cooperative simple_spread. No agent terminates; all are truncated after
``cfg.episode_steps`` steps, and ``agents`` is then empty until ``reset()``. Infos hold the team's
``completion`` (fraction of goals covered) and ``collisions`` (pairs closer than 2R) this step.
``state()`` is the global state: positions, velocities and goals of the team, flattened.

Seeds: ``reset(seed=s)`` rebuilds the world as ``VecFormationEnv(1, K, cfg, seed=s)`` (so the
observations equal it for the same actions); ``reset()`` continues its random stream (seeded from
OS entropy at construction). Reset options are accepted and not used.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .array_backend import to_numpy
from .config import WorldConfig
from .gymnasium_env import RENDER_FPS, TeamView, WorldFactory, robot_action_space, robot_observation_space
from .vec_env import GoalSampler


class FormationParallelEnv(ParallelEnv):
    """K robots forming a goal set, one PettingZoo agent each (see the module docstring)."""

    metadata = {"name": "lgpf_formation_v0", "render_modes": ["rgb_array"], "render_fps": RENDER_FPS,
                "is_parallelizable": True}

    def __init__(self, num_robots: int = 10, cfg: WorldConfig | None = None,
                 goal_sampler: GoalSampler | None = None, pool_size: int | None = None,
                 symmetries: bool = True, render_mode: str | None = None):
        self._worlds = WorldFactory.one_team(num_robots, cfg, goal_sampler, pool_size, symmetries, render_mode)
        self.cfg = self._worlds.cfg
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(num_robots)]
        self.agents: list[str] = []
        # one space object per kind, returned for every agent (PettingZoo wants the same object)
        self._observation_space = robot_observation_space(self.cfg)
        self._action_space = robot_action_space()
        self.observation_spaces = dict.fromkeys(self.possible_agents, self._observation_space)
        self.action_spaces = dict.fromkeys(self.possible_agents, self._action_space)
        self.state_space = spaces.Box(-np.inf, np.inf, (6 * num_robots,), np.float32)
        self._view = TeamView()

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    @property
    def world(self):
        """The wrapped VecFormationEnv (B = 1)."""
        return self._worlds.world

    def _per_agent(self, rows: np.ndarray) -> dict:
        return {a: rows[i] for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs = to_numpy(self._worlds.reset(seed)[0]).copy()
        self.agents = self.possible_agents[:]
        self._view.after_reset(self.world)
        return self._per_agent(obs), {a: {} for a in self.agents}

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("the episode has ended (or never began): call reset() first")
        missing = [a for a in self.agents if a not in actions]
        unknown = [a for a in actions if a not in self.possible_agents]
        if missing or unknown:
            raise ValueError(f"step needs one action per agent: missing {missing}, unknown {unknown}")
        batch = np.stack([np.asarray(actions[a], dtype=np.float32).reshape(5) for a in self.possible_agents])
        next_obs, reward, done, info = self._worlds.step(batch)
        self._view.after_step(next_obs)
        obs = to_numpy(next_obs[0]).copy()
        team_reward = float(reward[0])
        truncated = bool(done[0])
        team_info = {"completion": float(info["completion"][0]), "collisions": int(info["collisions"][0])}
        agents = self.agents
        result = (self._per_agent(obs), dict.fromkeys(agents, team_reward), dict.fromkeys(agents, False),
                  dict.fromkeys(agents, truncated), {a: dict(team_info) for a in agents})
        if truncated:
            self.agents = []
        return result

    def state(self) -> np.ndarray:
        """Global state [6K]: positions [K, 2], velocities [K, 2] and goals [K, 2] of the team after
        the last step, flattened."""
        view = self._view
        if view.goals is None:
            raise RuntimeError("no state before reset()")
        return np.concatenate([view.positions.reshape(-1), view.velocities.reshape(-1),
                               view.goals.reshape(-1)]).astype(np.float32)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._view.frame(self.cfg)

    def close(self):
        pass
