"""What the standard RL interfaces cost: steps/s of lgpf_sim.VecFormationEnv and of its adapters
(Gymnasium FormationVectorEnv over the same batch, PettingZoo FormationParallelEnv for one team).

Each cell steps with fixed random actions in [0, 1] for about --seconds seconds, --rounds turns in
alternation (the best turn counts: the machine is shared), one torch thread, CPU. Printed are
team-steps/s (B x steps / s) and the adapter's share of the raw env's speed.

Run: python benchmarks/bench_rl_interfaces.py
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from lgpf_sim.world.gymnasium_env import FormationVectorEnv
from lgpf_sim.world.pettingzoo_env import FormationParallelEnv
from lgpf_sim.world.vec_env import VecFormationEnv


def rate(step, batch, seconds):
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step()
        n += 1
    return batch * n / (time.perf_counter() - t0)


def cells(batch, robots):
    rng = np.random.default_rng(0)
    acts = rng.uniform(0, 1, (batch, robots, 5)).astype(np.float32)
    raw = VecFormationEnv(batch, robots, seed=0)
    raw.reset()
    acts_t = torch.from_numpy(acts)
    out = {"VecFormationEnv": (lambda: raw.step(acts_t))}
    if batch == 1:
        par = FormationParallelEnv(robots)
        par.reset(seed=0)
        per_agent = {a: acts[0, i] for i, a in enumerate(par.possible_agents)}

        def par_step():
            if not par.agents:
                par.reset()
            par.step(per_agent)
        out["FormationParallelEnv"] = par_step
    vec = FormationVectorEnv(batch, robots)
    vec.reset(seed=0)
    out["FormationVectorEnv"] = (lambda: vec.step(acts))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cells", nargs="+", default=["1x10", "64x10", "1024x10", "64x30"], help="BxK")
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--rounds", type=int, default=3)
    ns = p.parse_args(argv)
    torch.set_num_threads(1)
    print(f"{'B x K':<10}{'env':<24}{'team-steps/s':>14}{'of raw':>9}")
    for cell in ns.cells:
        batch, robots = (int(v) for v in cell.split("x"))
        steps = cells(batch, robots)
        best = dict.fromkeys(steps, 0.0)
        for _ in range(ns.rounds):
            for name, step in steps.items():
                best[name] = max(best[name], rate(step, batch, ns.seconds))
        for name, r in best.items():
            print(f"{cell:<10}{name:<24}{r:>14.0f}{r / best['VecFormationEnv']:>9.2f}")


if __name__ == "__main__":
    main()
