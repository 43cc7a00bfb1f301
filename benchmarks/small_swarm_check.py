"""Small swarms with one actor: at each K, 20 random-goal episodes and 6 shape episodes (a square, a triangle, the
letter L), 600 steps, in the world the nodes run for K (deployed_world), the actor read with that world's sensing
radius; completion, episodes formed, time to formation (steps) and collisions, as printed in
benchmarks/results/eval_sensing_8m.txt.

    python benchmarks/small_swarm_check.py imitation_assigned_small 1 2 3 4 5 6
"""
import sys

import numpy as np
from lgpf_policy import evaluate
from lgpf_policy.checkpoint import load_actor
from lgpf_policy.controllers import PolicyController
from lgpf_sim.world.config import deployed_world
from lgpf_sim.world.controllers import run_episode

SHAPES = ["a square", "a triangle", "the letter L"]


def main(argv) -> int:
    checkpoint, counts = argv[0], [int(a) for a in argv[1:]]
    for robots in counts:
        cfg = deployed_world(robots).replace(episode_steps=600)
        actor = load_actor(checkpoint)
        actor.spec["sensing_radius"] = cfg.sensing_radius
        ctrl = PolicyController(actor, cfg)
        for shapes, episodes in (([], 20), (SHAPES, 6)):
            rows = [evaluate.score_episode(run_episode(ctrl, starts, goals, cfg), goals, cfg.radius)
                    for _, starts, goals in evaluate.episode_sets(robots, episodes, cfg, shapes, 29)]
            print(f"{checkpoint.split('/')[-1]} {robots} {'shapes' if shapes else 'random'} completion "
                  f"{np.mean([r['completion'] for r in rows]):.3f} formed {sum(r['completion'] == 1 for r in rows)} / "
                  f"{episodes} time {np.mean([r['time_to_formation'] for r in rows]):.1f} "
                  f"coll {np.mean([r['collisions'] for r in rows]):.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
