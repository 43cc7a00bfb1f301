"""Two controllers of one lgpf-eval run compared episode by episode: the means to three decimals, and in how many
of the same episodes the second forms faster, as fast, or slower than the first.

lgpf-eval's tables round time to formation to 0.1 steps; a fine-tune that moves a few episodes by a step each needs
the paired count to be seen.

    python benchmarks/paired_episodes.py out/eval imitation_assigned imitation_pic
"""
import argparse
import collections
import csv
from pathlib import Path


def load(out_dir):
    """{(K, episode): {controller: row}} from an lgpf-eval --out folder's episodes.csv (the controller's name without
    lgpf-eval's '(deterministic)' or '+shield' marks)."""
    by = collections.defaultdict(dict)
    with open(Path(out_dir) / "episodes.csv") as f:
        for row in csv.DictReader(f):
            name = row["controller"].split("(")[0].split("+")[0]
            by[(int(row["robots"]), int(row["episode"]))][name] = row
    return by


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="an lgpf-eval --out folder")
    parser.add_argument("first", help="the controller compared against (e.g. the start of a fine-tune)")
    parser.add_argument("second")
    ns = parser.parse_args()
    by = load(ns.out)
    print(f"{ns.out}: {ns.second} against {ns.first} on the same episodes")
    print("| K | episodes | completion | collisions | time to formation | faster / same / slower |")
    print("| --- | --- | --- | --- | --- | --- |")
    for k in sorted({k for k, _ in by}):
        pairs = [(v[ns.first], v[ns.second]) for (kk, _), v in by.items() if kk == k and ns.first in v and ns.second in v]
        if not pairs:
            continue
        n = len(pairs)

        def mean(key, i):
            return sum(float(p[i][key]) for p in pairs) / n
        gap = [float(b["time_to_formation"]) - float(a["time_to_formation"]) for a, b in pairs]
        cells = [f"{mean(key, 0):.{d}f} -> {mean(key, 1):.{d}f}" for key, d in
                 (("completion", 4), ("collisions", 3), ("time_to_formation", 3))]
        print(f"| {k} | {n} | " + " | ".join(cells) +
              f" | {sum(g < 0 for g in gap)} / {sum(g == 0 for g in gap)} / {sum(g > 0 for g in gap)} |")


if __name__ == "__main__":
    main()
