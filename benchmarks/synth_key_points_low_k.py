"""Are the letters and digits that read below 0.95 at low K missing their key points? Prints, per
K, for every glyph below the target: its letter score, whether every key point (stroke end, corner
sharper than geometry.CORNER_DEGREES) is a goal, the spacing CV of its goals, and the recognizer's
likeliest readings; then the same scores for a variant resampler that places the key points first
and spreads the other goals evenly by arc length over the runs between them (each next goal to the
run with the longest gap), without the walk's widest spacing (the goals keep the minimum spacing).

    python benchmarks/synth_key_points_low_k.py [K ...]      (default 12 20)

The variant is an experiment here, not the synthesizer's resampler.
"""
import math
import string
import sys

import numpy as np

from lgpf_pattern_synth import geometry
from lgpf_pattern_synth.config import SynthConfig
from lgpf_pattern_synth.quality.fidelity import fidelity
from lgpf_pattern_synth.quality.letters import DIGITS, LETTERS, LetterRecognizer
from lgpf_pattern_synth.synth_eval import shape_prompt
from lgpf_pattern_synth.synthesis import synthesize_detailed

GLYPHS = string.ascii_uppercase + string.digits
TARGET = 0.95


def key_points_then_arc_length(stroke_list, k, min_spacing):
    """k goals: the distinct key points, then the rest spread by arc length over the runs between
    them; None where there are more key points than k or two goals come closer than min_spacing."""
    dense = geometry._densify(stroke_list, math.inf)
    allpts = np.concatenate(stroke_list)
    tol = 1e-6 * float(np.linalg.norm(allpts.max(0) - allpts.min(0)))
    keys = []
    for p in geometry.shape_anchors(stroke_list):
        if all(np.linalg.norm(p - q) > tol for q in keys):
            keys.append(p)
    keys = np.array(keys).reshape(-1, 2)
    if len(keys) > k:
        return None
    runs = []   # (stroke, start, end, loop)
    for s, (pts, arc) in enumerate(dense):
        if len(pts) < 2:
            continue
        length = arc[-1]
        bounds = geometry._arc_positions_on(pts, arc, keys, tol=1e-6 * max(1.0, length))
        if len(pts) > 2 and np.allclose(pts[0], pts[-1]):
            bounds = np.unique(np.where(bounds >= length - 1e-9, 0.0, bounds))
            if not len(bounds):
                runs.append((s, 0.0, length, True))
                continue
            bounds = np.concatenate([bounds, [bounds[0] + length]])
        runs += [(s, b0, b1, False) for b0, b1 in zip(bounds[:-1], bounds[1:]) if b1 > b0 + 1e-9]
    counts = [0] * len(runs)

    def gap(i):
        _, b0, b1, loop = runs[i]
        if loop:
            return (b1 - b0) / counts[i] if counts[i] else 2.0 * (b1 - b0)
        return (b1 - b0) / (counts[i] + 1)

    for _ in range(k - len(keys)):
        counts[max(range(len(runs)), key=gap)] += 1
    parts = [keys] + [geometry._run_targets(dense, s, b0, b1, n, loop)[1]
                      for (s, b0, b1, loop), n in zip(runs, counts) if n]
    goals = np.concatenate(parts)
    if len(goals) != k or geometry.min_pairwise_distance(goals) < min_spacing * (1 + 1e-8):
        return None
    return goals


def main(argv):
    ks = [int(a) for a in argv[1:]] or [12, 20]
    rec = LetterRecognizer()
    for k in ks:
        cfg = SynthConfig(robots=k)
        shipped, variant = {}, {}
        print(f"K = {k}: glyphs below {TARGET} with the shipped resampler")
        print(f"{'glyph':<7}{'score':>7}  {'key points kept':<17}{'spacing CV':>11}  readings")
        for g in GLYPHS:
            alphabet = DIGITS if g.isdigit() else LETTERS
            r = synthesize_detailed(shape_prompt(g), cfg)
            shipped[g] = rec.score(r.goals, g)
            strokes = geometry.image_to_world(r.strokes_image, cfg.half_width, cfg.margin)
            alt = key_points_then_arc_length(strokes, k, cfg.min_spacing)
            variant[g] = rec.score(alt, g) if alt is not None else None
            if shipped[g] < TARGET:
                anchors = geometry.shape_anchors(strokes)
                kept = (np.linalg.norm(anchors[:, None] - r.goals[None], axis=-1).min(axis=1) < 1e-6).all() \
                    if len(anchors) else True
                probs = rec.letter_probabilities(r.goals, alphabet=alphabet)
                top = sorted(probs.items(), key=lambda t: -t[1])[:3]
                cv = fidelity(r.goals, r.strokes_image).spacing_cv
                print(f"{g:<7}{shipped[g]:>7.3f}  {'all' if kept else 'NOT all':<17}{cv:>11.3f}  "
                      + ", ".join(f"{c} {p:.3f}" for c, p in top))
        for name, scores in (("shipped", shipped), ("key points + arc length", variant)):
            for group, glyphs in (("letters", string.ascii_uppercase), ("digits", string.digits)):
                ok = [g for g in glyphs if scores[g] is not None and scores[g] >= TARGET]
                below = ", ".join(f"{g} {scores[g]:.3f}" if scores[g] is not None else f"{g} (none)"
                                  for g in glyphs if g not in ok)
                print(f"K = {k}, {name}: {len(ok)}/{len(glyphs)} {group} >= {TARGET}" + (f"; below: {below}" if below else ""))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
