"""Each glyph redrawn for robots (builtin_shapes._ROBOT_GLYPHS), against the font's and an earlier
drawing, on the K of synth_robot_glyphs.py: of those 16 cases, how many read >= 0.95 (the letter score,
quality/letters.py), plain, by the mean over nine pictures of the same goals (--perturbed there), and
with the glyph's vertices moved by up to JITTER_PX at random (a vertex shared by two strokes moved
once, so they still meet), the counts of JITTER_DRAWS such drawings: a drawing that gains cases
only at its exact coordinates sits in the judge's noise, not in its shape.

    python benchmarks/synth_glyph_redraws.py [SYMBOLS]     (default: every redrawn glyph, e.g. "MNQ")

"before": the drawing each glyph had before its latest redraw: at 79ce472 for C G L M 6, at d8a2546 for
N; none (the font's only) for the others.
"""
import sys

import numpy as np

from lgpf_pattern_synth import builtin_shapes
from lgpf_pattern_synth.config import SynthConfig
from lgpf_pattern_synth.quality.letters import LetterRecognizer

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from synth_robot_glyphs import TARGET, score  # noqa: E402

KS = list(range(10, 21)) + [22, 25, 30, 35, 40]
JITTER_PX = 2.0
JITTER_DRAWS = 5

BEFORE = {   # builtin_shapes._ROBOT_GLYPHS before the latest redraw (79ce472; N: d8a2546)
    "M": ([[104, 56], [104, 456]], [[104, 56], [256, 270]], [[408, 56], [256, 270]], [[408, 56], [408, 456]]),
    "C": ([[361, 94], [342, 75], [304, 56], [227, 56], [189, 75], [151, 113], [132, 151], [113, 208], [113, 304],
           [132, 361], [151, 399], [189, 437], [227, 456], [304, 456], [342, 437], [361, 418]],),
    "G": ([[380, 113], [342, 75], [304, 56], [227, 56], [189, 75], [151, 113], [132, 151], [113, 208], [113, 304],
           [132, 361], [151, 399], [189, 437], [227, 456], [304, 456], [342, 437], [380, 399], [399, 361],
           [399, 304]], [[304, 304], [399, 304]]),
    "L": ([[142, 56], [142, 456]], [[142, 456], [350, 456]]),
    "6": ([[323, 56], [180, 200], [132, 323], [151, 399], [189, 437], [246, 456], [266, 456], [323, 437],
           [361, 399], [380, 342], [380, 323], [361, 266], [323, 227], [266, 208], [246, 208], [189, 227],
           [151, 266], [132, 323]],),
    "N": ([[123, 56], [389, 456]], [[123, 56], [123, 456]], [[389, 56], [389, 456]]),
}


def counts(recognizer, symbol, strokes, rng):
    """(plain, perturbed, [jittered ...]) counts >= TARGET over KS of the glyph drawn as strokes (image
    frame, before fitting)."""
    old = builtin_shapes._ROBOT_GLYPHS.get(symbol)

    def over_ks(drawing, perturb=False):
        builtin_shapes._ROBOT_GLYPHS[symbol] = builtin_shapes._line_glyph(*drawing)
        cases = [score(recognizer, symbol, builtin_shapes.text_strokes(symbol), SynthConfig(robots=k), perturb)
                 for k in KS]
        return sum(s is not None and s >= TARGET for s in cases)
    try:
        base = [np.asarray(s, dtype=float) for s in strokes]
        jittered = []
        for _ in range(JITTER_DRAWS):
            moves = {}
            jittered.append(over_ks([np.array([p + moves.setdefault((round(p[0], 3), round(p[1], 3)),
                                                                    rng.uniform(-JITTER_PX, JITTER_PX, 2))
                                               for p in s]) for s in base]))
        return over_ks(base), over_ks(base, perturb=True), jittered
    finally:
        if old is None:
            builtin_shapes._ROBOT_GLYPHS.pop(symbol, None)
        else:
            builtin_shapes._ROBOT_GLYPHS[symbol] = old


def main(symbols):
    recognizer = LetterRecognizer()
    print(f"of {len(KS)} K (>= {TARGET}): plain / --perturbed / with the vertices moved <= {JITTER_PX} px "
          f"({JITTER_DRAWS} drawings: mean, each)")
    for symbol in symbols:
        font = [s for s in builtin_shapes.font_strokes(symbol)]
        drawings = [("font", font)]
        if symbol in BEFORE:
            drawings.append(("before", BEFORE[symbol]))
        drawings.append(("now", builtin_shapes._ROBOT_GLYPHS.get(symbol, font)))
        for name, strokes in drawings:
            plain, perturbed, jittered = counts(recognizer, symbol, strokes, np.random.default_rng(0))
            print(f"{symbol}  {name:6s}  {plain:2d} / {perturbed:2d} / {np.mean(jittered):4.1f} "
                  f"({' '.join(map(str, jittered))})", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0].startswith("-"):
        print(__doc__)
        sys.exit(0 if args[0] in ("-h", "--help") else 2)
    main(args[0] if args else "".join(builtin_shapes._ROBOT_GLYPHS))
