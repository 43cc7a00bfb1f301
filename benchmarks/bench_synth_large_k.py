"""Synthesis at K = 300 and 1000 in the arena grown to the density of K = 30 (lgpf-eval
--density-robots 30: half-width 3.0 x sqrt(K / 30)): time per prompt and the judges' scores.

Per prompt and K: the median and minimum wall time of synthesize() over --repeats calls after one
warm-up call (the process's first call, which also loads what synthesis loads on first use, is
printed at the end), how it was drawn (outline: the strokes up to max_lanes thick; fill:
the silhouette filled, silhouette.fill_silhouette; lanes: as many lanes as it takes,
silhouette.legible_lanes), the goals' count, their smallest spacing in R and whether all lie inside
the arena, and the judges: a letter's score by the letter judge (quality.letters), a word's
lowest letter score (quality.beyond_outline.word_letter_scores), a closed shape's outline
coverage (fidelity() of the goals drawing its outline) and area coverage
(quality.beyond_outline.fill_fidelity). A refused prompt prints the start of its reason.

Run: python benchmarks/bench_synth_large_k.py [--robots 300 1000] [--repeats 5] [--alphabet]
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "lgpf_pattern_synth"))
import numpy as np  # noqa: E402

from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, synthesize  # noqa: E402
from lgpf_pattern_synth import synthesis  # noqa: E402
from lgpf_pattern_synth.geometry import min_pairwise_distance  # noqa: E402
from lgpf_pattern_synth.silhouette import closed_rings  # noqa: E402
from lgpf_pattern_synth.synth_eval import reference_strokes  # noqa: E402

DENSITY_ROBOTS = 30
TARGET_MS = 500   # issue 35: a letter, a word and a composed shape at K = 1000
PLURAL = {"letter": "letters", "word": "words", "composed": "composed shapes", "shape": "shapes"}
BASE_HALF_WIDTH = 3.0
PROMPTS = ["a heart", "a star", "a circle",
           "the letter T", "the letter R", "the letter E", "the letter A",
           "the word ROS", "the word OK", "the word HELLO",
           "a circle above a square", "three circles in a row", "a heart next to a star", "a tree next to a house"]
COMPOSED = ("a circle above a square", "three circles in a row", "a heart next to a star", "a tree next to a house")


def grown_half_width(k):
    """lgpf_sim's WorldConfig.for_robots(k, 30) half-width, the arena lgpf-eval --density-robots 30 uses."""
    from lgpf_sim.world.config import WorldConfig
    return WorldConfig(half_width=BASE_HALF_WIDTH).for_robots(k, DENSITY_ROBOTS).half_width


class DrawnAs:
    """Records how synthesize() drew its last prompt, by wrapping synthesis.beyond_outline."""

    def __init__(self):
        self.kind = "outline"
        self._inner = synthesis.beyond_outline
        synthesis.beyond_outline = self._call

    def _call(self, strokes, cfg, fill, *rest):
        goals, why = self._inner(strokes, cfg, fill, *rest)
        self.kind = "refused" if goals is None else ("fill" if fill and closed_rings(strokes) is not None else "lanes")
        return goals, why

    def reset(self):
        self.kind = "outline"


def judge(prompt, goals, recognizer):
    """(judge name, score text) for the prompt's goals."""
    from lgpf_pattern_synth.quality.beyond_outline import fill_fidelity, word_letter_scores
    words = prompt.split()
    if words[:2] == ["the", "letter"] and recognizer is not None:
        return "letter", f"{recognizer.score(goals, words[2]):.3f}"
    if words[:2] == ["the", "word"] and recognizer is not None:
        scores = word_letter_scores(goals, words[2], recognizer)
        return "letters (min)", f"{min(scores):.3f} ({' '.join(f'{s:.2f}' for s in scores)})"
    reference = reference_strokes(prompt)
    if reference is not None and closed_rings(reference) is not None:
        f = fill_fidelity(goals, reference)
        return "outline cov / area cov", f"{f.outline.coverage:.3f} / {f.area_coverage:.3f}"
    return "-", "-"


def alphabet(robots, recognizer):
    """Every letter and digit at each K: the letter judge's score (or why it is refused) and the
    time of one synthesize() call."""
    import string
    for k in robots:
        cfg = SynthConfig(robots=k, half_width=grown_half_width(k))
        print(f"K = {k}, half-width {cfg.half_width:.2f}: letter score (ms of one call)")
        cells, refused = [], []
        for c in string.ascii_uppercase + string.digits:
            prompt = f"the letter {c}" if c.isalpha() else f"the digit {c}"
            t0 = time.perf_counter()
            try:
                goals = synthesize(prompt, cfg)
            except ShapeDoesNotFit as exc:
                text = str(exc)
                refused.append(f"{c}: {text[text.find('; drawn') + 2:text.find(' (half_width')]}")
                continue
            ms = (time.perf_counter() - t0) * 1e3
            score = recognizer.score(goals, c) if recognizer is not None else float("nan")
            cells.append(f"{c} {score:.2f} ({ms:.0f})")
        for i in range(0, len(cells), 9):
            print("  " + "  ".join(f"{c:<15}" for c in cells[i:i + 9]))
        for line in refused:
            print(f"  refused {line}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", type=int, nargs="+", default=[300, 1000])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--prompts", nargs="+", default=PROMPTS)
    p.add_argument("--alphabet", action="store_true",
                   help="instead: every letter and digit once per K, its letter score and time (one call each)")
    args = p.parse_args(argv)
    try:
        from lgpf_pattern_synth.quality.letters import LetterRecognizer
        recognizer = LetterRecognizer()
    except Exception as exc:   # the optional OCR extra missing: no letter scores
        print(f"letter judge skipped: {exc}")
        recognizer = None
    if args.alphabet:
        return alphabet(args.robots, recognizer)
    drawn = DrawnAs()
    cold, slowest = None, {}
    print(f"builtin backend, arena grown to the density of K = {DENSITY_ROBOTS} (half-width {BASE_HALF_WIDTH} "
          f"x sqrt(K / {DENSITY_ROBOTS})), spacing >= 3R; {args.repeats} timed calls after one warm-up")
    header = (f"{'prompt':<26}{'K':>6}{'half-w':>8}{'median ms':>11}{'min ms':>8}  {'drawn as':<9}{'goals':>6}"
              f"{'min gap/R':>10}{'inside':>7}  judge")
    print(header)
    print("-" * (len(header) + 40))
    for k in args.robots:
        half_width = grown_half_width(k)
        cfg = SynthConfig(robots=k, half_width=half_width)
        for prompt in args.prompts:
            drawn.reset()
            t0 = time.perf_counter()
            try:
                goals = synthesize(prompt, cfg)
            except ShapeDoesNotFit as exc:
                text = str(exc)
                start = text.find("; drawn")   # what beyond the outline refused, else the outline's reason
                reason = text[start + 2:text.find(" (half_width")] if start >= 0 else text[:150]
                print(f"{prompt:<26}{k:>6}{half_width:>8.2f}{'refused':>11}{'':>8}  {drawn.kind:<9}  {reason}")
                continue
            first = (time.perf_counter() - t0) * 1e3
            cold = first if cold is None else cold
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                synthesize(prompt, cfg)
                times.append((time.perf_counter() - t0) * 1e3)
            gap = min_pairwise_distance(goals) / cfg.radius
            inside = bool(np.abs(goals).max() <= cfg.arena_limit + 1e-9)
            name, score = judge(prompt, goals, recognizer)
            kind = "letter" if prompt.startswith("the letter") else "word" if prompt.startswith("the word") else \
                "composed" if prompt in COMPOSED else "shape"
            slowest[(k, kind)] = max(slowest.get((k, kind), 0.0), statistics.median(times))
            print(f"{prompt:<26}{k:>6}{half_width:>8.2f}{statistics.median(times):>11.0f}{min(times):>8.0f}  "
                  f"{drawn.kind:<9}{len(goals):>6}{gap:>10.2f}{'yes' if inside else 'NO':>7}  {name} {score}")
    print(f"\nfirst call: the process's first synthesize() took {cold:.0f} ms (the modules it loads on first use included)")
    for (k, kind), ms in sorted(slowest.items()):
        print(f"slowest median, K = {k}, {PLURAL[kind]:<15}: {ms:4.0f} ms (target at K = 1000: < {TARGET_MS} ms)")


if __name__ == "__main__":
    main()
