"""The finishing assist's matching at large K: time and memory of one matching (lgpf_sim.safety.assist), dense
and sparse, on a synthesized shape in the arena at K = 30's density.

Two states per K: "late" (every goal seated but the `--empty` fraction nearest the goals' centroid, the star's
stranded interior; their robots waiting at their starts outside the shape), and "midway" (half the robots
seated, the other half at their starts). Each call is a fresh FinishingAssist (patience 0) and one apply, so
every call matches. Memory: the peak of Python's and numpy's allocations during the call (tracemalloc), which is
what the dense [rows, goals, seated] arrays grow. The dense path is run only while its cells stay under
--dense-max-cells.

    python benchmarks/bench_large_k_assist.py
    python benchmarks/bench_large_k_assist.py --robots 100 1000 --shape "a star"
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

for sub in ("lgpf_sim", "lgpf_policy", "lgpf_pattern_synth"):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src" / sub))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_large_k as b  # noqa: E402
from lgpf_policy.evaluate import shape_goal_sets  # noqa: E402
from lgpf_sim.safety.assist import FinishingAssist  # noqa: E402
from lgpf_sim.world.episodes import episode_sets  # noqa: E402


def states(k: int, shape: str, empty: float, seed: int = 0):
    """{name: (pos, goals)}: the late and the midway state of `shape` at K robots."""
    cfg = b.world(k)
    (_, starts, goals), = episode_sets(k, 1, cfg, seed, shape_goal_sets([shape], k, cfg))
    rng = np.random.default_rng(seed)
    order = np.argsort(np.linalg.norm(goals - goals.mean(axis=0), axis=1))
    late = goals + rng.normal(0, 0.2 * cfg.radius, goals.shape)
    hollow = order[:max(1, int(round(empty * k)))]
    # the interior's robots stand outside: the starts farthest from the centroid
    outside = np.argsort(-np.linalg.norm(starts - goals.mean(axis=0), axis=1))[:len(hollow)]
    late[hollow] = starts[outside]
    mid = starts.copy()
    half = rng.random(k) < 0.5
    mid[half] = goals[half] + rng.normal(0, 0.2 * cfg.radius, (int(half.sum()), 2))
    return cfg, {"late": (late, goals), "midway": (mid, goals)}


def one_call(cfg, pos, goals, dense: bool):
    """(wall ms, peak MB, assigned, dense cells) of one matching."""
    assist = FinishingAssist(cfg, patience=0.0, dense_cells=10 ** 15 if dense else 0)
    zero = np.zeros_like(pos)
    tracemalloc.start()
    start = time.perf_counter()
    assist.apply(pos, zero, goals, zero, 0.0)
    wall = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    seated = int(np.count_nonzero(np.min(np.linalg.norm(pos[:, None] - goals[None], axis=2), axis=1) < cfg.radius))
    return wall * 1e3, peak / 2 ** 20, int(assist.stats["assigned_now"]), len(pos) * len(goals) * seated


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[30, 100, 300, 1000])
    p.add_argument("--shape", default="a star")
    p.add_argument("--empty", type=float, default=0.04, help="late state: fraction of goals left empty")
    p.add_argument("--rounds", type=int, default=3, help="calls per row; the best is printed")
    p.add_argument("--dense-max-cells", type=float, default=3e7)
    a = p.parse_args(argv)
    print(f"# {a.shape!r}, arena at K = {b.DENSITY}'s density, late: {a.empty:.0%} of the goals (the innermost) empty; "
          f"best of {a.rounds} calls; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("| K | state | matching | cells (K x G x seated) | ms per call | peak MB | assigned |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for k in a.robots:
        cfg, by_name = states(k, a.shape, a.empty)
        for name, (pos, goals) in by_name.items():
            for dense in (True, False):
                cells = len(pos) * len(goals) * len(pos)
                if dense and cells > a.dense_max_cells:
                    print(f"| {k} | {name} | dense | ~{cells:.1e} | not run (over --dense-max-cells) | | |")
                    continue
                runs = [one_call(cfg, pos, goals, dense) for _ in range(a.rounds)]
                ms = min(r[0] for r in runs)
                mb = max(r[1] for r in runs)
                kind = "dense" if dense else "sparse"
                print(f"| {k} | {name} | {kind} | {runs[0][3]:.2e} | {ms:.1f} | {mb:.1f} | {runs[0][2]} |")
    print(f"# load average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
