"""Where a sensed/5 student collides and what its teacher would have done there.

Runs lgpf-eval's episodes (lgpf_policy.evaluate.episode_sets: the same seed, shapes and steps) with a sensed/5
actor, and beside it, on the student's own states, the assigned-goal ORCA teacher (lgpf_policy.assigned_orca,
keep as the actor's observation kind declares) labelling every step, as the DAgger's teacher did. For every contact
(a pair closer than 2 R) it prints the pair, the steps before it (distance, speeds, whether each robot sits on a goal,
its assigned goal's distance, the student's and the teacher's offsets), and per episode the student-teacher offset
error near other robots against far from them.

    python benchmarks/assigned_collisions.py --robots 30 --episodes 20 --steps 600 \
        --shapes "the letter E" "a heart" "a star" "a circle" --only 0 16 17 18
"""
from __future__ import annotations

import argparse

import numpy as np
from lgpf_policy.assigned_orca import AssignedGoalOrcaController
from lgpf_policy.checkpoint import load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_policy.evaluate import episode_sets
from lgpf_sim.world.config import WorldConfig
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.observation_kinds import kind_of
from scipy.spatial.distance import cdist


def run(actor, cfg, starts, goals, steps, keep, follow_teacher=()):
    """One episode with the student acting (robots in follow_teacher act as the teacher says); returns per-step
    arrays: pos [T+1, K, 2], vel, student u, teacher u [T, K, 2], teacher's goal index [T, K]."""
    student = PolicyController(actor, cfg)
    # the teacher senses as the actor does (the DAgger's world: sensed_claims at the actor's sensing radius)
    teacher = AssignedGoalOrcaController(cfg.replace(observation="sensed_claims",
                                                     sensing_radius=actor.spec["sensing_radius"]), keep=keep)
    pos = np.array(starts, dtype=np.float64)
    vel = np.zeros_like(pos)
    student.reset(pos.copy(), goals)
    teacher.reset(pos.copy(), goals)
    P, V, US, UT, G = [pos.copy()], [vel.copy()], [], [], []
    for _ in range(steps):
        us = student.act(pos.copy(), vel.copy(), goals, None)
        ut = np.clip(teacher.act(pos.copy(), vel.copy(), goals, None), -1, 1)
        u = us.copy()
        if len(follow_teacher):
            u[list(follow_teacher)] = ut[list(follow_teacher)]
        US.append(us)
        UT.append(ut)
        G.append(teacher.previous.copy())
        pos, vel = mpe_step(pos, vel, np.clip(u, -1, 1), cfg)
        P.append(pos.copy())
        V.append(vel.copy())
    return np.array(P), np.array(V), np.array(US), np.array(UT), np.array(G)


def contacts(P, radius):
    """[(step, i, j, distance)] for every pair closer than 2 R after a step."""
    out = []
    for t in range(1, len(P)):
        d = cdist(P[t], P[t])
        i, j = np.nonzero(np.triu(d < 2 * radius, 1))
        out += [(t, int(a), int(b), float(d[a, b])) for a, b in zip(i, j)]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--actor", default="imitation_assigned")
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--shapes", nargs="*", default=[])
    ap.add_argument("--only", type=int, nargs="*", default=None, help="episode indices to run (default: all)")
    ap.add_argument("--before", type=int, default=6, help="steps shown before each first contact of a pair")
    ap.add_argument("--swap", action="store_true", help="rerun each colliding episode with the pair following the "
                                                        "teacher, to see whether the teacher's offsets clear it")
    a = ap.parse_args(argv)
    actor = load_actor(a.actor)
    keep = kind_of(actor.observation).keep
    cfg = WorldConfig(episode_steps=a.steps)
    R = cfg.radius
    sets = episode_sets(a.robots, a.episodes, cfg, a.shapes, a.seed)
    print(f"# actor {a.actor} ({actor.observation}, keep {keep}), K = {a.robots}, {a.steps} steps, seed {a.seed}")
    totals = []
    for e, (label, starts, goals) in enumerate(sets):
        if a.only is not None and e not in a.only:
            continue
        P, V, US, UT, G = run(actor, cfg, starts, goals, a.steps, keep)
        hits = contacts(P, R)
        d = np.array([cdist(p, p) + np.eye(len(p)) * 1e9 for p in P[:-1]]).min(-1)     # [T, K] nearest other
        err = np.linalg.norm(US - UT, axis=-1)
        near = d < 4 * R
        speed = np.linalg.norm(V[:-1], axis=-1)
        moving = speed > 0.3
        on_goal = cdist(P[-1], goals).min(-1) < R
        first_formed = next((t for t in range(len(P)) if (cdist(goals, P[t]).min(-1) < R).all()), None)
        print(f"\n## episode {e} ({label}): {len(hits)} contact pair-steps, formed at step {first_formed}; "
              f"|u_student - u_teacher| mean {err.mean():.3f}, near (< 4 R) {err[near].mean():.3f} "
              f"({near.mean():.3f} of robot-steps), far {err[~near].mean():.3f}; moving (> 0.3) {err[moving].mean():.3f} "
              f"({moving.mean():.3f} of robot-steps), still {err[~moving].mean():.3f}; |u_student| mean "
              f"{np.linalg.norm(US, axis=-1).mean():.3f}, max {np.linalg.norm(US, axis=-1).max():.3f}; "
              f"|u_teacher| max {np.linalg.norm(UT, axis=-1).max():.3f}; on goal at the end {on_goal.sum()}")
        shared = np.array([[g >= 0 and (row == g).sum() > 1 for g in row] for row in G])   # [T, K]
        print(f"  robot-steps whose assigned goal another robot also has: {shared[moving].mean():.3f} of the moving, "
              f"{shared[~moving].mean():.3f} of the still")
        totals.append((len(hits), err[near].mean(), err[~near].mean(), err[moving].mean(), err[~moving].mean(),
                       moving.mean()))
        seen = set()
        for t, i, j, dist in hits:
            if (i, j) in seen:
                print(f"  step {t}: pair {i}-{j} still in contact, {dist / R:.2f} R")
                continue
            seen.add((i, j))
            print(f"  step {t}: pair {i}-{j} at {dist / R:.2f} R (formed {first_formed}); steps before it:")
            print("  | step | dist (R) | robot | speed | on a goal | its goal's dist (R) | goal | u student | "
                  "u teacher | |du| | sensed < 4 R |")
            print("  | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
            for s in range(max(0, t - a.before), t):
                dd = np.linalg.norm(P[s, i] - P[s, j]) / R
                for r in (i, j):
                    gi = G[s, r]
                    gd = np.linalg.norm(goals[gi] - P[s, r]) / R if gi >= 0 else float("nan")
                    seat = cdist(P[s, r:r + 1], goals).min() < R
                    nn = int((np.linalg.norm(P[s] - P[s, r], axis=-1) < 4 * R).sum() - 1)
                    print(f"  | {s} | {dd:.2f} | {r} | {np.linalg.norm(V[s, r]):.3f} | {seat} | {gd:.2f} | {gi} | "
                          f"({US[s, r, 0]:+.2f}, {US[s, r, 1]:+.2f}) | ({UT[s, r, 0]:+.2f}, {UT[s, r, 1]:+.2f}) | "
                          f"{np.linalg.norm(US[s, r] - UT[s, r]):.2f} | {nn} |")
            if a.swap:
                P2, *_ = run(actor, cfg, starts, goals, a.steps, keep, follow_teacher=(i, j))
                print(f"  the same episode with robots {i}, {j} following the teacher: "
                      f"{len(contacts(P2, R))} contact pair-steps")
    if totals:
        c = np.array(totals)
        print(f"\n# over {len(c)} episodes: {int(c[:, 0].sum())} contact pair-steps; |du| near {c[:, 1].mean():.3f}, "
              f"far {c[:, 2].mean():.3f}; moving {c[:, 3].mean():.3f} ({c[:, 5].mean():.3f} of robot-steps), still "
              f"{c[:, 4].mean():.3f}")


if __name__ == "__main__":
    main()
