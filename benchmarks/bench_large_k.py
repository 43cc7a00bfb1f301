"""The world model at large K: where the dense and the spatial-index neighbour searches cross, the world step
at K = 1000, and formation at K = 1000 by the shipped decentralized actor, offline.

Sections (--sections, default all three):
- crossover: per-call milliseconds of the sensed_claims observation (WorldObserver, sensing radius 4.0) and of a
  vec env step with the paper observation (B = 1), dense and indexed, at K robots in the arena grown to K = 30's
  density (array_backend.DENSE_MAX_K and SENSED_DENSE_MAX_K are set from it);
- step: world steps per second at K = 1000, B = 1, shield off: the shipped imitation_claims actor on its
  sensed_claims observation (numpy, as lgpf-eval and the nodes run it: observation + actor + dynamics), and the vec
  env with the paper observation and the pic_k30 actor; the dense sensed_claims observation's cost beside it;
- formation: episodes of --robots robots forming Poisson-disc goals (4.5 R apart, as the authors trained) or
  --shapes in the arena at K = 30's density with imitation_claims, --seconds of simulated time, without and with
  the shield: completion, the first time it reaches 0.99, collision pair-steps, wall time.

numpy's BLAS and torch run one thread: on this shared 2-core machine OpenBLAS's second thread made the K = 1000
actor's matrix products about 14 times slower. Every figure is the best of --rounds turns.

    python benchmarks/bench_large_k.py                                  # all three (several minutes)
    python benchmarks/bench_large_k.py --sections step
    python benchmarks/bench_large_k.py --sections formation --episodes 1 --seconds 300
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy loads its BLAS
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

for sub in ("lgpf_sim", "lgpf_policy"):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src" / sub))
from lgpf_sim.world import array_backend  # noqa: E402
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.dynamics import actions_to_offset, mpe_step  # noqa: E402
from lgpf_sim.world.episodes import episode_sets  # noqa: E402
from lgpf_sim.world.metrics import FormationRecord, goals_covered  # noqa: E402
from lgpf_sim.world.observation import WorldObserver  # noqa: E402
from lgpf_sim.world.vec_env import VecFormationEnv  # noqa: E402

DENSITY = 30
SENSING = 4.0


def world(robots: int, observation: str = "sensed_claims") -> WorldConfig:
    """The default world grown to K = 30's density, with the shipped claiming actor's observation."""
    return WorldConfig(observation=observation, sensing_radius=SENSING).for_robots(robots, DENSITY)


def best_ms(call, rounds: int, seconds: float):
    """(wall, cpu): the best per-call milliseconds over `rounds` turns of about `seconds` each (at least one
    call), by the wall clock and by this process's CPU time (what the call costs when the machine is shared)."""
    call()
    wall = cpu = float("inf")
    for _ in range(rounds):
        count, start, start_cpu = 0, time.perf_counter(), time.process_time()
        while True:
            call()
            count += 1
            elapsed = time.perf_counter() - start
            if elapsed >= seconds:
                break
        wall = min(wall, elapsed / count * 1e3)
        cpu = min(cpu, (time.process_time() - start_cpu) / count * 1e3)
    return wall, cpu


def midway_state(cfg, robots: int, seed: int = 0):
    """Starts and goals of an episode with half the robots moved onto goals: held goals and claims both occur."""
    _, starts, goals = episode_sets(robots, 1, cfg, seed)[0]
    rng = np.random.default_rng(seed)
    seated = rng.random(robots) < 0.5
    pos = starts.copy()
    pos[seated] = goals[seated] + rng.normal(0, 0.03, (int(seated.sum()), 2))
    return pos, np.zeros_like(pos), goals


def crossover(args):
    print(f"## crossover: CPU ms per call (wall ms in brackets), arena at K = {DENSITY}'s density, B = 1 (dense "
          f"above K = {args.dense_up_to} not run)")
    print(f"{'K':>6} | {'sensed_claims dense':>20} {'indexed':>16} {'dense/idx':>9} | "
          f"{'vec env paper dense':>20} {'indexed':>16} {'dense/idx':>9}")
    for k in args.crossover_robots:
        cfg = world(k)
        pos, vel, goals = midway_state(cfg, k)
        row = {}
        for method in ("dense", "kdtree"):
            if method == "dense" and k > args.dense_up_to:
                row[method] = None
                continue
            observer = WorldObserver(cfg)
            row[method] = best_ms(lambda: observer.observe(pos, vel, goals, method=method), args.rounds,
                                  args.cell_seconds)
        for path in ("dense", "kdtree"):
            if path == "dense" and k > args.dense_up_to:
                row["vec_" + path] = None
                continue
            env = VecFormationEnv(1, k, world(k, "paper"), seed=0, pool_size=2, step_path=path)
            env.reset()
            actions = torch.rand(1, k, 5, generator=torch.Generator().manual_seed(0))
            row["vec_" + path] = best_ms(lambda: env.step(actions), args.rounds, args.cell_seconds)

        def fmt(x):
            return "-" if x is None else f"{x[1]:.2f} ({x[0]:.2f})"

        def ratio(a, b):
            return "-" if a is None or b is None else f"{a[1] / b[1]:.2f}x"
        print(f"{k:>6} | {fmt(row['dense']):>20} {fmt(row['kdtree']):>16} {ratio(row['dense'], row['kdtree']):>9} | "
              f"{fmt(row['vec_dense']):>20} {fmt(row['vec_kdtree']):>16} "
              f"{ratio(row['vec_dense'], row['vec_kdtree']):>9}", flush=True)
    print(f"(array_backend: DENSE_MAX_K = {array_backend.DENSE_MAX_K}, SENSED_DENSE_MAX_K = "
          f"{array_backend.SENSED_DENSE_MAX_K})")


def step(args):
    from lgpf_policy.checkpoint import load_actor
    k = args.robots
    cfg = world(k)
    actor = load_actor("imitation_claims")
    print(f"## step: K = {k}, B = 1, shield off, arena half-width {cfg.half_width:.2f}")
    _, starts, start_goals = episode_sets(k, 1, cfg, 0)[0]
    for label, (pos0, vel0, goals) in (("random starts", (starts, np.zeros_like(starts), start_goals)),
                                       ("half seated", midway_state(cfg, k))):
        state = {"pos": pos0.copy(), "vel": vel0.copy()}
        observer = WorldObserver(cfg)
        parts = {"obs": 0.0, "act": 0.0, "n": 0}

        def one():
            t0 = time.perf_counter()
            obs = observer.observe(state["pos"], state["vel"], goals)
            t1 = time.perf_counter()
            u = actor.offset(obs).astype(np.float64)
            t2 = time.perf_counter()
            state["pos"], state["vel"] = mpe_step(state["pos"], state["vel"], np.clip(u, -1, 1), cfg)
            parts["obs"] += t1 - t0
            parts["act"] += t2 - t1
            parts["n"] += 1
        wall, cpu = best_ms(one, args.rounds, args.step_seconds)
        print(f"imitation_claims on sensed_claims (indexed), {label}: {rates(wall, cpu)}; mean wall observation "
              f"{parts['obs'] / parts['n'] * 1e3:.2f} ms, actor {parts['act'] / parts['n'] * 1e3:.2f} ms", flush=True)

    pic = load_actor("pic_k30")
    env = VecFormationEnv(1, k, world(k, "paper"), seed=0, pool_size=2)
    env.reset()

    def vec_step():
        probs = pic.probabilities(env.obs[0].numpy())
        env.step(torch.from_numpy(probs[None].astype(np.float32)))
    print(f"vec env ({env.step_path} path) with the paper observation and pic_k30: "
          f"{rates(*best_ms(vec_step, args.rounds, args.step_seconds))}", flush=True)
    actions = torch.rand(1, k, 5, generator=torch.Generator().manual_seed(0))
    print(f"vec env ({env.step_path} path), fixed actions (bench_env's cell): "
          f"{rates(*best_ms(lambda: env.step(actions), args.rounds, args.step_seconds))}", flush=True)


def rates(wall: float, cpu: float) -> str:
    return (f"{1e3 / cpu:,.0f} steps/s by CPU time ({cpu:.2f} ms a step), {1e3 / wall:,.0f} by the wall clock "
            f"({wall:.2f} ms)")


def formation(args):
    from lgpf_policy.evaluate import make_controller, shape_goal_sets
    k = args.robots
    cfg = world(k).replace(episode_steps=int(round(args.seconds / WorldConfig().dt)))
    sets = episode_sets(k, args.first_episode + args.episodes, cfg, args.seed,
                        shape_goal_sets(args.shapes, k, cfg))[args.first_episode:]
    print(f"## formation: K = {k}, imitation_claims (sensed_claims, sensing radius {SENSING}), arena half-width "
          f"{cfg.half_width:.2f} (K = {DENSITY}'s density), {args.seconds:g} s simulated ({cfg.episode_steps} steps)")
    print(f"{'episode':>7} {'goals':>14} {'shield':>6} | {'completion':>10} {'t(0.99) s':>9} {'t(1.0) s':>8} "
          f"{'collisions':>10} | {'wall s':>7} {'ms/step':>7}")
    for shield in args.shield:
        for e, (label, starts, goals) in enumerate(sets, start=args.first_episode):
            ctrl = make_controller("imitation_claims", k, cfg, {}, shield)
            ctrl.reset(starts.copy(), goals.copy())
            observer = WorldObserver(cfg)    # the episode's observation: the actor's own (cfg is its world)
            pos, vel = starts.copy(), np.zeros_like(starts)
            record = FormationRecord(goals, cfg.radius, max_steps=1)
            first_99 = formed = None
            wall = time.perf_counter()
            for t in range(cfg.episode_steps):
                obs = observer.observe(pos, vel, goals)
                u = np.asarray(ctrl.act(pos.copy(), vel.copy(), goals, obs), dtype=np.float64)
                pos, vel = mpe_step(pos, vel, np.clip(u, -1.0, 1.0), cfg)
                record.add(pos)
                covered = goals_covered(pos, goals, cfg.radius).mean()
                if first_99 is None and covered >= 0.99:
                    first_99 = (t + 1) * cfg.dt
                if formed is None and covered == 1.0:
                    formed = (t + 1) * cfg.dt
                    if args.stop_when_formed:
                        break
            wall = time.perf_counter() - wall
            done = record.summary()

            def s(x):
                return "-" if x is None else f"{x:.1f}"
            print(f"{e:>7} {label[:14]:>14} {'on' if shield else 'off':>6} | {done['completion']:>10.3f} "
                  f"{s(first_99):>9} {s(formed):>8} {done['collisions']:>10} | {wall:>7.1f} "
                  f"{wall / (t + 1) * 1e3:>7.1f}", flush=True)


SECTIONS = {"crossover": crossover, "step": step, "formation": formation}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sections", nargs="+", choices=list(SECTIONS), default=list(SECTIONS))
    ap.add_argument("--robots", type=int, default=1000, help="K of the step and formation sections")
    ap.add_argument("--crossover-robots", type=int, nargs="+", default=[30, 50, 70, 100, 150, 200, 300, 1000])
    ap.add_argument("--dense-up-to", type=int, default=300, help="largest K whose dense path the crossover runs")
    ap.add_argument("--rounds", type=int, default=3, help="turns per figure; the best counts")
    ap.add_argument("--cell-seconds", type=float, default=0.5, help="timed calls per crossover cell and turn")
    ap.add_argument("--step-seconds", type=float, default=3.0, help="timed steps per step figure and turn")
    ap.add_argument("--episodes", type=int, default=1, help="formation episodes (seeded start and goal sets)")
    ap.add_argument("--first-episode", type=int, default=0, help="index of the first formation episode")
    ap.add_argument("--shapes", nargs="*", default=[], help="prompts for the formation goals (default: random)")
    ap.add_argument("--seconds", type=float, default=300.0, help="simulated seconds per formation episode")
    ap.add_argument("--shield", type=lambda v: v == "on", nargs="+", default=[False, True], metavar="off|on",
                    help="formation runs without (off) and with (on) the safety shield")
    ap.add_argument("--stop-when-formed", action="store_true", help="end an episode once every goal is covered")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    load = os.getloadavg()[0]
    print(f"# bench_large_k {' '.join(argv if argv is not None else sys.argv[1:])}; torch {torch.__version__}, "
          f"numpy {np.__version__}, one thread; {os.cpu_count()} CPUs, load average {load:.1f} at start")
    for name in args.sections:
        SECTIONS[name](args)
    print(f"# load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
