"""Where a controller's time to formation goes beside CAPT's, on lgpf-eval's Table I episodes: the goal covered
last, the robot that covers it, whether CAPT sends the same robot there, how far that robot travels, and how it
arrives: the steps until it is within 0.5 m of that goal, and from there until it covers it (CAPT's columns: its
robot on the same goal).

    python benchmarks/last_robot_time.py [--robots 10 20 30] [--episodes 30] [--controllers imitation_assigned capt]

If both send the same robot on the same straight line and only the arrival differs, the time is in how the
robot brakes, not in who goes where nor in detours.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
from lgpf_policy.evaluate import episode_sets, make_controller
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import run_episode
from lgpf_sim.world.metrics import time_to_formation


def arrival(trajectory, starts, goals, cfg, goal: int | None = None) -> dict:
    """The step every goal is covered (formed, lgpf_sim.world.metrics' time to formation: 0-based, T never), the goal first covered last in trajectory [T, K, 2]
    (or the given goal) and how the robot covering it got there: the step it covers it, its path and straight
    line, the steps until it is within NEAR m of it, and from there until it covers it."""
    dist = np.linalg.norm(trajectory[:, :, None] - goals[None, None], axis=-1)          # [T, K, G]
    covered = dist.min(axis=1) < cfg.radius                                              # [T, G]
    first = np.where(covered.any(axis=0), covered.argmax(axis=0), len(trajectory))       # per goal
    goal = int(first.argmax()) if goal is None else goal
    covers = int(first[goal])
    robot = int(dist[min(covers, len(trajectory) - 1), :, goal].argmin())
    path = np.vstack([starts[robot:robot + 1], trajectory[:covers + 1, robot]])
    near = int(np.argmax(np.linalg.norm(path - goals[goal], axis=1) < NEAR))
    return {"formed": time_to_formation(trajectory, goals, cfg.radius), "covers": covers, "robot": robot, "goal": goal,
            "straight": float(np.linalg.norm(goals[goal] - starts[robot])),
            "path": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()), "to_near": near,
            "near_to_covered": covers - near}


NEAR = 0.5      # m: about where arrival_velocity's braking begins at full speed


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--controllers", nargs=2, default=["imitation_assigned", "capt"], metavar=("CONTROLLER", "BASELINE"))
    p.add_argument("--seed", type=int, default=4242)
    ns = p.parse_args(argv)
    name, base_name = ns.controllers
    print(f"# lgpf-eval's episodes (seed {ns.seed}, {ns.episodes} per K, 75 steps), episodes that formed in both; "
          f"{name} / {base_name}, means; the goal: the one {name} covers last")
    print(f"| K | formed (steps) | the last goal first covered (steps) | same robot on it | its path (m) | its straight line (m) | steps to {NEAR} m from it "
          "| then steps to cover it |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for robots in ns.robots:
        cfg = deployed_world(robots)
        sets = episode_sets(robots, ns.episodes, cfg, (), ns.seed)
        ctrl, base = (make_controller(n, robots, cfg, {}, False) for n in (name, base_name))
        rows = []
        for _, starts, goals in sets:
            a = arrival(run_episode(ctrl, starts, goals, cfg), starts, goals, cfg)
            b = arrival(run_episode(base, starts, goals, cfg), starts, goals, cfg, goal=a["goal"])
            if a["formed"] < cfg.episode_steps and b["formed"] < cfg.episode_steps:
                rows.append((a, b))

        def mean(key, i):
            return float(np.mean([r[i][key] for r in rows]))
        same = np.mean([a["robot"] == b["robot"] for a, b in rows])
        print(f"| {robots} ({len(rows)} ep) | {mean('formed', 0):.1f} / {mean('formed', 1):.1f} | "
              f"{mean('covers', 0):.1f} / {mean('covers', 1):.1f} | {same:.2f} | "
              f"{mean('path', 0):.2f} / {mean('path', 1):.2f} | {mean('straight', 0):.2f} / {mean('straight', 1):.2f} | "
              f"{mean('to_near', 0):.1f} / {mean('to_near', 1):.1f} | "
              f"{mean('near_to_covered', 0):.1f} / {mean('near_to_covered', 1):.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
