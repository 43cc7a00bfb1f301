"""Shape programs (the LLM's structured output mode): schema validation with readable errors,
rendering of every stroke type, and the synthesis path from a program to K goals."""
import json

import numpy as np
import pytest

pytest.importorskip("jsonschema")

from lgpf_pattern_synth import LLMReplyError, SynthConfig  # noqa: E402
from lgpf_pattern_synth.builtin_shapes import shape_strokes  # noqa: E402
from lgpf_pattern_synth.geometry import min_pairwise_distance  # noqa: E402
from lgpf_pattern_synth.shape_program import (EXAMPLES, PROGRAM_GRAMMAR, build_messages,  # noqa: E402
                                              parse_program, render_program, validate_program)
from lgpf_pattern_synth.synthesis import _goals_from_strokes  # noqa: E402


def program(*strokes):
    return {"target": "test", "strokes": list(strokes)}


def test_every_few_shot_example_is_a_valid_program():
    for name, strokes in EXAMPLES:
        validate_program({"target": name, "strokes": strokes})
        assert render_program({"strokes": strokes})


def test_a_letter_is_the_builtin_glyph_placed_and_scaled():
    strokes = render_program(program({"type": "shape", "name": "letter R", "center": [200, 300], "size": 100}))
    ref = shape_strokes("R")
    pts, ref_pts = np.concatenate(strokes), np.concatenate(ref)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    assert (hi - lo).max() == pytest.approx(100)
    np.testing.assert_allclose((lo + hi) / 2, [200, 300])
    # Same shape: the reference moved by the same similarity transform.
    rlo, rhi = ref_pts.min(axis=0), ref_pts.max(axis=0)
    scale = 100 / (rhi - rlo).max()
    np.testing.assert_allclose(pts, (ref_pts - (rlo + rhi) / 2) * scale + [200, 300], atol=1e-9)


def test_circle_polygon_arc_and_polyline():
    circle, = render_program(program({"type": "circle", "center": [256, 256], "radius": 100}))
    np.testing.assert_allclose(np.linalg.norm(circle - 256, axis=1), 100)
    np.testing.assert_allclose(circle[0], circle[-1])
    hexagon, = render_program(program({"type": "polygon", "center": [256, 256], "radius": 50, "sides": 6}))
    assert len(hexagon) == 7
    np.testing.assert_allclose(hexagon[0], [256, 206], atol=1e-9)     # a corner at the top (y down)
    smile, = render_program(program({"type": "arc", "center": [256, 256], "radius": 100, "start": 200, "end": 340}))
    assert (smile[:, 1] > 256).all()                                 # below the centre on the image
    np.testing.assert_allclose(smile[len(smile) // 2], [256, 356], atol=1e-9)
    line, = render_program(program({"type": "polyline", "points": [[0, 0], [10, 0], [10, 10]], "closed": True}))
    np.testing.assert_allclose(line, [[0, 0], [10, 0], [10, 10], [0, 0]])
    ellipse, = render_program(program({"type": "ellipse", "center": [256, 256], "rx": 200, "ry": 100}))
    np.testing.assert_allclose(np.ptp(ellipse, axis=0), [400, 200], atol=1e-6)


@pytest.mark.parametrize("bad, words", [
    ({"strokes": []}, "should be non-empty"),
    ({"shapes": [{"type": "circle"}]}, "'strokes' is a required property"),
    (program({"type": "blob", "center": [1, 2]}), "unknown stroke type 'blob'"),
    (program({"type": "circle", "center": [256, 256]}), "circle stroke: 'radius' is a required property"),
    (program({"type": "circle", "center": [256, 256], "radius": -3}), "circle stroke"),
    (program({"type": "shape", "name": "letter"}), "does not match"),
    (program({"type": "polygon", "center": [9, 9], "radius": 5, "sides": 2}), "less than the minimum"),
])
def test_invalid_programs_raise_readable_reply_errors(bad, words):
    with pytest.raises(LLMReplyError, match="does not match the schema") as info:
        validate_program(bad)
    assert words in str(info.value)


def test_a_reply_with_chatter_and_a_code_fence_parses():
    body = json.dumps(program({"type": "shape", "name": "heart", "center": [256, 256], "size": 300}))
    assert parse_program(f"Sure! Here it is:\n```json\n{body}\n```\nEnjoy.")["strokes"][0]["name"] == "heart"
    with pytest.raises(LLMReplyError, match="no JSON object"):
        parse_program("I cannot draw.")


def test_a_program_becomes_k_goals_at_the_spacing():
    cfg = SynthConfig(robots=20)
    strokes = render_program(program({"type": "shape", "name": "letter H", "center": [150, 256], "size": 300},
                                     {"type": "shape", "name": "letter I", "center": [360, 256], "size": 300}))
    goals, _, _ = _goals_from_strokes("the word HI", strokes, cfg)
    assert goals.shape == (20, 2) and min_pairwise_distance(goals) >= cfg.min_spacing - 1e-9
    assert np.abs(goals).max() <= cfg.arena_limit


def test_the_prompt_carries_the_examples_in_the_user_turn():
    system, user = build_messages("the letter E")
    assert system["role"] == "system" and '"strokes"' in system["content"]
    assert user["content"].endswith("Target shape: The letter E\nProgram:")
    assert user["content"].count("Target shape:") == len(EXAMPLES) + 1
    # The grammar's fixed text matches the JSON the examples are written in.
    assert '{\\"target\\": \\"' in PROGRAM_GRAMMAR and '\\"strokes\\": [' in PROGRAM_GRAMMAR
