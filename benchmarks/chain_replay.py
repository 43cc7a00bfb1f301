"""Offline chain replay: the sim node's world (SimWorld, holonomic, the shield and the finishing assist
on) driven by a shipped policy through a chain of the soak's shapes, without ROS. Prints, per goal
set, the metrics SimWorld reports, the step at which completion first reached 0.95, and a digest of
the final positions, so two runs (before and after a change) can be compared line by line.

Run: python benchmarks/chain_replay.py                      # K = 30, the ten soak shapes, 600 steps each
     python benchmarks/chain_replay.py --robots 20 --steps 300 --no-shield --no-assist
"""
from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("lgpf_sim", "lgpf_policy", "lgpf_pattern_synth", "lgpf_ros"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from lgpf_pattern_synth import SynthConfig, synthesize  # noqa: E402
from lgpf_policy.checkpoint import default_checkpoint  # noqa: E402
from lgpf_policy.controllers import PolicyController  # noqa: E402
from lgpf_sim.safety.pipeline import SafetyPipeline  # noqa: E402
from lgpf_sim.world.config import WorldConfig  # noqa: E402
from lgpf_sim.world.sampling import poisson_disc  # noqa: E402
from lgpf_sim.node.sim_world import SimWorld  # noqa: E402

SHAPES = ["a circle", "the letter R", "a square", "a heart", "the letter E", "a star", "a triangle",
          "the letter L", "an ellipse", "the letter Z"]


def digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:16]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, default=30)
    p.add_argument("--steps", type=int, default=600, help="sim steps per goal set")
    p.add_argument("--seed", type=int, default=0, help="seed of the start positions and the policy's samples")
    p.add_argument("--no-shield", action="store_true")
    p.add_argument("--no-assist", action="store_true")
    ns = p.parse_args(argv)
    cfg = WorldConfig()
    K = ns.robots
    starts = poisson_disc(K, cfg.start_spacing, cfg.half_width - cfg.radius, np.random.default_rng(ns.seed))
    world = SimWorld(cfg, starts, safety=SafetyPipeline.build(cfg, shield=not ns.no_shield,
                                                             assist=None if ns.no_assist else 10.0))
    ctrl = PolicyController(default_checkpoint(K, "pic"), cfg, sample_seed=ns.seed)
    synth = SynthConfig(robots=K, half_width=cfg.half_width, radius=cfg.radius, backend="builtin")
    print(f"# chain replay: K={K}, {ns.steps} steps per goal set, shield {'off' if ns.no_shield else 'on'}, "
          f"assist {'off' if ns.no_assist else 'on'}, seed {ns.seed}")
    for shape in SHAPES:
        world.set_goals(np.asarray(synthesize(shape, synth), dtype=np.float64))
        reached = None
        for t in range(ns.steps):
            for i, u in enumerate(ctrl.act(world.pos, world.vel, world.goals, world.observations())):
                world.set_offset(i, u)
            world.step()
            if reached is None and world.completion() >= 0.95:
                reached = t
        m = world.metrics()
        print(f"{shape!r}: completion {m['completion']:.6f}, collisions {m['collisions']}, "
              f"inter_agent_distance {m['inter_agent_distance']:.6f}, time_to_formation {m['time_to_formation']}, "
              f"steps {m['steps']}, 0.95 at step {reached}, positions {digest(world.pos)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
