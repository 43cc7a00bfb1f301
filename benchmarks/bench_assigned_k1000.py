"""A step of the sensed/5 observation at large K: the neighbourhood assignment as the observation computes it
(lgpf_sim.world.assignment.neighbourhood_assignment, what the robots share built once) beside the per-robot path it
replaced (neighbourhood_assignment_per_robot) and, on the first steps, the one against every goal
(neighbourhood_assignment_dense); the solver's share of the shared path (scipy's linear_sum_assignment, timed
call by call on a second run); WorldObserver's whole sensed/5 step beside sensed/4's. Along an episode of the
shipped sensed/5 actor (imitation_assigned) in the arena grown at K = 30's density, the paths' choices compared
on every step timed. --profile: where a step's time goes in either path (cProfile), at the largest K.

    python benchmarks/bench_assigned_k1000.py --robots 30 100 300 1000 --steps 10 --dense-steps 1
    python benchmarks/bench_assigned_k1000.py --robots 1000 --steps 6 --profile

CPU seconds (process_time). One BLAS thread, as the policy executables run: the actor's matrix products would
otherwise leave OpenBLAS threads spinning into the next observation's CPU time.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from lgpf_policy.checkpoint import load_actor  # noqa: E402
from lgpf_sim.world import assignment  # noqa: E402
from lgpf_sim.world.assignment import (neighbourhood_assignment, neighbourhood_assignment_dense,  # noqa: E402
                                       neighbourhood_assignment_per_robot)
from lgpf_sim.world.config import deployed_world  # noqa: E402
from lgpf_sim.world.dynamics import mpe_step  # noqa: E402
from lgpf_sim.world.observation import WorldObserver  # noqa: E402
from lgpf_sim.world.observation_kinds import KINDS  # noqa: E402
from lgpf_sim.world.sampling import poisson_disc  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

KEEP = KINDS["sensed_assigned"].keep


def timed(fn, *args):
    start = time.process_time()
    out = fn(*args)
    return out, time.process_time() - start


def episode(robots: int, steps: int):
    """(cfg, [(pos, goals, memory, previous choices) per step], the sensed/5 and sensed/4 observe times per step)
    along an episode of the shipped sensed/5 actor."""
    cfg = deployed_world().replace(observation="sensed_assigned", sensing_radius=4.0).for_robots(robots, 30)
    rng = np.random.default_rng(0)
    pos = poisson_disc(robots, cfg.start_spacing, cfg.half_width, rng)
    goals = poisson_disc(robots, cfg.goal_spacing, cfg.half_width, rng)
    vel = np.zeros_like(pos)
    actor = load_actor("imitation_assigned", cfg=cfg)
    assigned, claims = WorldObserver(cfg), WorldObserver(cfg.replace(observation="sensed_claims"))
    states, observe_times = [], []
    for _ in range(steps):
        previous = None if assigned._previous is None else assigned._previous.copy()
        obs, t_obs = timed(assigned.observe, pos, vel, goals)
        _, t_claims = timed(claims.observe, pos, vel, goals)
        states.append((pos, goals, assigned._memory.copy(), previous))
        observe_times.append((t_obs, t_claims))
        pos, vel = mpe_step(pos, vel, actor.offset(obs).astype(np.float64), cfg)
    return cfg, states, observe_times


def solver_time(state, cfg) -> float:
    """CPU seconds the shared path spends inside linear_sum_assignment on this state, call by call."""
    spent, solve = [0.0], assignment.linear_sum_assignment

    def timed_solve(c):
        start = time.process_time()
        out = solve(c)
        spent[0] += time.process_time() - start
        return out
    assignment.linear_sum_assignment = timed_solve
    try:
        neighbourhood_assignment(*state[:3], cfg.radius, cfg.sensing_radius, state[3], KEEP)
    finally:
        assignment.linear_sum_assignment = solve
    return spent[0]


def measure(robots: int, steps: int, dense_steps: int) -> tuple:
    load = os.getloadavg()[0]
    cfg, states, observe_times = episode(robots, steps)
    rows = []
    for t, (pos, goals, held, previous) in enumerate(states):
        args = (pos, goals, held, cfg.radius, cfg.sensing_radius, previous, KEEP)
        paths = (neighbourhood_assignment, neighbourhood_assignment_per_robot)
        results = {f: timed(f, *args) for f in (paths if t % 2 else paths[::-1])}
        (shared, t_shared), (alone, t_alone) = results[paths[0]], results[paths[1]]
        dense_same = None
        if t < dense_steps:
            dense_same = bool((neighbourhood_assignment_dense(*args) == shared).all())
        group = np.mean([len(g) for g in cKDTree(pos).query_ball_point(pos, cfg.sensing_radius)])
        rows.append((t_shared, t_alone, solver_time(states[t], cfg), *observe_times[t], bool((shared == alone).all()),
                     dense_same, group))
    return rows, load, os.getloadavg()[0]


TOP = "<top>"
STAGES = {   # stage -> ([(callee, caller)] whose cumulative time it is, [(callee, caller)] taken out of it)
    "solver: scipy linear_sum_assignment": ([("linear_sum_assignment", "_solve"), ("linear_sum_assignment", TOP)],
                                            []),
    "cost matrices: distances, squares, the discount": ([("_solve", TOP), ("_squared_distances", TOP),
                                                         ("<lambda>", TOP)], [("linear_sum_assignment", "_solve")]),
    "candidates: nearest lists, open flags, union": ([("_candidates", TOP), ("union1d", TOP),
                                                      ("_mark_candidates", TOP)], []),
    "open goals: those sensed robots hold (memory aside)": ([("unique", TOP), ("cdist", TOP), ("_open_goals", TOP)],
                                                            []),
    "groups as arrays": ([("_groups", TOP)], []),
}


def kd_time(states, cfg, on_goal: bool) -> float:
    """CPU s a step of the KD-trees a path builds and queries at its top (cProfile does not see Cython's
    methods, whose time it counts in their caller's): the trees, the sensed sets, every robot's nearest goals and
    (on_goal: the per-robot path; the shared one queries them in _open_goals) the goals within radius."""
    start = time.process_time()
    for pos, goals, _, _ in states:
        robot_tree, goal_tree = cKDTree(pos), cKDTree(goals)
        sensed = robot_tree.query_ball_point(pos, cfg.sensing_radius, return_sorted=True)
        if on_goal:
            goal_tree.query_ball_point(pos, cfg.radius)
        goal_tree.query(pos, k=min(len(goals), 2 * max(map(len, sensed)) + 4))
    return (time.process_time() - start) / len(states)


def breakdown(fn, states, cfg) -> dict:
    """{stage: CPU s a step} of fn over states, from cProfile's caller -> callee cumulative times; the rest of
    fn's time is its Python loop (per-robot bookkeeping, indexing, small numpy calls, the KD-trees' build)."""
    profile = cProfile.Profile()
    profile.enable()
    for pos, goals, held, previous in states:
        fn(pos, goals, held, cfg.radius, cfg.sensing_radius, previous, KEEP)
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = next(v[3] for k, v in stats.items() if k[2] == fn.__name__)

    def edge(callee, caller):
        caller = fn.__name__ if caller == TOP else caller
        return sum(c[3] for k, v in stats.items() if _named(k, callee) for f, c in v[4].items() if f[2] == caller)
    spent = {stage: sum(edge(*e) for e in add) - sum(edge(*e) for e in out) for stage, (add, out) in STAGES.items()}
    per_robot = fn is neighbourhood_assignment_per_robot
    spent["KD-trees: build, sensed sets, nearest goals, on-goal (per robot) (timed apart)"] = (
        kd_time(states, cfg, on_goal=per_robot) * len(states))
    spent["Python per robot: the loop, indexing, small numpy calls"] = total - sum(spent.values())
    spent["whole step (under cProfile)"] = total
    return {k: v / len(states) for k, v in spent.items()}


def _named(key, name: str) -> bool:
    """Whether cProfile's key is the function name: a Python function's own name, a C function's
    '<built-in method module.name>' or a method's "<method 'name' of ...>"."""
    return key[2] == name or key[0] == "~" and (key[2].endswith(f".{name}>") or f"'{name}'" in key[2])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[30, 100, 300, 1000])
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--dense-steps", type=int, default=1, help="steps on which the every-goal path is checked too")
    p.add_argument("--profile", action="store_true", help="where the time goes, at the largest K")
    args = p.parse_args()
    if args.profile:
        cfg, states, _ = episode(max(args.robots), args.steps)
        print(f"# K = {max(args.robots)}, the last {len(states) // 2} steps of {args.steps}, sensing radius "
              f"{cfg.sensing_radius}, keep {KEEP}; CPU s a step under cProfile; load average "
              f"{os.getloadavg()[0]:.1f}")
        before, now = (breakdown(f, states[len(states) // 2:], cfg)
                       for f in (neighbourhood_assignment_per_robot, neighbourhood_assignment))
        print("| stage | per robot (before) | shared (now) |\n| --- | --- | --- |")
        for stage in before:
            print(f"| {stage} | {before[stage]:.4f} | {now[stage]:.4f} |")
        return
    print(f"# sensed/5 at K = 30's density, sensing radius 4.0, keep {KEEP}; CPU s (process_time) a step, mean of "
          f"{args.steps} steps; the two assignment paths timed in turn, alternating which goes first")
    print("| K | mean group | assignment, shared (now) | assignment, per robot (before) | speed-up | solver alone "
          "(in shared) | sensed/5 observe | sensed/4 observe | same choices | every-goal path same | load average "
          "(start / end) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for robots in args.robots:
        rows, load0, load1 = measure(robots, args.steps, args.dense_steps)
        mean = np.mean([r[:5] for r in rows], axis=0)
        dense = [r[6] for r in rows if r[6] is not None]
        print(f"| {robots} | {np.mean([r[7] for r in rows]):.1f} | {mean[0]:.4f} | {mean[1]:.4f} | "
              f"{mean[1] / mean[0]:.1f}x | {mean[2]:.4f} | {mean[3]:.4f} | {mean[4]:.4f} | "
              f"{all(r[5] for r in rows)} ({len(rows)} steps) | {all(dense) if dense else '–'} ({len(dense)}) | "
              f"{load0:.1f} / {load1:.1f} |", flush=True)


if __name__ == "__main__":
    main()
