"""Env throughput of lgpf_sim.VecFormationEnv next to VMAS simple_spread and MPE2 simple_spread_v3.

For K robots and B parallel envs, each simulator steps with fixed actions for about --seconds
seconds, in --rounds turns taken in alternation (the best turn counts, since the machine is shared);
printed are env-steps/s (B x steps / s, by CPU time unless --clock wall), robot-steps/s (x K) and lgpf's ratio
to each.
Every simulator runs on CPU with one torch thread. MPE2 is not vectorized: B envs are B instances
stepped one after another. A cell stops (and larger cells of the same simulator are skipped) when
building it or one step takes longer than --cell-limit seconds.

Run: python benchmarks/bench_env.py   (extras: pip install --require-hashes -r requirements-bench.lock)
     python benchmarks/bench_env.py --robots 30 --envs 1024 --simulators lgpf vmas   (one cell, two simulators)
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "lgpf_sim"))
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.vec_env import VecFormationEnv  # noqa: E402


class CellTimeout(Exception):
    pass


def _alarm(signum, frame):
    raise CellTimeout()


def arena_half_width(k: int) -> float:
    """3.0 (the paper's arena) up to 30 robots, then grown with sqrt(K) to keep the robot density."""
    return max(3.0, 3.0 * math.sqrt(k / 30))


CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
"""How a turn is timed: this process's CPU time (fair on a shared machine) or the wall clock."""


def rate(step, seconds: float, batch: int, clock=time.perf_counter) -> float:
    """Env-steps per second of step() over about `seconds` of clock (at least one step)."""
    count, start = 0, clock()
    while True:
        step()
        count += 1
        elapsed = clock() - start
        if elapsed >= seconds:
            return batch * count / elapsed


def build_lgpf(k, b):
    cfg = WorldConfig(half_width=arena_half_width(k))
    env = VecFormationEnv(num_envs=b, num_robots=k, cfg=cfg, seed=0, pool_size=16)
    env.reset()
    actions = torch.rand(b, k, 5, generator=torch.Generator().manual_seed(0))
    return lambda: env.step(actions)


def build_vmas(k, b):
    import vmas
    env = vmas.make_env("simple_spread", num_envs=b, device="cpu", continuous_actions=True,
                        n_agents=k, seed=0)
    env.reset()
    actions = [torch.rand(b, 2) * 2 - 1 for _ in range(k)]
    return lambda: env.step(actions)


def build_mpe2(k, b):
    from mpe2 import simple_spread_v3
    envs = [simple_spread_v3.parallel_env(N=k, max_cycles=75, continuous_actions=True,
                                          num_agent_neighbors=5, num_landmark_neighbors=5)
            for _ in range(b)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    rng = np.random.default_rng(0)
    actions = {a: rng.uniform(0, 1, 5).astype(np.float32) for a in envs[0].possible_agents}

    def step():
        for env in envs:
            if not env.agents:   # truncated after max_cycles: start the next episode
                env.reset()
            env.step(actions)
    return step


BACKENDS = {"lgpf": build_lgpf, "vmas": build_vmas, "mpe2": build_mpe2}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 30, 100, 1000])
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 64, 1024])
    parser.add_argument("--seconds", type=float, default=1.5, help="timed stepping per simulator and cell")
    parser.add_argument("--rounds", type=int, default=3, help="turns per cell; the best rate counts")
    parser.add_argument("--cell-limit", type=float, default=20.0, help="seconds before a cell is given up")
    parser.add_argument("--simulators", nargs="+", choices=list(BACKENDS), default=list(BACKENDS),
                        help="which simulators to run (default: all)")
    parser.add_argument("--clock", choices=list(CLOCKS), default="cpu",
                        help="time the turns by this process's CPU time (default) or the wall clock")
    args = parser.parse_args()
    torch.set_num_threads(1)
    signal.signal(signal.SIGALRM, _alarm)

    available = {}
    for name in BACKENDS:
        if name not in args.simulators:
            available[name] = False
            continue
        try:
            __import__({"lgpf": "lgpf_sim", "vmas": "vmas", "mpe2": "mpe2"}[name])
            available[name] = True
        except ImportError as error:
            print(f"# {name} not installed ({error}); its columns are skipped. pip install -r requirements-bench.txt")
            available[name] = False

    given_up = {name: [] for name in BACKENDS}   # (K, B) cells that ran past the limit
    results, notes = {}, []
    for k in args.robots:
        for b in args.envs:
            steppers = {}
            for name, build in BACKENDS.items():
                results[k, b, name] = None
                if not available[name]:
                    continue
                bigger = [(k0, b0) for k0, b0 in given_up[name] if k >= k0 and b >= b0]
                if bigger:
                    notes.append(f"{name} K={k} B={b}: skipped, K={bigger[0][0]} B={bigger[0][1]} already "
                                 f"exceeded {args.cell_limit:.0f} s")
                    continue
                try:
                    signal.setitimer(signal.ITIMER_REAL, args.cell_limit)
                    step = build(k, b)
                    step()   # warm-up: first-call allocations, lazy imports
                    steppers[name] = step
                except CellTimeout:
                    given_up[name].append((k, b))
                    notes.append(f"{name} K={k} B={b}: skipped, building it or one step took over "
                                 f"{args.cell_limit:.0f} s")
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
            # the simulators take turns, best of `rounds`: the machine is shared, and turns expose
            # them to the same background load
            for _ in range(args.rounds):
                for name, step in steppers.items():
                    signal.setitimer(signal.ITIMER_REAL, args.cell_limit + args.seconds)
                    try:
                        r = rate(step, args.seconds / args.rounds, b, CLOCKS[args.clock])
                        results[k, b, name] = max(results[k, b, name] or 0.0, r)
                    except CellTimeout:
                        pass
                    finally:
                        signal.setitimer(signal.ITIMER_REAL, 0)
            del steppers
            print(f"# done K={k} B={b}", file=sys.stderr, flush=True)

    def fmt(x):
        if x is None:
            return "-"
        return f"{x:,.0f}" if x >= 100 else f"{x:.2g}"

    def ratio(a, c):
        return "-" if a is None or c is None else f"{a / c:,.0f}x" if a / c >= 100 else f"{a / c:.1f}x"

    header = (f"{'K':>5} {'B':>5} | {'lgpf env-st/s':>14} {'robot-st/s':>13} | {'vmas env-st/s':>13} "
              f"{'robot-st/s':>12} {'lgpf/vmas':>9} | {'mpe2 env-st/s':>13} {'robot-st/s':>12} {'lgpf/mpe2':>9}")
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread, CPU, {args.seconds:.1f} s "
          f"({'CPU time' if args.clock == 'cpu' else 'wall clock'}) per simulator and cell in {args.rounds} turns "
          f"(best counts); arena half-width max(3, 3 sqrt(K/30))")
    print(header)
    print("-" * len(header))
    for k in args.robots:
        for b in args.envs:
            ours, vm, mp = (results[k, b, n] for n in BACKENDS)
            print(f"{k:>5} {b:>5} | {fmt(ours):>14} {fmt(ours and ours * k):>13} | {fmt(vm):>13} "
                  f"{fmt(vm and vm * k):>12} {ratio(ours, vm):>9} | {fmt(mp):>13} {fmt(mp and mp * k):>12} "
                  f"{ratio(ours, mp):>9}")
    for note in notes:
        print(f"# {note}")


if __name__ == "__main__":
    main()
