"""Where and when a controller (default: the shipped imitation_claims) collides at K = 1000 (or --robots) on a
synthesized shape (arena at K = 30's density, no shield): collision pair-steps (closer than 2R) per 30 s window,
split by whether each robot of the pair is seated (within R of a goal), and how far from the goals' centroid they
happen. --controller takes an lgpf-eval controller name, "teacher" (free_goal_orca as imitation_claims' DAgger
fitted it: margin 0.3, stall_margin 0, stall_turn -45) or a checkpoint path (.npz); --shield filters it through
the safety shield as lgpf-eval --shield does (with the vacancy walk; --no-walk leaves it out). At the end: the
goals left empty, and the robots off every goal, how far they are from the nearest empty goal and how fast they
move (standing still: held up, not searching).

    python benchmarks/k1000_collision_breakdown.py "a star" 3000
    python benchmarks/k1000_collision_breakdown.py "a star" 600 --robots 300 --controller teacher
"""
import argparse
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

import bench_large_k as b  # noqa: E402
from lgpf_policy.evaluate import SafeController, make_controller, shape_goal_sets  # noqa: E402
from lgpf_sim.world.array_backend import nearest_k, pairs_within  # noqa: E402
from lgpf_sim.world.dynamics import mpe_step  # noqa: E402
from lgpf_sim.world.episodes import episode_sets  # noqa: E402
from lgpf_sim.world.metrics import goals_covered  # noqa: E402
from lgpf_sim.safety.shield import SafetyShield  # noqa: E402
from lgpf_sim.world.observation import WorldObserver  # noqa: E402


def controller(name: str, k: int, cfg):
    """An lgpf-eval controller by name, the DAgger teacher ("teacher") or a checkpoint's actor (a .npz path)."""
    if name == "teacher":
        from lgpf_policy.imitation import make_teacher
        return make_teacher("free_goal_orca", cfg, margin=0.3, stall_margin=0.0, stall_turn=-45.0)
    if name.endswith(".npz"):
        return make_controller("imitation_claims", k, cfg, {"imitation_claims": name}, False)
    return make_controller(name, k, cfg, {}, False)


def main(shape: str, steps: int, k: int = 1000, name: str = "imitation_claims", seed: int = 0,
         shield: bool = False, shield_margin: float | None = None, goal_scale: float = 1.0, walk: bool = True) -> None:
    torch.set_num_threads(1)
    cfg = b.world(k).replace(episode_steps=steps)
    radius = cfg.radius
    (_, starts, goals), = episode_sets(k, 1, cfg, seed, shape_goal_sets([shape], k, cfg))
    goals = goals * goal_scale
    if np.abs(goals).max() > cfg.half_width - radius:
        raise SystemExit(f"--goal-scale {goal_scale} puts goals outside the arena (|x|, |y| <= {cfg.half_width - radius:.2f})")
    ctrl = controller(name, k, cfg)
    if shield:
        ctrl = SafeController(ctrl, cfg, True, None)
        if shield_margin is not None:
            ctrl.safety.shield = SafetyShield(cfg, margin=shield_margin * radius)
        ctrl.safety.walk = walk
    ctrl.reset(starts.copy(), goals.copy())
    observer = WorldObserver(cfg)
    pos, vel = starts.copy(), np.zeros_like(starts)
    window = int(round(30.0 / cfg.dt))
    counts, spots, total, near_goals = np.zeros(4, int), [], 0, 0
    spacing = nearest_k(goals, goals, 2)[1][:, 1] / radius
    print(f"{name}{'+shield' if shield else ''}, {shape!r}, K = {k}, seed {seed}, half-width {cfg.half_width:.2f}; "
          + (f"shield margin {ctrl.safety.shield.margin / radius:.2f} R; " if shield else "")
          + f"goal spacing (R) median {np.median(spacing):.2f}; per window: free-free, seated-free, seated-seated, all")
    u_nom = None
    for t in range(steps):
        obs = observer.observe(pos, vel, goals)
        if shield:   # the pipeline's steps one by one, to keep the command the shield was handed
            u_nom = np.asarray(ctrl.inner.act(pos.copy(), vel.copy(), goals, obs), np.float64)
            u = np.asarray(ctrl.safety.team(pos.copy(), vel.copy(), goals, u_nom, ctrl.steps * cfg.dt), np.float64)
            ctrl.steps += 1
        else:
            u = np.asarray(ctrl.act(pos.copy(), vel.copy(), goals, obs), np.float64)
        pos, vel = mpe_step(pos, vel, np.clip(u, -1, 1), cfg)
        i, j, _ = pairs_within(pos, 2 * radius, strict=True)
        if len(i):
            goal_dist = nearest_k(goals, pos, 1)[1][:, 0]
            seated = goal_dist < radius
            counts[:3] += np.bincount(seated[i].astype(int) + seated[j], minlength=3)
            counts[3] += len(i)
            near_goals += int(((goal_dist[i] < 3 * radius) & (goal_dist[j] < 3 * radius)).sum())
            total += len(i)
            spots.append(pos[i])
        if (t + 1) % window == 0:
            print(f"t = {(t + 1) * cfg.dt:5.0f} s  completion {goals_covered(pos, goals, radius).mean():.3f}  "
                  f"collisions {counts.tolist()}", flush=True)
            counts[:] = 0
    print(f"total {total} pair-steps, {near_goals} with both robots within 3R of a goal")
    if spots:
        centre = goals.mean(axis=0)
        q = np.quantile(np.linalg.norm(np.concatenate(spots) - centre, axis=1), [0.1, 0.5, 0.9])
        qg = np.quantile(np.linalg.norm(goals - centre, axis=1), [0.1, 0.5, 0.9])
        print(f"distance from the goals' centroid, 10/50/90 %: collisions {q.round(1).tolist()}, "
              f"goals {qg.round(1).tolist()}")
    empty_goals(pos, vel, goals, radius, u_nom, u)


def empty_goals(pos, vel, goals, radius, u_nom=None, u=None) -> None:
    """Prints the goals left empty and the robots off every goal: their distance (in R) to the nearest empty goal
    and their speed, and how many seated robots stand between (within R of the segment from robot to goal); with
    the shield (u_nom: the controller's last command, u: the shield's), how much of each one's command the shield
    let through and how near its nearest seated robot stands."""
    empty = ~goals_covered(pos, goals, radius)
    off = nearest_k(goals, pos, 1)[1][:, 0] >= radius
    centre = goals.mean(axis=0)
    print(f"end: {int(empty.sum())} goals empty, {int(off.sum())} robots off every goal")
    if not empty.any() or not off.any():
        return
    gap_goals, free = goals[empty], pos[off]
    idx, d = nearest_k(gap_goals, free, 1)
    d, idx = d[:, 0], idx[:, 0]
    speed = np.linalg.norm(vel[off], axis=1)
    seated = pos[~off]
    between = []
    for p, g in zip(free, gap_goals[idx]):
        seg = g - p
        t = np.clip(((seated - p) @ seg) / max(seg @ seg, 1e-12), 0, 1)
        between.append(int((np.linalg.norm(seated - (p + t[:, None] * seg), axis=1) < 2 * radius).sum()))
    print(f"empty goals' distance from the goals' centroid: {np.sort(np.linalg.norm(gap_goals - centre, axis=1)).round(1).tolist()}")
    print("robots off every goal: distance to the nearest empty goal (R), speed, seated robots within 2R of the "
          "straight path to it")
    if u_nom is not None:
        print("  ... and |command| before / after the shield, nearest seated robot (R)")
        nearest_seated = nearest_k(seated, free, 1)[1][:, 0] / radius if len(seated) else np.full(len(free), np.inf)
        before, after = np.linalg.norm(u_nom[off], axis=1), np.linalg.norm(u[off], axis=1)
    for order in np.argsort(d)[:30]:
        line = f"  {d[order] / radius:6.1f} R  speed {speed[order]:.3f}  {between[order]} in the way"
        if u_nom is not None:
            line += f"  |u| {before[order]:.2f} -> {after[order]:.2f}  seated at {nearest_seated[order]:.2f} R"
        print(line)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("shape")
    parser.add_argument("steps", type=int, nargs="?", default=3000)
    parser.add_argument("--robots", type=int, default=1000)
    parser.add_argument("--controller", default="imitation_claims")
    parser.add_argument("--seed", type=int, default=0, help="episode_sets seed (the start positions)")
    parser.add_argument("--shield", action="store_true")
    parser.add_argument("--shield-margin", type=float, default=None, help="the shield's margin in R (default 0.1)")
    parser.add_argument("--goal-scale", type=float, default=1.0, help="scale the goal set about the centre")
    parser.add_argument("--no-walk", action="store_true",
                        help="with --shield, leave the vacancy walk out (lgpf_sim.safety.vacancy; lgpf-eval --shield runs it)")
    a = parser.parse_args()
    main(a.shape, a.steps, a.robots, a.controller, a.seed, a.shield, a.shield_margin, a.goal_scale, not a.no_walk)
