"""The built-in synthesizer: every letter and digit for K from 5 to 100, geometric shapes,
phrasing, unknown shapes, chaining and the lgpf-synth command."""
import json
import re
import subprocess

import numpy as np
import pytest

from conftest import PYTHON
from lgpf_pattern_synth import (ShapeDoesNotFit, SynthConfig, SynthesisError, UnknownShape,
                                split_chain, synthesize, synthesize_chain)
from lgpf_pattern_synth.builtin_shapes import GEOMETRIC_SHAPES, builtin_shape_names, shape_strokes
from lgpf_pattern_synth.image_frame import IMAGE_SIZE
from lgpf_pattern_synth.phrasing import parse_shape_prompt
from lgpf_pattern_synth.shape_language import Group, Primitive, primitives, transformed
from lgpf_pattern_synth.geometry import min_pairwise_distance

LETTERS_AND_DIGITS = [chr(c) for c in range(ord("A"), ord("Z") + 1)] + [str(d) for d in range(10)]


def _arena_for(k):
    # The thinnest glyph ("I", a single line) holds about 13 robots at 3R in the default arena.
    return max(3.0, k / 4.0)


def _check_goal_set(goals, cfg):
    assert goals.shape == (cfg.robots, 2)
    assert np.isfinite(goals).all()
    assert min_pairwise_distance(goals) >= cfg.min_spacing
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9


@pytest.mark.parametrize("char", LETTERS_AND_DIGITS)
def test_every_letter_and_digit_for_k_from_5_to_100(char):
    for k in (5, 13, 37, 100):
        cfg = SynthConfig(robots=k, half_width=_arena_for(k))
        _check_goal_set(synthesize(f"the letter {char}" if char.isalpha() else f"the digit {char}", cfg), cfg)


@pytest.mark.parametrize("name", GEOMETRIC_SHAPES)
def test_every_geometric_shape(name):
    for k in (5, 20, 60):
        cfg = SynthConfig(robots=k, half_width=_arena_for(k))
        _check_goal_set(synthesize(f"a {name}", cfg), cfg)


def test_shape_strokes_are_polylines_inside_the_image():
    names = builtin_shape_names()
    assert set(GEOMETRIC_SHAPES) <= set(names) and set(LETTERS_AND_DIGITS) <= set(names)
    for name in names + ["word:ROS", "star:6", "polygon:8"]:
        strokes = shape_strokes(name)
        assert strokes and all(s.ndim == 2 and s.shape[1] == 2 and len(s) >= 2 for s in strokes)
        allpts = np.concatenate(strokes)
        assert allpts.min() >= 0 and allpts.max() <= IMAGE_SIZE, name


def test_letters_come_from_the_single_stroke_font():
    # Hershey "futural": E is four straight strokes, O one closed curve, R three strokes.
    assert len(shape_strokes("E")) == 4 and all(len(s) == 2 for s in shape_strokes("E"))
    o = shape_strokes("O")
    assert len(o) == 1 and np.allclose(o[0][0], o[0][-1]) and len(o[0]) > 10
    assert len(shape_strokes("R")) == 3


def test_a_symbol_alone_is_redrawn_for_few_robots_and_a_word_keeps_the_font():
    from lgpf_pattern_synth import builtin_shapes
    m = shape_strokes("M")
    # the redrawn M: its two diagonals meet above the baseline (image y grows down), not on it
    vertex = max((p for s in m for p in s if 150 < p[0] < 362), key=lambda p: p[1])
    assert len(m) == 4 and vertex[1] < 0.8 * max(p[1] for s in m for p in s)
    font_m = builtin_shapes.font_strokes("M")
    assert not all(np.allclose(a, b) for a, b in zip(m, font_m))
    # in a word every letter stays the font's: the word's strokes are the font's, glyph for glyph
    word = shape_strokes("word:MC")
    font_word = builtin_shapes._fit_to_image(list(builtin_shapes._text_strokes_font_units("MC")))
    assert len(word) == len(font_word) and all(np.allclose(a, b) for a, b in zip(word, font_word))
    # a lowercase letter is not redrawn
    assert len(shape_strokes("word:m")) == len(builtin_shapes._text_strokes_font_units("m"))


def text(t):
    return Primitive("text", t)


SQUARE = Primitive("rectangle", 1.0)


@pytest.mark.parametrize("prompt, shape, size", [
    ("the letter R", text("R"), 1.0), ("a capital K", text("K"), 1.0), ("letter q", text("Q"), 1.0),
    ("Z", text("Z"), 1.0), ("an uppercase M", text("M"), 1.0), ("a lowercase r", text("r"), 1.0),
    ("the digit 7", text("7"), 1.0), ("the number seven", text("7"), 1.0), ("3", text("3"), 1.0),
    ("the word ROS", text("ROS"), 1.0), ('the word "LGPF"', text("LGPF"), 1.0), ("write HI", text("HI"), 1.0),
    ("the number 42", text("42"), 1.0), ("a five-pointed star", Primitive("star", 5), 1.0),
    ("a six pointed star", Primitive("star", 6), 1.0), ("a star with 7 points", Primitive("star", 7), 1.0),
    ("a big circle", Primitive("circle"), 1.0), ("a small circle", Primitive("circle"), 0.6),
    ("a tiny heart", Primitive("heart"), 0.4), ("an oval", Primitive("ellipse"), 1.0),
    ("a plus sign", Primitive("cross"), 1.0), ("a teardrop", Primitive("drop"), 1.0),
    ("an octagon", Primitive("polygon", 8), 1.0), ("a polygon with 9 sides", Primitive("polygon", 9), 1.0),
    ("A Circle.", Primitive("circle"), 1.0), ("a square", SQUARE, 1.0),
    ("a rectangle", Primitive("rectangle"), 1.0), ("a spiral", Primitive("spiral"), 1.0),
    ("form the letter R", text("R"), 1.0), ("please make a heart shape", Primitive("heart"), 1.0),
    ("draw a big circle, please", Primitive("circle"), 1.0),
    ("arrange into the shape of a star", Primitive("star"), 1.0), ("a square formation", SQUARE, 1.0),
    ("robots, form the word ROS", text("ROS"), 1.0), ("make the number 8", text("8"), 1.0),
    ("write LGPF", text("LGPF"), 1.0), ("spell ROS", text("ROS"), 1.0), ("the word shape", text("shape"), 1.0),
    # the issue's ten: composed from primitives, transforms and groups
    ("a diamond", transformed(Primitive("polygon", 4), scale=(0.7, 1.0)), 1.0),
    ("two circles", Group("row", (Primitive("circle"),), 2), 1.0),
    ("a circle and a square", Group("row", (Primitive("circle"), SQUARE)), 1.0),
    ("a square rotated 45 degrees", transformed(SQUARE, rotate=45.0), 1.0),
    ("a crescent", Primitive("crescent"), 1.0), ("a zigzag", Primitive("zigzag"), 1.0), ("a wave", Primitive("wave"), 1.0),
    ("an arrow pointing left", transformed(Primitive("arrow"), rotate=180.0), 1.0),
    ("three triangles in a row", Group("row", (Primitive("polygon", 3),), 3), 1.0),
    ("a circle inside a square", Group("inside", (Primitive("circle"), SQUARE)), 1.0),
    ("a star around the letter A", Group("around", (Primitive("star"), text("A"))), 1.0),
    ("a mirrored letter R", transformed(text("R"), mirror="left-right"), 1.0),
    ("a triangle rotated 30 degrees clockwise", transformed(Primitive("polygon", 3), rotate=-30.0), 1.0),
    ("a crescent moon", Primitive("crescent"), 1.0), ("a zig-zag line", Primitive("zigzag"), 1.0),
    ("a row of four stars", Group("row", (Primitive("star"),), 4), 1.0),
], ids=lambda v: v if isinstance(v, str) else None)
def test_phrasings(prompt, shape, size):
    program = parse_shape_prompt(prompt)
    assert (program.shape, program.size) == (shape, size)


def test_a_smiley_face_is_a_circle_two_eyes_and_a_mouth():
    program = parse_shape_prompt("a smiley face")
    assert primitives(program.shape) == ["circle", "dot", "dot", "arc"]
    goals = synthesize("a smiley face", SynthConfig(robots=20))
    radii = np.linalg.norm(goals, axis=1)
    assert (radii > 2.0).sum() >= 12 and (radii < 1.5).sum() >= 4   # the face and what is inside it


@pytest.mark.parametrize("prompt", [
    "a diamond", "two circles", "a circle and a square", "a square rotated 45 degrees", "a smiley face",
    "a crescent", "a zigzag", "a wave", "an arrow pointing left", "three triangles in a row"])
def test_the_issues_ten_prompts_give_k_goals(prompt):
    for k in (8, 20, 40):
        cfg = SynthConfig(robots=k, half_width=_arena_for(k))
        if k == 8 and prompt in TOO_FEW_AT_8:
            # A part would get fewer robots than it needs to be seen: refused with the numbers.
            with pytest.raises(ShapeDoesNotFit, match=r"for 8 robots: its .* needs? at least \d+ robots? to be seen"):
                synthesize(prompt, cfg)
            continue
        _check_goal_set(synthesize(prompt, cfg), cfg)


# Three triangles need 9 robots (three corners each); at 8 the smiley's eyes had no robot.
TOO_FEW_AT_8 = {"a smiley face", "three triangles in a row"}


def test_rotation_and_row_change_the_goals_as_said():
    upright = synthesize("a square", SynthConfig(robots=12))
    turned = synthesize("a square rotated 45 degrees", SynthConfig(robots=12))
    # The upright square has corners at |x| = |y|; the turned one has them on the axes.
    assert np.isclose(np.abs(upright[:, 0]), np.abs(upright[:, 1]), atol=1e-6).sum() >= 4
    assert (np.isclose(turned, 0.0, atol=1e-6).any(axis=1)).sum() >= 4
    row = synthesize("three triangles in a row", SynthConfig(robots=24))
    assert np.ptp(row[:, 0]) > 3 * np.ptp(row[:, 1])
    for prompt, side in (("an arrow pointing left", -1), ("an arrow", 1)):
        goals = synthesize(prompt, SynthConfig(robots=12))
        head = goals[np.abs(goals[:, 1]) > 0.3]     # the head's barbs, off the shaft
        assert len(head) >= 2 and (np.sign(head[:, 0]) == side).all(), prompt


@pytest.mark.parametrize("prompt, words", [
    ("not a circle", "the negation 'not'"),
    ("a circle without a square", "the negation 'without'"),
    ("the word ÉCOLE", "'É'"),
    ("draw a square root sign", "'root'"),
    ("a red circle", "'red'"),
    ("a circle and a dog", "no built-in shape matches"),
    ("a heart star", "names several shapes"),
])
def test_what_the_parser_cannot_honour_is_named(prompt, words):
    with pytest.raises(UnknownShape) as info:
        parse_shape_prompt(prompt)
    assert words in str(info.value) and "LLM backend" in str(info.value)


def test_orientation_words_rotate_the_shape():
    assert parse_shape_prompt("a vertical line").shape == transformed(Primitive("line"), rotate=90.0)
    goals = synthesize("a vertical line", SynthConfig(robots=8))
    assert np.ptp(goals[:, 0]) < 1e-9 and np.ptp(goals[:, 1]) > 4.0
    assert parse_shape_prompt("an upside-down triangle").shape == transformed(Primitive("polygon", 3), rotate=180.0)


def test_a_word_too_long_for_k_is_refused_with_the_k_and_arena_it_needs():
    for prompt, k in (("the word HELLO", 40), ("the word ROBOT", 30)):
        with pytest.raises(ShapeDoesNotFit, match=r"use at most \d+ robots.*half_width >= .*one robot thick") as info:
            synthesize(prompt, SynthConfig(robots=k))
        fits = info.value.largest_k
        assert 0 < fits < k
        _check_goal_set(synthesize(prompt, SynthConfig(robots=fits)), SynthConfig(robots=fits))
        # The arena it suggests holds the K asked for.
        half_width = float(re.search(r"half_width >= ([\d.]+)", str(info.value)).group(1))
        _check_goal_set(synthesize(prompt, SynthConfig(robots=k, half_width=half_width)),
                        SynthConfig(robots=k, half_width=half_width))


def test_a_small_shape_is_smaller_than_a_big_one():
    big = synthesize("a big circle", SynthConfig(robots=10))
    small = synthesize("a small circle", SynthConfig(robots=10))
    assert np.abs(small).max() == pytest.approx(0.6 * np.abs(big).max(), rel=1e-6)


@pytest.mark.parametrize("prompt", ["a dog", "the Eiffel tower", "", "a circle inside a dog",
                                    "make a formation"])
def test_unknown_shapes_suggest_the_llm_backend(prompt):
    with pytest.raises(UnknownShape) as info:
        synthesize(prompt, SynthConfig(robots=10))
    message = str(info.value)
    assert "the prompt is empty" in message or "LLM backend" in message or "--backend openai" in message


def test_the_same_prompt_gives_the_same_goals():
    a = synthesize("the letter R", SynthConfig(robots=20))
    b = synthesize("the letter R", SynthConfig(robots=20))
    np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------- chaining

@pytest.mark.parametrize("prompt, parts", [
    ("a circle, then a square, then the letter E", ["a circle", "a square", "the letter E"]),
    ("a heart then a star", ["a heart", "a star"]),
    ("the letter A; the letter B -> the digit 3", ["the letter A", "the letter B", "the digit 3"]),
    ("a circle, and then a triangle, followed by a line", ["a circle", "a triangle", "a line"]),
    ("the letter R", ["the letter R"]),
])
def test_split_chain(prompt, parts):
    assert split_chain(prompt) == parts


@pytest.mark.parametrize("prompt, where", [
    ("the letter R, then", "after its last 'then'"),
    ("a circle and then", "after its last 'then'"),
    ("then a circle", "before its first 'then'"),
    ("a circle; ; a star", "between two of its steps"),
    ("a circle, then, then a star", "between two of its steps"),
])
def test_a_chain_step_left_empty_is_refused_saying_where(prompt, where):
    with pytest.raises(SynthesisError, match=f"names no shape {where}"):
        split_chain(prompt)


def test_a_chain_gives_one_goal_set_per_shape_in_order():
    cfg = SynthConfig(robots=12)
    chain = synthesize_chain("a circle, then a square, then the letter E", cfg)
    assert len(chain) == 3
    for goals, single in zip(chain, ["a circle", "a square", "the letter E"]):
        _check_goal_set(goals, cfg)
        np.testing.assert_array_equal(goals, synthesize(single, cfg))


def test_a_chain_with_one_bad_shape_fails_as_a_whole():
    with pytest.raises(UnknownShape, match="a dog"):
        synthesize_chain("a circle, then a dog", SynthConfig(robots=10))


def test_too_many_robots_fail_with_the_largest_k_and_a_bigger_arena():
    with pytest.raises(ShapeDoesNotFit, match=r"use at most \d+ robots.*half_width >= "):
        synthesize("the letter I", SynthConfig(robots=40))


def test_config_is_validated_readably():
    with pytest.raises(ValueError, match="robots must be"):
        SynthConfig(robots=0)
    with pytest.raises(ValueError, match="backend must be one of"):
        SynthConfig(backend="gpt")
    assert issubclass(UnknownShape, SynthesisError) and issubclass(ShapeDoesNotFit, SynthesisError)


# ---------------------------------------------------------------- the command

def _cli(*args):
    return subprocess.run([PYTHON, "-m", "lgpf_pattern_synth.cli", *args], capture_output=True, text=True,
                          timeout=60)


def test_cli_json_and_png(tmp_path):
    png = tmp_path / "r.png"
    run = _cli("the letter R", "--robots", "20", "--json", "--png", str(png))
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["prompt"] == "the letter R" and out["backend"] == "builtin"
    np.testing.assert_allclose(out["goals"], synthesize("the letter R", SynthConfig(robots=20)), atol=1e-4)
    from PIL import Image
    with Image.open(png) as img:
        assert img.width > img.height > 200
        pixels = np.asarray(img.convert("L"))
    assert (pixels < 50).sum() > 1000   # black boxes were drawn


def test_cli_chain_json_lists_every_set(tmp_path):
    run = _cli("a circle, then a square", "-k", "6", "--json", "--png", str(tmp_path / "c.png"))
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert len(out["goals"]) == 6 and [c["prompt"] for c in out["chain"]] == ["a circle", "a square"]
    assert (tmp_path / "c_1.png").exists() and (tmp_path / "c_2.png").exists()


@pytest.mark.parametrize("args, words", [
    (["a dog", "--robots", "10"], "UnknownShape"),
    (["the letter I", "--robots", "60"], "ShapeDoesNotFit"),
    (["a circle", "--robots", "0"], "robots must be"),
])
def test_cli_errors_are_clear_and_non_zero(args, words):
    run = _cli(*args)
    assert run.returncode != 0 and words in run.stderr and run.stdout == ""


def test_importing_the_package_loads_no_ros_and_no_torch():
    code = ("import sys, lgpf_pattern_synth as p; p.synthesize('a circle', p.SynthConfig(robots=5)); "
            "heavy = [m for m in ('rclpy', 'torch', 'httpx', 'matplotlib') if m in sys.modules]; "
            "print(heavy); sys.exit(1 if heavy else 0)")
    run = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr


def test_one_drawer_draws_every_primitive_and_the_named_shapes_are_its_drawings():
    from lgpf_pattern_synth.builtin_shapes import PRIMITIVE_KINDS, draw_primitive
    from lgpf_pattern_synth.image_frame import IMAGE_CENTRE, NOMINAL_RADIUS, image_to_shape, shape_to_image
    from lgpf_pattern_synth.shape_language import KINDS, Primitive
    assert KINDS == PRIMITIVE_KINDS
    for kind in KINDS:
        p = Primitive(kind, "R" if kind == "text" else None)
        pts = np.concatenate(draw_primitive(p.kind, p.value))
        assert np.isfinite(pts).all(), kind
        # The shape frame: nothing beyond half-size 1, and every drawing but a dot reaches it.
        assert np.abs(pts).max() == pytest.approx(0.0 if kind == "dot" else 1.0, abs=1e-12), kind
    # The named built-in shapes are those drawings in the image frame (y down: the star's tip on top).
    star = np.concatenate(shape_strokes("star"))
    assert star[:, 1].min() == pytest.approx(IMAGE_CENTRE - NOMINAL_RADIUS)
    assert star[np.argmin(star[:, 1]), 0] == pytest.approx(IMAGE_CENTRE)
    for name, kind, value in (("circle", "circle", None), ("hexagon", "polygon", 6), ("heart", "heart", None),
                              ("arrow", "arrow", None), ("star:7", "star", 7), ("rectangle", "rectangle", 0.6)):
        drawn = draw_primitive(kind, value)
        for back, stroke in zip(image_to_shape(shape_strokes(name)), drawn, strict=True):
            np.testing.assert_allclose(back, stroke, atol=1e-12)
        for there, stroke in zip(shape_to_image(drawn), shape_strokes(name), strict=True):
            np.testing.assert_array_equal(there, stroke)
    with pytest.raises(UnknownShape, match="no primitive"):
        draw_primitive("blob")
