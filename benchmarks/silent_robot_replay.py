"""A re-planned shape with a silent robot, replayed offline from a multihost test's events file.

test_multihost's link-cut test cuts robot 3's host off; the base re-plans the shape for the nine others, and robot
3 stands where its bridge halted it, still tracked. This replays that goal set from the poses the probe recorded
(every START s after the re-plan), robot 3 standing, the others driven by the shipped actor (holonomic, MPE steps)
for STEPS steps: once with robot 3 counted in every robot's neighbourhood assignment, once left out of it (members,
what the bridge and the sim node now pass for a silent robot). Prints the goals covered at the end.

    python benchmarks/silent_robot_replay.py EVENTS.jsonl [--silent 3] [--steps 1200] [--starts 40 44 ...]
"""
import argparse
import json

import numpy as np

from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.dynamics import mpe_step
from lgpf_sim.world.observation import WorldObserver


def covered_after(poses, goals, silent, members, steps):
    world = deployed_world(len(poses))
    actor, observer = load_actor(default_checkpoint(len(poses))), WorldObserver(world)
    pos, vel = np.array(poses, dtype=float), np.zeros((len(poses), 2))
    for _ in range(steps):
        u = actor.offset(observer.observe(pos, vel, goals, members=members)).astype(np.float64)
        u[silent] = 0.0
        pos, vel = mpe_step(pos, vel, u, world)
    return int(sum(np.hypot(*(pos - g).T).min() < world.radius for g in goals))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("events")
    ap.add_argument("--silent", type=int, default=3)
    ap.add_argument("--steps", type=int, default=1200)
    ap.add_argument("--starts", type=float, nargs="+", default=[40, 44, 48, 50, 52, 56, 60, 70])
    a = ap.parse_args()
    events = [json.loads(line) for line in open(a.events)]
    poses = [e for e in events if e["kind"] == "poses"]
    # the re-plan: the first goal set with fewer goals than robots
    replan = next(e for e in events if e["kind"] == "goals" and len(e["goals"]) < len(poses[-1]["poses"]))
    goals = np.array(replan["goals"])
    print(f"re-plan: {len(goals)} goals for {len(poses[-1]['poses'])} robots, robot {a.silent} silent; "
          f"{a.steps} steps of the shipped actor from each start")
    print("start_s  counted_in  left_out")
    for start in a.starts:
        at = next(e for e in poses if e["t"] > replan["t"] + start and all(p is not None for p in e["poses"]))
        planned = np.ones(len(at["poses"]), bool)
        planned[a.silent] = False
        counted = covered_after(at["poses"], goals, a.silent, None, a.steps)
        left = covered_after(at["poses"], goals, a.silent, planned, a.steps)
        print(f"{start:7.1f}  {counted:>4}/{len(goals)}     {left:>4}/{len(goals)}")


if __name__ == "__main__":
    main()
