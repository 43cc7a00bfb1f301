"""Re-judges recorded program-mode answers through shape_program.check_answers_prompt, and prints
the drawing distances (quality.fidelity.outline_distance) the check's DRAWING_TOLERANCE is chosen
from. No LLM is run: the programs are the ones a recorded `lgpf-synth-eval --prompts --llm-modes
program` run drew (one per-prompt table of its results file).

    python benchmarks/program_check_rejudge.py [RESULTS_FILE [TABLE]]

RESULTS_FILE: default benchmarks/results/synth_eval_prompts_program.txt; TABLE: which of its
per-prompt tables (1 = the first; tables without a program column give no rows).

Per recorded program: its recorded status, the distance of its drawing to the built-in reading of
the prompt (- where the built-in cannot read it), and what the check says now (refused: which of
its checks refused it). Then hand-written
programs in two groups: the same shape as the built-in reading with what the prompt leaves open
changed (should pass), and something else (should be refused).
"""
import json
import os
import re
import sys

from lgpf_pattern_synth.errors import LLMReplyError, SynthesisError
from lgpf_pattern_synth.phrasing import parse_shape_prompt
from lgpf_pattern_synth.quality.fidelity import outline_distance
from lgpf_pattern_synth.shape_language import from_json, image_strokes
from lgpf_pattern_synth.shape_program import DRAWING_TOLERANCE, check_answers_prompt

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "synth_eval_prompts_program.txt")
ROW = re.compile(r"^(?P<prompt>.{34})(?P<status>right|wrong|refused|unjudged|no server)\s.*?(?P<program>\{.*\})\s*$")

# The same shape as the built-in reading; only what the prompt leaves open differs.
SAME = [
    ("an ellipse", {"draw": "ellipse", "aspect": 0.5}),
    ("an ellipse", {"draw": "ellipse", "aspect": 0.7}),
    ("a rectangle", {"draw": "rectangle", "aspect": 0.5}),
    ("a rhombus", {"draw": "polygon", "sides": 4, "scale": [0.6, 1]}),
    ("a circle", {"draw": "polygon", "sides": 24}),
    ("a heptagon", {"draw": "polygon", "sides": 7, "scale": 0.5, "at": [0.3, -0.2]}),
    ("an arrow pointing up", {"draw": "arrow", "rotate": 80}),
    ("an arrow pointing left", {"draw": "arrow", "mirror": "left-right"}),
    ("a zigzag", {"draw": "zigzag", "points": 6}),
    ("a zig zag", {"draw": "zigzag", "points": 5}),
    ("a crescent", {"draw": "arc", "start": 90, "end": 270}),
    ("two circles", {"union": [{"draw": "circle", "at": [-1, 0]}, {"draw": "circle", "at": [1.2, 0]}]}),
    ("two hearts side by side", {"union": [{"draw": "heart", "at": [-1, 0]}, {"draw": "heart", "at": [1, 0]}]}),
    ("a square around a star", {"union": [{"draw": "rectangle", "aspect": 1}, {"draw": "star", "scale": 0.6}]}),
    ("a square rotated 45 degrees", {"draw": "polygon", "sides": 4}),
    ("an upside-down heart", {"draw": "heart", "mirror": "up-down"}),
    ("a smiley face", {"union": [{"draw": "circle"}, {"draw": "dot", "at": [-0.4, 0.3]},
                                 {"draw": "dot", "at": [0.4, 0.3]},
                                 {"draw": "arc", "start": 200, "end": 340, "scale": 0.6}]}),
]
# Something else than the prompt reads as (what a weak model gets wrong), or the parts rearranged.
OTHER = [
    ("a heptagon", {"draw": "polygon", "sides": 6}),
    ("a heptagon", {"draw": "polygon", "sides": 8}),
    ("a pentagon", {"draw": "polygon", "sides": 6}),
    ("a pentagon", {"draw": "polygon", "sides": 4}),
    ("a hexagon", {"draw": "ellipse", "aspect": 1}),
    ("a seven-pointed star", {"draw": "star", "points": 6}),
    ("a star", {"draw": "star", "points": 6}),
    ("four circles in a row", {"row": [{"draw": "circle"}], "count": 3}),
    ("three triangles in a row", {"row": [{"draw": "polygon", "sides": 3}], "count": 2}),
    ("two circles", {"row": [{"draw": "circle"}], "count": 3}),
    ("a heart inside a circle", {"inside": {"draw": "circle"}, "of": {"draw": "heart"}}),
    ("a circle inside a square", {"inside": {"draw": "rectangle", "aspect": 1}, "of": {"draw": "circle"}}),
    ("a triangle", {"draw": "polygon", "sides": 3, "rotate": 10}),
    ("a heart", {"draw": "heart", "rotate": 15}),
    ("a wave", {"draw": "wave", "points": 4}),
    ("the letter R", {"draw": "text", "text": "R", "mirror": "left-right"}),
    ("a mirrored letter J", {"draw": "text", "text": "J"}),
    ("a half circle", {"draw": "arc", "start": 180, "end": 360}),
    ("a triangle rotated 90 degrees", {"draw": "polygon", "sides": 3, "rotate": -90}),
    ("a diamond", {"draw": "polygon", "sides": 4}),
    ("a circle next to a triangle", {"row": [{"draw": "polygon", "sides": 3}, {"draw": "circle"}]}),
    ("the word HI", {"row": [{"draw": "text", "text": "H"}, {"draw": "text", "text": "I"}]}),
]


def recorded_programs(path, table=1):
    """(prompt, recorded status, program JSON) of the table-th per-prompt table in the results file."""
    with open(path) as f:
        tables = f.read().split(": per prompt (")[1:]
    if not 1 <= table <= len(tables):
        raise SystemExit(f"{path} has {len(tables)} per-prompt tables, not table {table}")
    out = []
    for line in tables[table - 1].splitlines():
        m = ROW.match(line)
        if m:
            out.append((m["prompt"].strip(), m["status"], json.loads(m["program"])))
    return out


def distance_to_reading(prompt, node):
    try:
        expected = parse_shape_prompt(prompt)
    except SynthesisError:
        return None
    return outline_distance(image_strokes(from_json({"shape": node})), image_strokes(expected))


def verdict(prompt, node):
    """'accepted', or 'refused: <which check>' (the characters written, the primitives shared, the
    numbers of parts, sides or points, the drawing distance)."""
    try:
        check_answers_prompt(prompt, from_json({"target": prompt, "shape": node}))
    except LLMReplyError as exc:
        text = str(exc)
        which = ("characters" if "names no" in text else "primitives" if "asks for" in text else
                 "drawing" if "drawings differ" in text else "numbers")
        return f"refused: {which}", text
    return "accepted", ""


def line(prompt, node, status=""):
    d = distance_to_reading(prompt, node)
    now, why = verdict(prompt, node)
    cell = "-" if d is None else f"{d:.3f}"
    return now, d, f"{prompt[:33]:<34}{status:<10}{cell:>9}  {now:<21} {json.dumps(node)[:64]}"


def main(argv):
    path = argv[1] if len(argv) > 1 else RESULTS
    table = int(argv[2]) if len(argv) > 2 else 1
    rows = recorded_programs(path, table)
    print(f"# python benchmarks/program_check_rejudge.py {os.path.relpath(path)} {table}")
    print(f"# DRAWING_TOLERANCE = {DRAWING_TOLERANCE} (normalised Chamfer, fraction of the shape's size)\n")
    print(f"Recorded programs ({len(rows)} with a drawing), through the check now")
    print(f"{'prompt':<34}{'recorded':<10}{'distance':>9}  {'now':<21} program")
    counts = {}
    for prompt, status, node in rows:
        now, _, text = line(prompt, node, status)
        now = now.split(":")[0]
        counts[(status, now)] = counts.get((status, now), 0) + 1
        print(text)
    print()
    for status in ("right", "wrong", "unjudged"):
        total = sum(n for (s, _), n in counts.items() if s == status)
        if total:
            print(f"recorded {status:<9}: {total:2d}, now refused {counts.get((status, 'refused'), 0)}, "
                  f"accepted {counts.get((status, 'accepted'), 0)}")
    for title, group in (("Hand-written, the same shape (should be accepted)", SAME),
                         ("Hand-written, something else (should be refused)", OTHER)):
        print(f"\n{title}")
        results = [line(p, n) for p, n in group]
        for _, _, text in results:
            print(text)
        ds = [d for _, d, _ in results if d is not None]
        refused = sum(r[0].startswith("refused") for r in results)
        print(f"distances {min(ds):.3f} .. {max(ds):.3f}; accepted {len(results) - refused}, "
              f"refused {refused} of {len(results)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
