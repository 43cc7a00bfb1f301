"""lgpf-eval with sensed/5's keep (observation_kinds.KINDS["sensed_assigned"].keep) set to each value given, in
turn: the measurement that picks the keep sensed/5 declares. The rest of the command line is lgpf-eval's.

    python benchmarks/assigned_keep.py --keep 0.2 0.5 -- --robots 30 --episodes 20 --controllers imitation_assigned \\
        --world episode_steps=600 --shapes "the letter E" "a heart" "a star" "a circle" --gif-shape ""
"""
from __future__ import annotations

import argparse
import dataclasses
import sys

from lgpf_policy import evaluate
from lgpf_sim.world import observation_kinds


def main() -> None:
    argv = sys.argv[1:]
    own, rest = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--keep", type=float, nargs="+", required=True)
    args = p.parse_args(own)
    kind = observation_kinds.KINDS["sensed_assigned"]
    for keep in args.keep:
        observation_kinds.KINDS["sensed_assigned"] = dataclasses.replace(kind, keep=keep)
        print(f"## sensed/5 keep {keep:g}: lgpf-eval {' '.join(rest)}", flush=True)
        sys.argv = ["lgpf-eval", *rest]
        evaluate.main()
    observation_kinds.KINDS["sensed_assigned"] = kind


if __name__ == "__main__":
    main()
