"""How much of the assigning actor's time to formation the neighbourhood assignment itself costs: the sensed/5
free-goal slot followed in a straight line at full speed (no avoidance: it collides) beside the shipped actor
and CAPT, on lgpf-eval's Table I episodes, for each sensing radius. If the slot alone takes as long as the actor,
the time goes into who goes where (robots re-assigned as their neighbourhoods change), not into the actor.

    python benchmarks/assignment_slot_time.py [--robots 10 20 30] [--episodes 30] [--sensing 4 6 8]

The actor runs with each sensing radius as given (its checkpoint's own radius set aside), so one actor is read
at every radius.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
from lgpf_policy.checkpoint import default_checkpoint, load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_policy.evaluate import episode_sets, make_controller, score_episode
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import Controller, run_episode
from lgpf_sim.world.observation_kinds import KINDS


class SlotStraight(Controller):
    """Full speed straight at the observation's free-goal slot (the assignment's goal), standing where it has none."""

    name = "slot, straight"

    def __init__(self, cfg, gain: float = 20.0):
        self.slots, self.gain = KINDS[cfg.observation].slots(cfg.k_nearest), gain

    def act(self, pos, vel, goals, obs):
        u = obs[:, self.slots["free_rel"]].astype(float) * self.gain
        norm = np.linalg.norm(u, axis=1, keepdims=True)
        return np.where(norm > 1.0, u / np.maximum(norm, 1e-9), u) * obs[:, self.slots["free_exists"]]


def mean_metrics(controller, sets, cfg) -> dict:
    rows = [score_episode(run_episode(controller, starts, goals, cfg), goals, cfg.radius) for _, starts, goals in sets]
    return {key: float(np.mean([row[key] for row in rows])) for key in rows[0]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 20, 30])
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--sensing", type=float, nargs="+", default=[4.0, 6.0, 8.0])
    p.add_argument("--seed", type=int, default=4242)
    ns = p.parse_args(argv)
    print(f"# lgpf-eval's episodes (seed {ns.seed}, {ns.episodes} per K, 75 steps); completion / collisions / time to "
          "formation (steps)")
    print("| K | sensing radius | slot, straight (no avoidance) | the shipped actor | capt |")
    print("| --- | --- | --- | --- | --- |")
    for robots in ns.robots:
        base = deployed_world(robots).replace(observation="sensed_assigned")
        sets = episode_sets(robots, ns.episodes, base, (), ns.seed)
        capt = mean_metrics(make_controller("capt", robots, base, {}, False), sets, base)
        for sensing in ns.sensing:
            cfg = base.replace(sensing_radius=sensing)
            actor = load_actor(default_checkpoint(robots, observation="sensed_assigned"))
            actor.spec["sensing_radius"] = sensing
            cells = [mean_metrics(c, sets, cfg) for c in (SlotStraight(cfg), PolicyController(actor, cfg))] + [capt]
            print(f"| {robots} | {sensing:g} | " + " | ".join(
                f"{m['completion']:.3f} / {m['collisions']:.2f} / {m['time_to_formation']:.1f}" for m in cells) + " |",
                flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
