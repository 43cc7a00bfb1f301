"""Train a shared-parameter PPO policy on the formation world with third-party libraries only:
PettingZoo's ParallelEnv (lgpf_sim.world.pettingzoo_env) -> SuperSuit's vector wrappers (every robot one
entry of a Stable-Baselines3 VecEnv, all sharing one policy) -> Stable-Baselines3 PPO.

    python examples/train_sb3_ppo.py --robots 3 --steps 30000

Prints the mean team reward per step and the final completion of the untrained and the trained
policy on the same evaluation episodes (seeded resets), and saves the model with --save.
"""
import argparse
import time

import numpy as np
import supersuit as ss
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.pettingzoo_env import FormationParallelEnv


def make_vec_env(robots, cfg, copies, seed):
    env = FormationParallelEnv(robots, cfg)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)           # K agents -> K entries of one vector env
    vec = ss.concat_vec_envs_v1(vec, copies, num_cpus=0, base_class="stable_baselines3")
    vec.venv.reset(seed=seed)   # SuperSuit's ConcatVecEnv seeds copy i with seed + i; later resets go on from there
    return vec


def evaluate(model, robots, cfg, episodes, seed):
    """Mean team reward per step and mean final completion over seeded episodes, deterministic actions."""
    env = FormationParallelEnv(robots, cfg)
    rewards, completions = [], []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        while env.agents:
            batch = np.stack([obs[a] for a in env.agents])
            actions, _ = model.predict(batch, deterministic=True)
            obs, rew, _, _, info = env.step(dict(zip(env.agents, actions)))
            rewards.append(rew["robot_0"])
        completions.append(info["robot_0"]["completion"])
    return float(np.mean(rewards)), float(np.mean(completions))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, default=3, help="robots K per team")
    p.add_argument("--steps", type=int, default=30000, help="PPO timesteps (robot-steps: K per env step)")
    p.add_argument("--copies", type=int, default=4, help="teams stepped side by side")
    p.add_argument("--episodes", type=int, default=20, help="evaluation episodes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--save", default=None, help="write the trained model here (a .zip)")
    ns = p.parse_args(argv)
    torch.set_num_threads(1)   # a 64 x 64 MLP: more threads only add overhead
    cfg = WorldConfig()
    vec = make_vec_env(ns.robots, cfg, ns.copies, ns.seed)
    # PPO(seed=...) would call VecEnv.seed, which SuperSuit's ConcatVecEnv lacks: seed the libraries here
    set_random_seed(ns.seed)
    model = PPO("MlpPolicy", vec, n_steps=256, batch_size=256, n_epochs=5, learning_rate=1e-3,
                gamma=0.95, device="cpu", verbose=0)
    before = evaluate(model, ns.robots, cfg, ns.episodes, seed=10_000)
    t0 = time.monotonic()
    model.learn(total_timesteps=ns.steps)
    seconds = time.monotonic() - t0
    after = evaluate(model, ns.robots, cfg, ns.episodes, seed=10_000)
    print(f"K = {ns.robots}, {ns.copies} teams, {model.num_timesteps} PPO timesteps in {seconds:.0f} s")
    print(f"untrained: team reward/step {before[0]:.3f}, final completion {before[1]:.3f}")
    print(f"trained:   team reward/step {after[0]:.3f}, final completion {after[1]:.3f}")
    if ns.save:
        model.save(ns.save)
        print(f"model: {ns.save}")
    vec.close()
    return before, after


if __name__ == "__main__":
    main()
