"""Synthesis time per shape for the built-in backend at K = 10, 30, 100, 1000.

Each cell is the median and the minimum wall time of synthesize(prompt, cfg) over --repeats
calls (after the warm-up call that finds the arena), in milliseconds; on a shared machine the
minimum is the steadier figure (--cpu: the process's CPU time instead, steadier still where
other jobs share the cores). The arena grows with K where the default (half-width 3.0) is too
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
           "two circles", "a circle inside a square", "a smiley face", "three triangles in a row",
           # where things go, counts, everyday objects
           "a small star to the right of a big moon", "a big triangle on top of a small circle",
           "six hearts in two rows", "a circle of five stars", "a sailboat", "a tree next to a house"]


def arena_for(prompt, k, steps=40, **cfg):
    half_width = 3.0
    for _ in range(steps):
        try:
            synthesize(prompt, SynthConfig(robots=k, half_width=half_width, **cfg))
            return half_width
        except ShapeDoesNotFit:
            half_width *= 1.25
    # A larger arena does not help (a part gets too few robots at this K): say so.
    synthesize(prompt, SynthConfig(robots=k, half_width=half_width, **cfg))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[10, 30, 100, 1000])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--prompts", nargs="+", default=PROMPTS)
    p.add_argument("--max-lanes", type=int, default=None,
                   help="the synthesizer's max_lanes (1: the arena grows until one lane holds K)")
    p.add_argument("--cpu", action="store_true", help="time by the process's CPU time, not the wall clock")
    args = p.parse_args(argv)
    clock = time.process_time if args.cpu else time.perf_counter
    extra = {} if args.max_lanes is None else {"max_lanes": args.max_lanes}
    header = f"{'shape':<22}" + "".join(f"{'K=' + str(k):>26}" for k in args.robots)
    print(f"builtin backend: median / min ms{' of CPU time' if args.cpu else ''} per synthesize() call "
          f"(arena half-width used)")
    print(header)
    print("-" * len(header))
    for prompt in args.prompts:
        cells = []
        for k in args.robots:
            half_width = arena_for(prompt, k, **extra)
            cfg = SynthConfig(robots=k, half_width=half_width, **extra)
            times = []
            for _ in range(args.repeats):
                start = clock()
                synthesize(prompt, cfg)
                times.append(clock() - start)
            cells.append(f"{1000 * statistics.median(times):6.1f} /{1000 * min(times):6.1f} (hw {half_width:5.1f})")
        print(f"{prompt:<22}" + "".join(f"{c:>26}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
