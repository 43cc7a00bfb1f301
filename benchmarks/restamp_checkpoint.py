"""Ships a trained actor under a new name with another observation spec of the same layout, its weights unchanged.

An actor fitted on observations that one kind computes, while its run's config named an older kind of the same
slots (resume/imitation_assigned_wide: sensed/4's slots, the free-goal slot from the neighbourhood
assignment, which is sensed/5), declares the kind it read: the weights and obs_scale are copied as they are, the spec's
observation and obs_layout become the new kind's, and the sidecar's training record says where it came from.
Refuses kinds whose slots differ (the weights would read the wrong numbers).

    python benchmarks/restamp_checkpoint.py resume/imitation_assigned_wide/best.npz \
        sensed_assigned imitation_assigned
"""
from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
from lgpf_policy.checkpoint import CHECKPOINT_DIR, load_actor, load_training_info, resolve_checkpoint, save_actor
from lgpf_sim.world.observation_kinds import kind_of


def restamp(source: str, observation: str, name: str, out_dir: Path = CHECKPOINT_DIR) -> Path:
    """Writes out_dir/<name>.npz (+ .json, and the run's imitation.png as <name>_curve.png when there is one)."""
    actor = load_actor(source)
    old, new = kind_of(actor.observation), kind_of(observation)
    if old.parts != new.parts:
        raise SystemExit(f"{old.spec} and {new.spec} lay their observations out differently: not re-stamped")
    if (out_dir / f"{name}.npz").exists():
        raise SystemExit(f"{out_dir / name}.npz exists: pick a new name (shipped files are never replaced)")
    spec = dict(actor.spec, name=name, observation=new.spec, obs_layout=new.layout)
    training = dict(load_training_info(source).get("training", {}))
    training["restamped"] = (f"weights of {resolve_checkpoint(source)} ({actor.spec.get('name')}, declared "
                             f"{old.spec}) unchanged, spec {new.spec}: benchmarks/restamp_checkpoint.py")
    path = save_actor(out_dir / name, actor.weights(), spec, training)
    curve = resolve_checkpoint(source).parent / "imitation.png"
    if curve.exists():
        shutil.copyfile(curve, out_dir / f"{name}_curve.png")
    again = load_actor(path)
    for key, array in actor.weights().items():
        np.testing.assert_array_equal(again.weights()[key], array)
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("source", help="a checkpoint path or shipped name")
    p.add_argument("observation", help="the observation kind (or spec) it reads")
    p.add_argument("name", help="the new shipped name")
    args = p.parse_args()
    path = restamp(args.source, args.observation, args.name)
    print(path, json.dumps({k: load_actor(path).spec[k] for k in ("name", "observation", "sensing_radius")}))


if __name__ == "__main__":
    main()
