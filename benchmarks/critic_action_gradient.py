"""Does a run's critic tell a robot to push harder toward its goal? The sign of dQ/du along the goal direction.

Rolls the run's actor (deterministic) out in its own training world at K robots, takes each robot's goal to be the
one it stands nearest to at the end, and for every robot-step reads the critic's gradient with respect to that
robot's action, projected on "a larger offset toward the goal" (u = (right - left, up - down), so +e/2 on right,
-e/2 on left, and so on). Binned by the distance to the goal: the mean, the median and the share of robot-steps
where pushing on is better. In the braking band (0.15-0.67 m, where the imitation actor slows down as its teacher
does) a critic that can teach the actor to arrive sooner says > 0 nearly everywhere.

    python benchmarks/critic_action_gradient.py runs/<exp_name> [--robots 10] [--envs 64] [--steps 30]
"""
import argparse

import numpy as np
import torch

from lgpf_policy.run_book import make_goal_sampler
from lgpf_policy.train import Learner, load_args, world_config
from lgpf_sim.world.observation import world_obs_dim
from lgpf_sim.world.vec_env import VecFormationEnv

BINS = (0.0, 0.15, 0.3, 0.45, 0.6, 0.8, 1.2, 2.0, 9.0)


def toward_goal_gradients(run_dir, robots, envs, steps, seed=7):
    """[(distance to the goal, dQ/du toward it)] over every robot-step of the rollout."""
    args = load_args(f"{run_dir}/config.yaml")
    base = world_config(args)
    cfg = base.for_robots(robots, args.density_robots)
    nets = Learner.create(args, base, world_obs_dim(base), robots, "cpu")
    state = torch.load(f"{run_dir}/state.pt", map_location="cpu", weights_only=False)
    nets.load_state_dicts(state)
    env = VecFormationEnv(num_envs=envs, num_robots=robots, cfg=cfg, goal_sampler=make_goal_sampler(args, cfg, robots),
                          device="cpu", seed=seed)
    z = env.reset()
    seen = []
    with torch.no_grad():
        for _ in range(steps):
            a, _ = nets.actor(z)
            seen.append((z.clone(), a.clone(), env.positions.clone()))
            env.step(a)
            z = env.obs
    nearest = torch.cdist(env.positions, env.goals).argmin(-1, keepdim=True)
    goal = env.goals.gather(1, nearest.expand(-1, -1, 2))
    out_d, out_g = [], []
    for z, a, pos in seen:
        a = a.requires_grad_(True)
        grad, = torch.autograd.grad(nets.critic(z, a).sum(), a)
        e = goal - pos
        d = e.norm(dim=-1)
        e = e / d.clamp_min(1e-9)[..., None]
        push = torch.stack([torch.zeros_like(d), e[..., 0] / 2, -e[..., 0] / 2, e[..., 1] / 2, -e[..., 1] / 2], -1)
        out_d.append(d.flatten())
        out_g.append((grad * push).sum(-1).flatten())
    return torch.cat(out_d).numpy(), torch.cat(out_g).numpy()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", help="a training run's folder (config.yaml and state.pt)")
    parser.add_argument("--robots", type=int, default=10)
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--steps", type=int, default=30)
    ns = parser.parse_args()
    d, g = toward_goal_gradients(ns.run, ns.robots, ns.envs, ns.steps)
    print(f"{ns.run}: K = {ns.robots}, {ns.envs} episodes x {ns.steps} steps; dQ/du toward the robot's goal")
    print("| distance to the goal (m) | robot-steps | mean | median | share > 0 |")
    print("| --- | --- | --- | --- | --- |")
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        m = (d >= lo) & (d < hi)
        if m.any():
            v = g[m]
            print(f"| {lo:.2f}-{hi:.2f} | {m.sum()} | {v.mean():+.4f} | {np.median(v):+.4f} | {np.mean(v > 0):.2f} |")


if __name__ == "__main__":
    main()
