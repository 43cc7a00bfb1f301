"""The glyphs redrawn for robots (builtin_shapes._ROBOT_GLYPHS) against the font's own, K by K.

For every K and every letter and digit, the letter score (quality/letters.py) of the goals the
synthesizer draws from the font's glyph and from the glyph it draws now (the redrawn one where
there is one, else the same font glyph); then, per K, the symbols below 0.95 with each, and the
counts >= 0.95 over all K (cases that do not fit K are left out).

    python benchmarks/synth_robot_glyphs.py [--perturbed] [K ...]      (default 10 ... 20, 22, 25, 30, 35, 40)

--perturbed scores each case by the mean over nine pictures of the same goals, turned by -3, 0, +3
degrees and stretched in x by 0.96, 1, 1.04: a case that reads >= 0.95 in one picture and not in
its neighbours sits within what the judge moves by, not in the goals.
"""
import string

import numpy as np

from lgpf_pattern_synth import builtin_shapes
from lgpf_pattern_synth.config import SynthConfig
from lgpf_pattern_synth.errors import ShapeDoesNotFit
from lgpf_pattern_synth.quality.letters import LetterRecognizer
from lgpf_pattern_synth.synth_eval import shape_prompt
from lgpf_pattern_synth.synthesis import _goals_from_strokes

GLYPHS = string.ascii_uppercase + string.digits
TARGET = 0.95


TURNS_DEGREES = (-3.0, 0.0, 3.0)
STRETCHES = (0.96, 1.0, 1.04)


def perturbed(goals):
    """The goals turned by each of TURNS_DEGREES and stretched in x by each of STRETCHES."""
    out = []
    for degrees in TURNS_DEGREES:
        a = np.radians(degrees)
        turn = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        out.extend((goals * [stretch, 1.0]) @ turn.T for stretch in STRETCHES)
    return out


def score(recognizer, symbol, strokes, cfg, perturb=False):
    try:
        goals, _, _ = _goals_from_strokes(shape_prompt(symbol), strokes, cfg)
    except ShapeDoesNotFit:
        return None
    if perturb:
        return float(np.mean([recognizer.score(p, symbol) for p in perturbed(goals)]))
    return recognizer.score(goals, symbol)


def main(ks, perturb=False):
    recognizer = LetterRecognizer()
    redrawn = [g for g in GLYPHS if g in builtin_shapes._ROBOT_GLYPHS]   # the order the cells are made in
    print(f"redrawn: {' '.join(redrawn)}")
    print(f"{'K':>3}  " + "  ".join(f"{g:>11}" for g in redrawn) + "   (font -> now)")
    totals = {"font": [0, 0], "now": [0, 0]}
    below = []
    for k in ks:
        cfg = SynthConfig(robots=k)
        cells, low = [], {"font": [], "now": []}
        for g in GLYPHS:
            pair = {"font": score(recognizer, g, builtin_shapes.font_strokes(g), cfg, perturb),
                    "now": score(recognizer, g, builtin_shapes.text_strokes(g), cfg, perturb)}
            for key, s in pair.items():
                if s is None:
                    continue
                totals[key][1] += 1
                totals[key][0] += s >= TARGET
                if s < TARGET:
                    low[key].append(f"{g} {s:.2f}")
            if g in builtin_shapes._ROBOT_GLYPHS:
                cells.append("     -     " if pair["font"] is None else f"{pair['font']:.2f} > {pair['now']:.2f}")
        print(f"{k:>3}  " + "  ".join(cells), flush=True)
        below.append(f"K = {k}: font below {', '.join(low['font']) or '-'} | now below {', '.join(low['now']) or '-'}")
    print("\n".join(below))
    for key in ("font", "now"):
        hit, n = totals[key]
        print(f"{key}: {hit} of {n} (symbol, K) cases >= {TARGET}")


if __name__ == "__main__":
    import argparse
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("ks", nargs="*", type=int, help="the K to score (default 10 ... 20, 22, 25, 30, 35, 40)")
    parser.add_argument("--perturbed", action="store_true",
                        help="score the mean over the goals turned by +-3 degrees and stretched by +-4 %% in x")
    args = parser.parse_args()
    main(args.ks or list(range(10, 21)) + [22, 25, 30, 35, 40], args.perturbed)
