"""Reply parsing and validation of LLM answers, including property tests over messy replies."""
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lgpf_pattern_synth import LLMReplyError
from lgpf_pattern_synth.image_frame import IMAGE_SIZE
from lgpf_pattern_synth.parser import parse_coordinates, parse_reply, validate_points

SQUARE = [[100, 100], [200, 100], [200, 200], [100, 200]]


@pytest.mark.parametrize("reply", [
    "[[100, 100], [200, 100], [200, 200], [100, 200]]",
    "```json\n[[100, 100], [200, 100], [200, 200], [100, 200],]\n```",
    "```\n[[100,100],\n [200,100],\n [200,200],\n [100,200],\n]\n```",
    "Sure! Here are the boxes: (100, 100), (200, 100), (200, 200) and (100, 200). Enjoy.",
    '{"boxes": [[100, 100], [200, 100], [200, 200], [100, 200]]}',
    '[{"x": 100, "y": 100}, {"x": 200, "y": 100}, {"x": 200, "y": 200}, {"x": 100, "y": 200}]',
    "[[[100, 100], [200, 100]], [[200, 200], [100, 200]]]",
    "[100.0, 100.0, 200.0, 100.0, 200.0, 200.0, 100.0, 200.0]",
    "x=100, y=100\nx=200, y=100\nx=200, y=200\nx=100, y=200",
    "[(100, 100), (200, 100), (200, 200), (100, 200)]",
    "Output: [[100, 100], [200, 100], [200, 200], [100, 200]]\nThese form a square [in the centre].",
])
def test_every_reply_style_gives_the_same_square(reply):
    np.testing.assert_allclose(parse_reply(reply), SQUARE)


def test_floats_and_exponents_are_read():
    pts = parse_reply("[[1.5e2, 20.25], [300.75, 4.0e1], [.5, 511.9]]")
    np.testing.assert_allclose(pts, [[150, 20.25], [300.75, 40], [0.5, 511.9]])


@pytest.mark.parametrize("reply, words", [
    ("I cannot draw that, sorry.", "no [x, y] coordinates"),
    ("[[10, 10], [20, 20]]", "at least 3"),
    ("[[10, 10], [10, 10], [10, 10], [10, 10]]", "at least 3"),
    ("[[10, 10], [20, 20], [700, 30]]", f"outside the {IMAGE_SIZE}x{IMAGE_SIZE} image"),
    ("[[10, 10], [20, -40], [30, 30]]", "outside"),
    ("[[NaN, 10], [20, 20], [30, 30]]", "finite"),
    ("[[10, 10], [20, Infinity], [30, 30]]", "finite"),
    ("", "no [x, y] coordinates"),
])
def test_bad_replies_raise_a_readable_typed_error(reply, words):
    with pytest.raises(LLMReplyError, match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_reply(reply)


def test_points_just_outside_the_image_are_clipped_not_rejected():
    pts = validate_points([[-5, 3], [515, 511], [256, 256]])
    assert pts.min() >= 0 and pts.max() <= IMAGE_SIZE


# ---------------------------------------------------------------- property tests

coordinate = st.one_of(st.integers(0, IMAGE_SIZE), st.floats(0, IMAGE_SIZE, allow_nan=False).map(lambda v: round(v, 2)))
point_lists = st.lists(st.tuples(coordinate, coordinate), min_size=3, max_size=40,
                       unique_by=lambda p: (round(p[0], 3), round(p[1], 3)))


def _fmt(v):
    return str(v) if isinstance(v, int) else repr(float(v))


def _as_json_list(points, trailing_comma, spaces):
    sep = ", " if spaces else ","
    body = sep.join(f"[{_fmt(x)}{sep}{_fmt(y)}]" for x, y in points)
    return f"[{body}{',' if trailing_comma else ''}]"


@st.composite
def messy_replies(draw):
    points = draw(point_lists)
    style = draw(st.sampled_from(["json", "fenced", "prose", "tuples", "boxes_object", "nested", "xy"]))
    trailing = draw(st.booleans())
    spaces = draw(st.booleans())
    preamble = draw(st.sampled_from(["", "Here you go:\n", "Sure, the coordinates are ", "Output: "]))
    postscript = draw(st.sampled_from(["", "\nThat is the shape.", "\n\nLet me know if you need more!"]))
    if style == "json":
        body = _as_json_list(points, trailing, spaces)
    elif style == "fenced":
        lang = draw(st.sampled_from(["", "json", "python"]))
        body = f"```{lang}\n{_as_json_list(points, trailing, spaces)}\n```"
    elif style == "prose":
        body = " then ".join(f"({_fmt(x)}, {_fmt(y)})" for x, y in points)
    elif style == "tuples":
        body = "[" + ", ".join(f"({_fmt(x)}, {_fmt(y)})" for x, y in points) + "]"
    elif style == "boxes_object":
        body = json.dumps({"boxes": [[x, y] for x, y in points]})
    elif style == "nested":
        half = len(points) // 2
        body = f"[{_as_json_list(points[:half], trailing, spaces)}, {_as_json_list(points[half:], trailing, spaces)}]"
    else:
        body = "\n".join(f"x={_fmt(x)}, y={_fmt(y)}" for x, y in points)
    return points, preamble + body + postscript


@settings(max_examples=150, deadline=None)
@given(messy_replies())
def test_messy_replies_recover_every_point_in_order(case):
    points, reply = case
    parsed = parse_reply(reply)
    np.testing.assert_allclose(parsed, np.array(points, dtype=float), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_either_parses_to_valid_points_or_raises_llm_reply_error(text):
    try:
        pts = parse_reply(text)
    except LLMReplyError:
        return
    assert pts.ndim == 2 and pts.shape[1] == 2 and len(pts) >= 3
    assert np.isfinite(pts).all() and pts.min() >= 0 and pts.max() <= IMAGE_SIZE


@settings(max_examples=100, deadline=None)
@given(point_lists, st.integers(0, 2))
def test_out_of_image_point_anywhere_is_rejected(points, where):
    points = list(points)
    points.insert(min(where, len(points)), (600.5, 10))
    with pytest.raises(LLMReplyError, match="outside"):
        parse_reply(_as_json_list(points, False, True))


def test_parse_coordinates_returns_an_empty_array_for_no_numbers():
    assert parse_coordinates("hello").shape == (0, 2)
    assert math.isclose(parse_coordinates("[[1, 2]]")[0, 1], 2.0)


def test_json_values_finds_each_value_in_the_text_once_in_order():
    from lgpf_pattern_synth.json_text import json_values
    text = 'Sure! ```json\n{"boxes": [[1, 2], [3, 4],]}\n``` and also [(5, 6), (7, 8)] or {"a": "}"} {bad'
    assert list(json_values(text)) == [{"boxes": [[1, 2], [3, 4]]}, [[5, 6], [7, 8]], {"a": "}"}]
    # Objects only: one inside a list is found; a broken outer object is searched inside.
    assert list(json_values('[{"draw": "circle"}]', "{")) == [{"draw": "circle"}]
    assert list(json_values('{"shape": {"draw": "dot"}', "{")) == [{"draw": "dot"}]
    assert list(json_values("no json here, just [brackets")) == []
