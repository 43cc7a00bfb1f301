"""Cost of one MADDPG/PIC gradient update (critic + actor) on this machine, by batch size, robot
count, critic and precision; and the rollout rate of the vectorized env. Prints a markdown table.

    python benchmarks/bench_train.py [--robots 10 30] [--batch 256 1024] [--repeats 20]
"""
import argparse
import time

import torch
import torch.nn.functional as F

from lgpf_policy.networks import Actor, make_critic
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.vec_env import VecFormationEnv


def update_seconds(critic_kind, robots, batch, bf16, repeats, device="cpu"):
    D = 24
    actor, critic = Actor(D).to(device), make_critic(critic_kind, D, robots).to(device)
    actor_t, critic_t = Actor(D).to(device), make_critic(critic_kind, D, robots).to(device)
    a_opt, c_opt = torch.optim.Adam(actor.parameters()), torch.optim.Adam(critic.parameters())
    z, z2 = torch.randn(batch, robots, D, device=device), torch.randn(batch, robots, D, device=device)
    a, r = torch.rand(batch, robots, 5, device=device), torch.randn(batch, device=device)

    def ac():
        return torch.autocast(torch.device(device).type, dtype=torch.bfloat16, enabled=bf16)

    def one():
        with torch.no_grad(), ac():
            y = r + 0.95 * critic_t(z2, actor_t(z2, explore=True)[0]).float()
        with ac():
            loss = F.mse_loss(critic(z, a).float(), y)
        c_opt.zero_grad()
        loss.backward()
        c_opt.step()
        critic.requires_grad_(False)
        with ac():
            pi, logits = actor(z, explore=True)
            loss = -critic(z, pi).float().mean() + 1e-3 * (logits.float() ** 2).mean()
        a_opt.zero_grad()
        loss.backward()
        a_opt.step()
        critic.requires_grad_(True)
    one()
    t = time.process_time()
    for _ in range(repeats):
        one()
    return (time.process_time() - t) / repeats


def rollout_rate(robots, num_envs=32, steps=200):
    env = VecFormationEnv(num_envs, robots, WorldConfig(), seed=0)
    actor = Actor(24)
    obs = env.reset()
    t = time.process_time()
    with torch.no_grad():
        for _ in range(steps):
            act, _ = actor(obs, explore=True)
            env.step(act)
            obs = env.obs
    return num_envs * steps / (time.process_time() - t)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 30])
    p.add_argument("--batch", type=int, nargs="+", default=[256, 1024])
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    ns = p.parse_args()
    torch.set_num_threads(ns.threads)
    print(f"torch {torch.__version__}, {ns.threads} thread(s), CPU time per update (critic + actor)\n")
    print("| critic | K | batch | fp32 ms | bf16 ms | fp32 updates / CPU-min |")
    print("| --- | --- | --- | --- | --- | --- |")
    for K in ns.robots:
        for kind in ("pic", "maddpg"):
            for B in ns.batch:
                f32 = update_seconds(kind, K, B, False, ns.repeats)
                b16 = update_seconds(kind, K, B, True, ns.repeats)
                print(f"| {kind} | {K} | {B} | {1e3 * f32:.1f} | {1e3 * b16:.1f} | {60 / f32:.0f} |")
    print("\n| K | rollout transitions / CPU-s (32 envs, actor included) |\n| --- | --- |")
    for K in ns.robots:
        print(f"| {K} | {rollout_rate(K):.0f} |")


if __name__ == "__main__":
    main()
