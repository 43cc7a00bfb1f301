"""Synthesis time per shape for the built-in backend at K = 10, 30, 100, 1000.

Each cell is the median and the minimum wall time of synthesize(prompt, cfg) over --repeats
calls (after the warm-up call that finds the arena), in milliseconds; on a shared machine the
minimum is the steadier figure. The arena grows with K where the default (half-width 3.0) is too
small for K robots at 3R spacing: the half-width used is the smallest of 3.0 * 1.25^n that fits,
printed next to the time.

Run: python benchmarks/bench_synth.py [--robots 10 30 100 1000] [--repeats 3]
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "lgpf_pattern_synth"))
from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, synthesize  # noqa: E402

PROMPTS = ["a circle", "a square", "a five-pointed star", "a heart", "a spiral", "an arrow",
           "the letter R", "the letter E", "the letter I", "the digit 8", "the word ROS",
           # composed in the shape language
           "two circles", "a circle inside a square", "a smiley face", "three triangles in a row"]


def arena_for(prompt, k):
    half_width = 3.0
    while True:
        try:
            synthesize(prompt, SynthConfig(robots=k, half_width=half_width))
            return half_width
        except ShapeDoesNotFit:
            half_width *= 1.25


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 30, 100, 1000])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--prompts", nargs="+", default=PROMPTS)
    args = p.parse_args(argv)
    header = f"{'shape':<22}" + "".join(f"{'K=' + str(k):>26}" for k in args.robots)
    print("builtin backend: median / min ms per synthesize() call (arena half-width used)")
    print(header)
    print("-" * len(header))
    for prompt in args.prompts:
        cells = []
        for k in args.robots:
            half_width = arena_for(prompt, k)
            cfg = SynthConfig(robots=k, half_width=half_width)
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                synthesize(prompt, cfg)
                times.append(time.perf_counter() - start)
            cells.append(f"{1000 * statistics.median(times):6.1f} /{1000 * min(times):6.1f} (hw {half_width:5.1f})")
        print(f"{prompt:<22}" + "".join(f"{c:>26}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
