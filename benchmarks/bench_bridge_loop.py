"""The bridge's cmd_vel path without ROS, faster than real time: the shipped actor's offsets through
lgpf_robot_bridge.core.BridgeCore (its follower, clearance brake and goal hold, the assist as configured)
to K unicycle bases (lgpf_sim.world.diff_drive.diff_drive_step, executing each command exactly), tracked
at --pose-rate Hz with Gaussian pose noise and a delay as options. The starts and goals are
bench_mujoco_bridge.py's for the same seed (test/mujoco_node.py's Poisson-disc starts and headings, the
offline synthesizer's goals), so a run that misses there can be replayed here in seconds and a change to
the follower screened over many seeds before the real-time benchmark.

Per run: when the shape formed (completion 1.0 of the true poses held --hold simulated s; '-' not within
--timeout), the closest two centres came (contact at 2R), and for a run that did not form, each robot off
every goal with its nearest neighbour's distance and how far it moved over the last 10 s (a robot standing
at 2R + clearance from a neighbour is held there by the clearance brake).

    python benchmarks/bench_bridge_loop.py [--seeds 0 1 2 3 4] [--prompts "a circle" "the letter E" "a heart"]
        [--noise 0 0.01] [--delay 0.075] [--assist false] [--bridge clearance=0.0 ...] [--checkpoint NAME]
"""
import argparse
import math
import statistics
import sys

import numpy as np

from lgpf_bringup.options import checkpoint_world
from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_robot_bridge.core import BridgeConfig, BridgeCore
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.diff_drive import diff_drive_step
from lgpf_sim.world.sampling import poisson_disc

from bench_mujoco_bridge import scenario_arguments

BASE_RADIUS = 0.15    # test/mujoco_world.BaseSpec.radius: the MuJoCo bases' starts are drawn with it
HALF_WIDTH = 3.0      # test/mujoco_node.py's --half-width default
DT = 0.01             # s: the bases' step and the bridge's tick (tick_rate 100 Hz)


def starts_of(seed: int, robots: int) -> np.ndarray:
    """test/mujoco_node.py's starts [K, 3] (x, y, yaw) for --start-seed seed."""
    rng = np.random.default_rng(seed)
    xy = poisson_disc(robots, 3.0 * BASE_RADIUS, HALF_WIDTH - 2 * BASE_RADIUS, rng)
    return np.concatenate([xy, rng.uniform(-np.pi, np.pi, robots)[:, None]], axis=1)


def one_run(actor, cfg: BridgeConfig, poses, goals, args, noise: float, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    core = BridgeCore(cfg)
    core.set_goals(goals)
    poses = np.array(poses, dtype=float)
    k, radius = len(poses), cfg.world.radius
    command, queue = np.zeros((k, 2)), []
    pose_every = max(1, int(round(1.0 / (args.pose_rate * DT))))
    policy_every = max(1, int(round(0.1 / DT)))    # the policy's 0.1 s step
    delay = args.delay if noise else 0.0
    closest, above, formed, history = math.inf, None, None, []
    for step in range(int(round(args.timeout / DT))):
        t = step * DT
        if step % pose_every == 0:
            queue.append((t + delay, t, poses[:, :2] + rng.normal(0.0, noise, (k, 2)), poses[:, 2].copy()))
        while queue and queue[0][0] <= t + 1e-9:
            _, stamp, xy, yaw = queue.pop(0)
            for i in range(k):
                core.on_pose(i, stamp, xy[i, 0], xy[i, 1], yaw[i])
        out = []
        if step % policy_every == 0:
            ids, obs = core.observations(t)
            if ids:
                for n, u in zip(ids, actor.offset(obs, None)):
                    out += core.on_offset(n, t, float(u[0]), float(u[1]))
        for c in out + core.tick(t):
            command[c.robot] = (c.linear, c.angular)
        poses = diff_drive_step(poses, command[:, 0], command[:, 1], DT)
        gaps = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
        closest = min(closest, float(gaps[np.triu_indices(k, 1)].min()))
        if step % policy_every == 0:
            history.append(poses[:, :2].copy())
        if (np.linalg.norm(poses[:, None, :2] - goals[None], axis=2).min(axis=0) < radius).all():
            above = t if above is None else above
            if t - above >= args.hold:
                formed = above
                break
        else:
            above = None
    run = {"formed": formed, "closest": closest, "stuck": []}
    if formed is None:
        distance = np.linalg.norm(poses[:, None, :2] - goals[None], axis=2)
        for i in np.flatnonzero(distance.min(axis=1) >= radius):
            others = np.delete(np.arange(k), i)
            near = np.linalg.norm(poses[others, :2] - poses[i, :2], axis=1)
            moved = float(np.linalg.norm(history[-1][i] - history[max(0, len(history) - 101)][i]))
            run["stuck"].append((int(i), int(others[np.argmin(near)]), float(near.min()), moved))
    return run


def value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    scenario_arguments(p, clock="simulated")
    p.add_argument("--pose-rate", type=float, default=30.0, help="Hz of tracked poses (test/mujoco_node.py's)")
    p.add_argument("--assist", type=value, default=False, help="the bridge's assist: false, true or a patience")
    p.add_argument("--checkpoint", default="", help="the actor (default: the shipped one for --robots); its "
                   "observation is the bridge's")
    p.add_argument("--bridge", nargs="*", default=[], metavar="NAME=VALUE",
                   help="more BridgeConfig fields (defaults: BridgeConfig's, mode cmd_vel)")
    args = p.parse_args(argv)
    extra = {name: value(text) for name, text in (item.split("=", 1) for item in args.bridge)}
    assist = {"assist": args.assist} if isinstance(args.assist, bool) else \
        {"assist": True, "assist_patience": float(args.assist)}
    checkpoint = args.checkpoint or default_checkpoint(args.robots)
    actor = load_actor(checkpoint)
    world = deployed_world(args.robots).replace(**checkpoint_world(checkpoint))   # the observation the actor reads
    cfg = BridgeConfig(robots=args.robots, mode="cmd_vel", world=world, **assist, **extra)
    actor.check_compatible(cfg.world)
    print(f"# BridgeCore (cmd_vel, {assist}{', ' + ', '.join(args.bridge) if args.bridge else ''}) -> unicycle "
          f"bases, actor {actor.spec.get('name', '?')}, K = {args.robots}, formed = completion 1.0 held "
          f"{args.hold:g} s within {args.timeout:g} simulated s; poses at {args.pose_rate:g} Hz", flush=True)
    print(f"{'prompt':14s} {'noise':>5s} {'seed':>4s} {'formed_s':>8s} {'closest':>7s}  stuck (robot, nearest, "
          f"its distance m, moved in the last 10 s m)", flush=True)
    touched = 0
    for noise in args.noise:
        for prompt in args.prompts:
            goals = np.asarray(synthesize(prompt, SynthConfig(robots=args.robots)), dtype=float)
            times = []
            for seed in args.seeds:
                run = one_run(actor, cfg, starts_of(seed, args.robots), goals, args, noise, seed)
                touched += run["closest"] < 2 * cfg.world.radius
                formed = "-" if run["formed"] is None else f"{run['formed']:.1f}"
                stuck = " ".join(f"({i}, {j}, {d:.3f}, {m:.3f})" for i, j, d, m in run["stuck"])
                print(f"{prompt:14s} {noise:5.3f} {seed:4d} {formed:>8s} {run['closest']:7.3f}  {stuck}", flush=True)
                if run["formed"] is not None:
                    times.append(run["formed"])
            print(f"# {prompt!r} noise {noise:g}: formed {len(times)}/{len(args.seeds)}"
                  + (f", median {statistics.median(times):.1f} s" if times else ""), flush=True)
    print(f"# runs with a pair closer than 2R = {2 * cfg.world.radius:g} m: {touched}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
