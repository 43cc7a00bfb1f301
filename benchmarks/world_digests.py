"""md5 digests of what lgpf_sim.world computes on fixed seeds: every observation kind (dense and spatial-index
paths, step after step with memory), the reward, the metrics and the vec env's steps on each step path.

Run before and after a change to the world model; equal digests mean equal numbers, bit for bit.

    python benchmarks/world_digests.py > before.txt     # ... change ...
    python benchmarks/world_digests.py | diff before.txt -
"""
from __future__ import annotations

import hashlib

import numpy as np
import torch

from lgpf_sim.world import metrics
from lgpf_sim.world.config import OBSERVATIONS, WorldConfig
from lgpf_sim.world.observation import WorldObserver, observation_spec, observe_world, world_obs_dim
from lgpf_sim.world.reward import formation_reward
from lgpf_sim.world.sampling import poisson_disc
from lgpf_sim.world.vec_env import VecFormationEnv


def digest(*arrays) -> str:
    h = hashlib.md5()
    for a in arrays:
        a = a.detach().cpu().numpy() if isinstance(a, torch.Tensor) else np.asarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def world(k, seed, hw):
    rng = np.random.default_rng(seed)
    goals = poisson_disc(k, 4.5 * 0.15, hw, rng)
    pos = rng.uniform(-hw, hw, (k, 2))
    on = rng.random(k) < 0.5
    pos[on] = goals[rng.integers(k, size=int(on.sum()))] + rng.normal(0, 0.05, (int(on.sum()), 2))
    return pos, rng.normal(0, 0.3, (k, 2)), goals


def trajectory(k, seed, hw, steps=30):
    pos, vel, goals = world(k, seed, hw)
    rng = np.random.default_rng(seed + 1)
    traj = [pos]
    for _ in range(steps - 1):
        traj.append(traj[-1] + 0.3 * (goals - traj[-1]) + rng.normal(0, 0.02, (k, 2)))
    traj = np.array(traj)
    traj[:, 1] = traj[:, 0] + [0.2, 0.0]        # a colliding pair every step
    return traj, goals


def main():
    lines = []
    for k, hw in ((10, 3.0), (200, 7.75)):
        pos, vel, goals = world(k, 3, hw)
        for kind in OBSERVATIONS:
            cfg = WorldConfig(observation=kind, sensing_radius=4.0, half_width=hw)
            dense = observe_world(pos, vel, goals, cfg, method="dense")
            index = observe_world(pos, vel, goals, cfg, method="kdtree")
            observer, seq = WorldObserver(cfg), []
            p = pos.copy()
            for _ in range(5):
                seq.append(observer.observe(p, vel, goals))
                p = p + 0.1 * vel
            lines.append(f"observe K={k} {kind} ({observation_spec(cfg)}, D={world_obs_dim(cfg)}): dense "
                         f"{digest(dense)} kdtree {digest(index)} observer {digest(*seq)}")
        for dtype in (np.float64, np.float32):
            p, g = pos.astype(dtype), goals.astype(dtype)
            lines.append(f"reward K={k} numpy {np.dtype(dtype).name}: {digest(formation_reward(p, g, 0.15, 1.0))} "
                         f"torch: {digest(formation_reward(torch.from_numpy(p), torch.from_numpy(g), 0.15, 1.0))}")
        traj, tgoals = trajectory(k, 5, hw)
        m = metrics.formation_metrics(traj, tgoals, 0.15)
        record = metrics.FormationRecord(tgoals, 0.15, max_steps=20)
        for step in traj:
            record.add(step)
        lines.append(f"metrics K={k}: {m} record {record.summary()} pairs {digest(metrics.colliding_pairs(traj[0], 0.15))}")
    cases = [("paper", 10, 4, "dense", torch.float32), ("sensed_claims", 10, 4, "dense", torch.float32),
             ("sensed_memory", 20, 3, "dense", torch.float64), ("paper", 30, 2, "dense", torch.float32),
             ("paper", 200, 2, "kdtree", torch.float64), ("paper", 200, 2, "blocks", torch.float64),
             ("sensed_claims", 200, 2, "kdtree", torch.float64)]
    for kind, k, b, path, dtype in cases:
        cfg = WorldConfig(observation=kind, sensing_radius=4.0, half_width=3.0 * np.sqrt(max(k, 30) / 30),
                          episode_steps=6)
        env = VecFormationEnv(b, k, cfg, seed=7, dtype=dtype, step_path=path, pool_size=4)
        gen = torch.Generator().manual_seed(11)
        out = [env.reset().clone()]
        for _ in range(8):    # across an auto-reset
            obs, reward, done, info = env.step(torch.rand(b, k, 5, generator=gen, dtype=dtype))
            out += [obs, reward, done, info["completion"], info["collisions"], info["positions"]]
        lines.append(f"vec_env {kind} K={k} B={b} {path} {dtype}: {digest(*out)}")
    # the torch paths against the numpy one (kdtree: array_backend's searches on numpy) from the same states
    for k, path in ((30, "dense"), (200, "blocks")):
        cfg = WorldConfig(half_width=3.0 * np.sqrt(max(k, 30) / 30), episode_steps=6)
        envs = [VecFormationEnv(2, k, cfg, seed=7, dtype=torch.float32, step_path=p, pool_size=4)
                for p in (path, "kdtree")]
        gen, worst = torch.Generator().manual_seed(11), [0.0, 0.0]
        for e in envs:
            e.reset()
        for _ in range(8):
            actions = torch.rand(2, k, 5, generator=gen)
            (oa, ra, *_), (ob, rb, *_) = (e.step(actions) for e in envs)
            worst = [max(worst[0], float((oa - ob).abs().max())), max(worst[1], float((ra - rb).abs().max()))]
        lines.append(f"vec_env paper K={k} {path} vs kdtree, float32: max |obs diff| {worst[0]:.3g}, "
                     f"max |reward diff| {worst[1]:.3g}")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
