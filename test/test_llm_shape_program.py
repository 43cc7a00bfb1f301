"""Shape programs (the LLM's program mode) are the shape language the built-in parser writes:
schema validation with readable errors, one executor, the prompt check that catches a program
ignoring the prompt, and the path from a program to K goals."""
import json

import numpy as np
import pytest

pytest.importorskip("jsonschema")

from lgpf_pattern_synth import LLMReplyError, SynthConfig, SynthesisError  # noqa: E402
from lgpf_pattern_synth.builtin_shapes import shape_strokes  # noqa: E402
from lgpf_pattern_synth.geometry import min_pairwise_distance  # noqa: E402
from lgpf_pattern_synth.image_frame import IMAGE_SIZE  # noqa: E402
from lgpf_pattern_synth.phrasing import parse_shape_prompt  # noqa: E402
from lgpf_pattern_synth.shape_language import (PROGRAM_GRAMMAR, Group, Primitive, from_json,  # noqa: E402
                                               image_strokes, to_json)
from lgpf_pattern_synth.shape_program import (EXAMPLES, build_messages, check_answers_prompt,  # noqa: E402
                                              parse_program, prompt_characters, request_program,
                                              validate_program)
from lgpf_pattern_synth.synthesis import program_result  # noqa: E402

from helpers import scripted_llm  # noqa: E402

TEN = ["a diamond", "two circles", "a circle and a square", "a square rotated 45 degrees", "a smiley face",
       "a crescent", "a zigzag", "a wave", "an arrow pointing left", "three triangles in a row"]


def program(node):
    return {"target": "test", "shape": node}


def test_every_few_shot_example_is_a_valid_program_that_draws():
    for name, node in EXAMPLES:
        p = validate_program({"target": name, "shape": node})
        assert image_strokes(p)


@pytest.mark.parametrize("prompt", TEN + ["the letter R", "the word HI", "a small heart", "a circle inside a square",
                                          "a mirrored letter R", "a row of four stars"])
def test_what_the_parser_writes_is_a_valid_program_executed_by_the_same_code(prompt):
    parsed = parse_shape_prompt(prompt)
    data = json.loads(json.dumps(to_json(parsed)))
    again = validate_program(data)          # the LLM's schema accepts what the parser writes
    assert again == parsed
    for a, b in zip(image_strokes(again), image_strokes(parsed)):
        np.testing.assert_array_equal(a, b)


def test_a_text_node_is_the_builtin_glyph():
    strokes = image_strokes(from_json(program({"draw": "text", "text": "R"})))
    pts, ref = np.concatenate(strokes), np.concatenate(shape_strokes("R"))
    np.testing.assert_allclose(pts, ref, atol=1e-9)   # both fitted the same way into the image


def test_transforms_and_groups_place_the_parts():
    row = np.concatenate(image_strokes(from_json(program({"row": [{"draw": "circle"}], "count": 3}))))
    assert np.ptp(row[:, 0]) > 2.5 * np.ptp(row[:, 1])
    inside = image_strokes(from_json(program({"inside": {"draw": "circle"}, "of": {"draw": "rectangle", "aspect": 1}})))
    square, circle = inside
    assert np.ptp(circle[:, 0]) == pytest.approx(0.5 * np.ptp(square[:, 0]))
    turned, = image_strokes(from_json(program({"draw": "polygon", "sides": 4, "rotate": 45})))
    upright, = image_strokes(from_json(program({"draw": "rectangle", "aspect": 1})))
    # A diamond turned by 45 degrees is the upright square (the same corners, fitted alike).
    assert sorted(map(tuple, np.round(turned[:-1], 6))) == sorted(map(tuple, np.round(upright[:-1], 6)))
    left, = image_strokes(from_json(program({"draw": "text", "text": "L", "mirror": "left-right"})))[:1]
    right, = image_strokes(from_json(program({"draw": "text", "text": "L"})))[:1]
    np.testing.assert_allclose(left[:, 0], IMAGE_SIZE - right[:, 0], atol=1e-9)


@pytest.mark.parametrize("bad, words", [
    ({"shape": {"row": []}}, "should be non-empty"),
    ({"shapes": {"draw": "circle"}}, "'shape' is a required property"),
    (program({"draw": "blob"}), "unknown primitive 'blob'"),
    (program({"draw": "circle", "sides": 5}), "a circle takes no sides"),
    (program({"draw": "polygon", "sides": 2}), "a polygon has 3 to 24 sides, got 2"),
    (program({"draw": "circle", "scale": -1}), "the schema"),
    (program({"inside": {"draw": "circle"}}), "'of' is a required property"),
    (program({"draw": "text", "text": "É"}), "the font has no glyph"),
])
def test_invalid_programs_raise_readable_reply_errors(bad, words):
    with pytest.raises(LLMReplyError) as info:
        p = validate_program(bad)
        image_strokes(p)
    assert words in str(info.value)


def test_a_reply_with_chatter_and_a_code_fence_parses():
    body = json.dumps(program({"draw": "heart"}))
    assert parse_program(f"Sure! Here it is:\n```json\n{body}\n```\nEnjoy.").shape == Primitive("heart")
    with pytest.raises(LLMReplyError, match="no JSON object"):
        parse_program("I cannot draw.")


@pytest.mark.parametrize("prompt, node", [
    ("a circle", {"draw": "text", "text": "A"}),           # the example copied for anything
    ("A dog", {"draw": "text", "text": "A"}),
    ("an arrow", {"union": [{"draw": "line"}, {"draw": "text", "text": "A"}]}),
    ("the letter R", {"draw": "text", "text": "B"}),
    ("the word HI", {"draw": "text", "text": "HA"}),
    ("the word NO", {"draw": "circle"}),                   # what the 270M model answered
    ("two hearts side by side", {"draw": "circle", "mirror": "left-right"}),
    ("a lozenge", {"draw": "circle"}),
])
def test_a_program_that_ignores_the_prompt_is_caught(prompt, node):
    with pytest.raises(LLMReplyError, match="does not answer the prompt"):
        check_answers_prompt(prompt, from_json(program(node)))


@pytest.mark.parametrize("prompt, node", [
    ("the letter R", {"draw": "text", "text": "R"}),
    ("a sign saying HI", {"row": [{"draw": "text", "text": "H"}, {"draw": "text", "text": "I"}]}),
    ("a dog", {"union": [{"draw": "ellipse"}, {"draw": "circle", "at": [1, 0.5], "scale": 0.4}]}),
    ("a sign that says STOP", {"draw": "text", "text": "STOP"}),
    ("the number twelve", {"draw": "text", "text": "12"}),
    ("a diamond", {"draw": "polygon", "sides": 4, "scale": [0.6, 1]}),
    ("two hearts side by side", {"union": [{"draw": "heart", "at": [-1, 0]}, {"draw": "heart", "at": [1, 0]}]}),
])
def test_a_program_that_answers_the_prompt_passes(prompt, node):
    check_answers_prompt(prompt, from_json(program(node)))


# What the bundled 270M model drew for the held-out prompt a heptagon (benchmarks/results/synth_eval_prompts_program.txt;
# the held-out prompts themselves are not used in tests, test_synth_prompt_eval.py).
HEPTAGON_AS_4_GON = {"draw": "polygon", "sides": 4, "scale": 0.7, "at": [0.0, 0.7]}


def test_a_program_drawing_something_else_than_the_builtin_reading_is_refused():
    with pytest.raises(LLMReplyError) as caught:
        check_answers_prompt("draw a heptagon", from_json(program(HEPTAGON_AS_4_GON)))
    message = str(caught.value)
    # It names what the program drew and what the prompt reads as.
    assert '"sides": 4' in message and '"sides": 7' in message and "does not answer the prompt" in message
    for prompt, node in [("a triangle rotated 45 degrees", {"draw": "polygon", "sides": 3}),
                         ("a pentagon inside a circle", {"draw": "circle"}),
                         ("a heart rotated 180 degrees", {"draw": "heart"}),
                         ("an upside down star", {"draw": "star", "points": 5})]:
        with pytest.raises(LLMReplyError, match="reads as"):
            check_answers_prompt(prompt, from_json(program(node)))


@pytest.mark.parametrize("prompt, node, says", [
    ("draw a heptagon", {"draw": "polygon", "sides": 6}, "(polygon sides 6), but 'draw a heptagon' reads as"),
    ("a six-pointed star", {"draw": "star", "points": 8, "rotate": 10}, "star points 8"),
    ("five circles in a row", {"row": [{"draw": "circle"}], "count": 3}, "(3 circle(s)), but"),
    ("a star inside a circle", {"union": [{"draw": "circle"}, {"draw": "circle"}, {"draw": "star"}]}, "2 circle(s)"),
])
def test_a_program_drawing_a_different_number_is_refused(prompt, node, says):
    # Too close in outline for the drawing comparison (a hexagon is 0.027 from a heptagon), but
    # the prompt pins the number.
    with pytest.raises(LLMReplyError, match="does not answer the prompt") as caught:
        check_answers_prompt(prompt, from_json(program(node)))
    assert says in str(caught.value)


@pytest.mark.parametrize("prompt, node", [
    ("draw a heptagon", {"draw": "polygon", "sides": 7}),
    ("draw a heptagon", {"draw": "polygon", "sides": 7, "scale": 0.5, "at": [0.3, -0.2]}),   # size, place
    ("an ellipse", {"draw": "ellipse", "aspect": 0.5}),        # what the prompt leaves open
    ("a rectangle", {"draw": "rectangle", "aspect": 0.5}),
    ("two hearts side by side", {"union": [{"draw": "heart", "at": [-1, 0]}, {"draw": "heart", "at": [1, 0]}]}),
    ("a triangle rotated 45 degrees", {"draw": "polygon", "sides": 3, "rotate": 45}),
])
def test_a_program_drawing_the_builtin_reading_is_accepted(prompt, node):
    assert check_answers_prompt(prompt, from_json(program(node))).shape == from_json(program(node)).shape


def test_a_prompt_the_builtin_cannot_read_is_not_compared():
    with pytest.raises(SynthesisError):
        parse_shape_prompt("a giraffe")
    for node in ({"draw": "circle"}, HEPTAGON_AS_4_GON, {"union": [{"draw": "ellipse"}, {"draw": "line"}]}):
        check_answers_prompt("a giraffe", from_json(program(node)))


def test_request_program_re_asks_with_the_reading_then_refuses():
    wrong = json.dumps(program(HEPTAGON_AS_4_GON))
    client = scripted_llm(wrong, json.dumps(program({"draw": "polygon", "sides": 7})))
    assert request_program("draw a heptagon", client, structured="none").shape == Primitive("polygon", 7)
    assert '"sides": 7' in client.asked[1][-1]["content"]     # the re-ask says what the prompt reads as
    with pytest.raises(LLMReplyError, match="no usable shape program .* reads as"):
        request_program("draw a heptagon", scripted_llm(wrong, wrong), structured="none")


def test_prompt_characters():
    assert prompt_characters("a circle") == set()
    assert prompt_characters("A house with the letter Q on it") == {"Q"}
    assert prompt_characters("the word ros") == {"R", "O", "S"}


def test_a_program_becomes_k_goals_at_the_spacing():
    cfg = SynthConfig(robots=20)
    p = from_json(program({"row": [{"draw": "text", "text": "H"}, {"draw": "text", "text": "I"}]}))
    goals = program_result("the word HI", p, cfg, "openai").goals
    assert goals.shape == (20, 2) and min_pairwise_distance(goals) >= cfg.min_spacing - 1e-9
    assert np.abs(goals).max() <= cfg.arena_limit


def test_the_prompt_carries_the_examples_in_the_user_turn():
    system, user = build_messages("the letter E")
    assert system["role"] == "system" and '"shape"' in system["content"]
    assert user["content"].endswith("Target shape: The letter E\nProgram:")
    assert user["content"].count("Target shape:") == len(EXAMPLES) + 1
    # The grammar's fixed text matches the JSON the examples are written in.
    assert '{\\"target\\": \\"' in PROGRAM_GRAMMAR and '\\"shape\\": ' in PROGRAM_GRAMMAR
    assert isinstance(parse_shape_prompt("two circles").shape, Group)
