"""B parallel formation environments of K robots as batched torch tensors (CPU or CUDA).

The training env of the paper's MPE simple-spread setting: MPE dynamics, the shared reward
r = r_p + alpha r_c, the observation of ``lgpf_sim.world.observation``, fixed-length episodes with
per-environment auto-reset. New start and goal sets come from pools sampled up front (Poisson-disc
sampling is slow next to a step), drawn with a random symmetry of the square so pools go further
(goal sets only when their sampler is symmetric: shapes keep their orientation).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import torch

from .array_backend import DENSE_LIMIT, DENSE_MAX_K, SENSED_DENSE_MAX_K, distance_blocks, distances, search_method
from .config import WorldConfig
from .dynamics import actions_to_offset, mpe_step
from .observation import WorldObserver, observe_rows, world_obs_dim
from .observation_kinds import kind_of
from .reward import formation_reward_from_terms
from .sampling import poisson_disc
from .team_terms import RowTerms, team_terms, terms_of_distances

GoalSampler = Callable[[int, int, np.random.Generator], np.ndarray]


class RandomGoalSampler:
    """Random goal sets: K points Poisson-disc at cfg.goal_spacing (4.5 R), as the authors trained."""

    symmetric = True
    """Its distribution is invariant under the symmetries of the square, so the env may reuse draws."""

    def __init__(self, cfg: WorldConfig | None = None):
        self.cfg = cfg or WorldConfig()

    def __call__(self, num: int, num_goals: int, rng: np.random.Generator) -> np.ndarray:
        return np.stack([poisson_disc(num_goals, self.cfg.goal_spacing, self.cfg.half_width, rng)
                         for _ in range(num)]) if num else np.zeros((0, num_goals, 2))


class ShapeGoalSampler:
    """Goal sets drawn uniformly from a fixed list of shapes, each an array [K, 2] in world units."""

    symmetric = False   # a mirrored "R" is not an "R": the env places shapes as given

    def __init__(self, shapes: Sequence[np.ndarray]):
        self.shapes = [np.asarray(s, dtype=np.float64) for s in shapes]
        if not self.shapes:
            raise ValueError("ShapeGoalSampler needs at least one shape")
        for i, s in enumerate(self.shapes):
            if s.ndim != 2 or s.shape[1] != 2:
                raise ValueError(f"shape {i} must be an array [K, 2], got {s.shape}")

    def __call__(self, num: int, num_goals: int, rng: np.random.Generator) -> np.ndarray:
        fitting = [s for s in self.shapes if len(s) == num_goals]
        if not fitting:
            sizes = sorted({len(s) for s in self.shapes})
            raise ValueError(f"no shape has {num_goals} goals (the shapes have {sizes}); resample "
                             f"them to K with lgpf_pattern_synth.geometry.resample_to_k")
        choice = rng.integers(len(fitting), size=num)
        return np.stack([fitting[c] for c in choice]) if num else np.zeros((0, num_goals, 2))


class MixedGoalSampler:
    """Each goal set comes from one of several samplers, picked with the given weights."""

    def __init__(self, samplers: Sequence[GoalSampler], weights: Sequence[float] | None = None):
        if not samplers:
            raise ValueError("MixedGoalSampler needs at least one sampler")
        weights = np.ones(len(samplers)) if weights is None else np.asarray(weights, dtype=np.float64)
        if len(weights) != len(samplers) or (weights < 0).any() or weights.sum() <= 0:
            raise ValueError(f"need one non-negative weight per sampler with a positive sum, got {list(weights)}")
        self.samplers = list(samplers)
        self.weights = weights / weights.sum()
        self.symmetric = all(getattr(s, "symmetric", False) for s in self.samplers)

    def __call__(self, num: int, num_goals: int, rng: np.random.Generator) -> np.ndarray:
        which = rng.choice(len(self.samplers), size=num, p=self.weights)
        out = np.zeros((num, num_goals, 2))
        for i, sampler in enumerate(self.samplers):
            rows = np.flatnonzero(which == i)
            if len(rows):
                out[rows] = sampler(len(rows), num_goals, rng)
        return out


def _square_symmetries(dtype, device):
    """The 8 symmetries of the square as 2x2 matrices [8, 2, 2] (rotations and reflections)."""
    rot = [[[1, 0], [0, 1]], [[0, -1], [1, 0]], [[-1, 0], [0, -1]], [[0, 1], [-1, 0]]]
    mats = torch.tensor(rot, dtype=dtype, device=device)
    flip = torch.tensor([[-1, 0], [0, 1]], dtype=dtype, device=device)
    return torch.cat([mats, mats @ flip])


class VecFormationEnv:
    """B environments x K robots; ``step`` takes actions [B, K, 5] in [0, 1].

    reset() -> obs [B, K, D]; step(actions) -> (next_obs, reward [B], done [B], info) where
    next_obs is the observation before any auto-reset and ``self.obs`` the one after it.
    info: "completion" [B] (fraction of goals with a robot closer than R), "collisions" [B]
    (pairs closer than 2R this step), "positions" [B, K, 2] (before any auto-reset). Episodes last
    cfg.episode_steps steps.
    """

    def __init__(self, num_envs: int, num_robots: int, cfg: WorldConfig | None = None,
                 goal_sampler: GoalSampler | None = None, device: str | torch.device = "cpu",
                 seed: int = 0, pool_size: int | None = None, dtype: torch.dtype = torch.float32,
                 symmetries: bool = True, step_path: str = "auto", block_entries: int = DENSE_LIMIT):
        """step_path: how a step finds distances, 'dense' ([B, K, K] matrices), 'kdtree' (one KD-tree per
        env, CPU), 'blocks' (dense rows, block_entries distances at a time, without [B, K, K]), or 'auto'
        (array_backend.search_method: dense up to DENSE_MAX_K robots, SENSED_DENSE_MAX_K for the sensed
        observations, and num_envs K^2 <= DENSE_LIMIT; beyond that kdtree, and blocks on CUDA for the paper
        observation). Every path gives the same observations, rewards and counts."""
        if num_envs < 1 or num_robots < 1:
            raise ValueError(f"need num_envs >= 1 and num_robots >= 1, got {num_envs}, {num_robots}")
        self.cfg = cfg or WorldConfig()
        self.num_envs, self.num_robots = num_envs, num_robots
        self.device = torch.device(device)
        self.dtype = dtype
        self.goal_sampler = goal_sampler or RandomGoalSampler(self.cfg)
        self.rng = np.random.default_rng(seed)
        self.torch_rng = torch.Generator(device=self.device)
        self.torch_rng.manual_seed(int(self.rng.integers(2 ** 62)))
        self.pool_size = pool_size or max(64, 2 * num_envs)
        all_symmetries = _square_symmetries(dtype, self.device)
        self.start_symmetries = all_symmetries[: 8 if symmetries else 1]
        # goals only when the sampler says its distribution allows it (shapes keep their orientation)
        goal_symmetric = symmetries and getattr(self.goal_sampler, "symmetric", False)
        self.goal_symmetries = all_symmetries[: 8 if goal_symmetric else 1]
        self.refresh_pools()

        shape = (num_envs, num_robots, 2)
        self.positions = torch.zeros(shape, dtype=dtype, device=self.device)
        self.velocities = torch.zeros(shape, dtype=dtype, device=self.device)
        self.goals = torch.zeros(shape, dtype=dtype, device=self.device)
        self.t = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        # a host copy of t decides the auto-resets without a device -> host sync every step
        self._t_host = np.zeros(num_envs, dtype=np.int64)
        self.obs = None
        self.observer = WorldObserver(self.cfg)   # sensed_memory: each env's remembered held goals
        if step_path not in ("auto", "dense", "kdtree", "blocks"):
            raise ValueError(f"step_path must be auto, dense, kdtree or blocks, got {step_path!r}")
        sensed = kind_of(self.cfg.observation).sensed
        if sensed and step_path == "blocks":
            raise ValueError("the sensed observations have no blocks path: use step_path dense or kdtree (the "
                             "spatial index, on the CPU)")
        step_path = search_method(step_path, self.positions, self.goals,
                                  max_k=SENSED_DENSE_MAX_K if sensed else DENSE_MAX_K, blocks=not sensed)
        if step_path == "kdtree" and self.device.type != "cpu" and not sensed:
            raise ValueError("step_path kdtree runs on the CPU; on CUDA use blocks")
        self.step_path, self.block_entries = step_path, int(block_entries)

    @property
    def obs_dim(self) -> int:
        return world_obs_dim(self.cfg)

    def refresh_pools(self):
        """Sample new pools of start sets and goal sets (numpy, then moved to the device once)."""
        k, n = self.num_robots, self.pool_size
        starts = np.stack([poisson_disc(k, self.cfg.start_spacing, self.cfg.half_width, self.rng)
                           for _ in range(n)])
        goals = np.asarray(self.goal_sampler(n, k, self.rng), dtype=np.float64)
        if goals.shape != (n, k, 2):
            raise ValueError(f"goal sampler returned shape {goals.shape}, expected {(n, k, 2)}")
        self.start_pool = torch.as_tensor(starts, dtype=self.dtype, device=self.device)
        self.goal_pool = torch.as_tensor(goals, dtype=self.dtype, device=self.device)

    def _draw(self, pool, symmetries, count):
        index = torch.randint(len(pool), (count,), generator=self.torch_rng, device=self.device)
        sym = torch.randint(len(symmetries), (count,), generator=self.torch_rng, device=self.device)
        return pool[index] @ symmetries[sym].transpose(-1, -2)

    def reset(self, env_ids: torch.Tensor | None = None) -> torch.Tensor:
        """Reset all environments (or those in env_ids); returns the current observation [B, K, D]."""
        if env_ids is None:
            env_ids = torch.arange(self.num_envs, device=self.device)
        env_ids = torch.as_tensor(env_ids, device=self.device).reshape(-1)
        if env_ids.dtype == torch.bool:
            env_ids = env_ids.nonzero().reshape(-1)
        count = len(env_ids)
        self._t_host[env_ids.cpu().numpy()] = 0
        if count:
            self.positions[env_ids] = self._draw(self.start_pool, self.start_symmetries, count)
            self.velocities[env_ids] = 0.0
            self.goals[env_ids] = self._draw(self.goal_pool, self.goal_symmetries, count)
            self.t[env_ids] = 0
        if self.obs is None or count == self.num_envs:
            self.observer.reset()
            self.obs = self.observe()
        elif count:
            self.observer.reset(env_ids)
            self.obs[env_ids] = self.observer.observe(self.positions[env_ids], self.velocities[env_ids],
                                                      self.goals[env_ids], env_ids=env_ids, method=self.step_path,
                                                      block_entries=self.block_entries)
        return self.obs

    def observe(self) -> torch.Tensor:
        return self.observer.observe(self.positions, self.velocities, self.goals, method=self.step_path,
                                     block_entries=self.block_entries)

    def set_state(self, positions, goals, velocities=None):
        """Place robots and goals by hand (tests, evaluation on fixed sets); t restarts at 0."""
        self.positions[:] = torch.as_tensor(positions, dtype=self.dtype, device=self.device)
        self.goals[:] = torch.as_tensor(goals, dtype=self.dtype, device=self.device)
        self.velocities[:] = 0.0 if velocities is None else torch.as_tensor(
            velocities, dtype=self.dtype, device=self.device)
        self.t[:] = 0
        self._t_host[:] = 0
        self.observer.reset()
        self.obs = self.observe()
        return self.obs

    def step(self, actions: torch.Tensor):
        cfg = self.cfg
        u = actions_to_offset(actions)
        self.positions, self.velocities = mpe_step(self.positions, self.velocities, u, cfg)
        self.t += 1
        self._t_host += 1

        if self.step_path == "dense":
            goal_dist, robot_dist = distances(self.positions, self.goals)
            next_obs = self.observer.observe(self.positions, self.velocities, self.goals,
                                             goal_dist=goal_dist, robot_dist=robot_dist)
            terms = terms_of_distances(goal_dist, robot_dist, cfg.radius)
        elif self.step_path == "kdtree":
            next_obs = self.observe()   # the spatial-index path of the observation
            terms = team_terms(self.positions, self.goals, cfg.radius, method="kdtree")
        else:
            next_obs, terms = self._blocks_step()
        reward = formation_reward_from_terms(terms.nearest, terms.within, cfg.alpha)
        completion = (terms.nearest < cfg.radius).to(self.dtype).mean(dim=1)
        done_host = self._t_host >= cfg.episode_steps
        done = torch.from_numpy(done_host).to(self.device, non_blocking=True)
        info = {"completion": completion, "collisions": terms.colliding, "positions": self.positions}
        self.obs = next_obs
        if done_host.any():
            info["positions"] = self.positions.clone()   # reset writes into self.positions
            self.obs = next_obs.clone()   # reset writes into self.obs; next_obs must stay terminal
            self.reset(torch.from_numpy(np.flatnonzero(done_host)).to(self.device))
        return next_obs, reward, done, info

    def _blocks_step(self):
        """The observation and team terms of a step in one pass over blocks of robots (array_backend.distance_blocks),
        without [B, K, K] matrices: each block's distance rows serve its observations and the team terms."""
        terms, parts = RowTerms(self.cfg.radius), []
        for rows, goal_dist, robot_dist in distance_blocks(self.positions, self.goals, self.block_entries):
            parts.append(observe_rows(self.positions[:, rows], self.velocities[:, rows], self.positions, self.goals,
                                      self.cfg.k_nearest, goal_dist, robot_dist))
            terms.add(goal_dist, robot_dist)
        return torch.cat(parts, dim=1), terms.terms()
