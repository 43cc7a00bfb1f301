"""Where things go, how many, and everyday objects in the shape language and the built-in phrasing:
relations between parts, per-part sizes, grids, rings, columns, dots as robots, the object library
and the refusals that name the numbers."""
import json

import numpy as np
import pytest

from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, UnknownShape
from lgpf_pattern_synth import objects
from lgpf_pattern_synth.phrasing import parse_shape_prompt
from lgpf_pattern_synth.geometry import min_pairwise_distance
from lgpf_pattern_synth.shape_language import (PROGRAM_GRAMMAR, PROGRAM_SCHEMA, Group, Named, draw_parts,
                                               from_json, named, node_to_json, primitives, to_json)
from lgpf_pattern_synth.shape_program import check_answers_prompt, validate_program
from lgpf_pattern_synth.errors import LLMReplyError
from lgpf_pattern_synth.synthesis import _goals_per_part, allot, program_result, synthesize, synthesize_detailed

from helpers import scripted_llm


def _boxes(prompt):
    """Each leaf's bounding box (lo, hi) in the shape frame, in drawing order, and the leaves."""
    strokes, labels, leaves = draw_parts(parse_shape_prompt(prompt))
    boxes = []
    for i in range(len(leaves)):
        pts = np.concatenate([s for s, l in zip(strokes, labels) if l == i])
        boxes.append((pts.min(axis=0), pts.max(axis=0)))
    return boxes, [leaf.kind for leaf in leaves]


def _centre(box):
    return (box[0] + box[1]) / 2.0


def _check(goals, cfg):
    assert goals.shape == (cfg.robots, 2)
    assert min_pairwise_distance(goals) >= cfg.min_spacing - 1e-9
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9


@pytest.mark.parametrize("prompt, first, second, axis, sign", [
    ("a heart above a square", "heart", "rectangle", 1, 1),
    ("a cross below a star", "star", "cross", 1, 1),            # drawn top to bottom: the star first
    ("a drop to the left of a hexagon", "drop", "polygon", 0, -1),
    ("a spiral to the right of a heart", "heart", "spiral", 0, -1),
    ("an octagon underneath a crescent", "crescent", "polygon", 1, 1),
    ("a star sitting on top of a square", "star", "rectangle", 1, 1),
])
def test_a_relation_places_the_parts_where_it_says(prompt, first, second, axis, sign):
    boxes, kinds = _boxes(prompt)
    assert kinds == [first, second]
    a, b = _centre(boxes[0]), _centre(boxes[1])
    assert sign * (a[axis] - b[axis]) > 0.5        # the first drawn part lies on that side
    assert abs(a[1 - axis] - b[1 - axis]) < 0.2    # centred across


def test_on_top_of_touches_and_above_leaves_a_gap():
    touching, _ = _boxes("a pentagon on top of a circle")
    apart, _ = _boxes("a pentagon above a circle")
    assert abs(touching[0][0][1] - touching[1][1][1]) < 1e-9        # the pentagon's bottom on the circle's top
    assert apart[0][0][1] - apart[1][1][1] > 0.3


def test_sizes_go_with_their_part():
    boxes, _ = _boxes("a small circle to the left of a big triangle")
    width = [float((hi - lo).max()) for lo, hi in boxes]
    assert width[0] / width[1] == pytest.approx(0.6, rel=0.02)
    whole = parse_shape_prompt("a small heart")
    assert whole.size == 0.6 and node_to_json(whole.shape) == {"draw": "heart"}


def test_between_and_with_it():
    boxes, kinds = _boxes("a heart between two squares")
    assert kinds == ["rectangle", "heart", "rectangle"]
    xs = [_centre(b)[0] for b in boxes]
    assert xs[0] < xs[1] < xs[2]
    boxes, kinds = _boxes("a square with a heart on top of it")
    assert kinds == ["heart", "rectangle"] and _centre(boxes[0])[1] > _centre(boxes[1])[1]
    assert node_to_json(parse_shape_prompt("a hexagon with a star inside").shape) == {
        "inside": {"draw": "star", "points": 5}, "of": {"draw": "polygon", "sides": 6}}


@pytest.mark.parametrize("prompt, op, copies, shape", [
    ("nine squares in a 3 by 3 grid", "grid", 9, (3, 3)),
    ("a 2 x 4 grid of circles", "grid", 8, (2, 4)),
    ("ten hearts in two rows", "grid", 10, (2, 5)),
    ("five circles in a grid", "grid", 5, (2, 3)),
    ("a ring of eight triangles", "ring", 8, None),
    ("seven drops arranged in a circle", "ring", 7, None),
    ("four stars stacked vertically", "column", 4, None),
    ("a row of five crosses", "row", 5, None),
])
def test_arrangements_and_counts(prompt, op, copies, shape):
    node = parse_shape_prompt(prompt).shape
    assert isinstance(node, Group) and node.op == op and node.copies == copies
    if shape:
        assert node.grid_shape() == shape
    _, labels, leaves = draw_parts(node)
    assert len(leaves) == copies


def test_a_ring_spaces_its_copies_evenly_and_a_grid_lines_them_up():
    boxes, _ = _boxes("a ring of eight triangles")
    centres = np.array([_centre(b) for b in boxes])
    radii = np.linalg.norm(centres - centres.mean(axis=0), axis=1)
    assert np.ptp(radii) < 0.05 * radii.mean()
    gaps = np.linalg.norm(np.diff(np.vstack([centres, centres[:1]]), axis=0), axis=1)
    assert np.ptp(gaps) < 0.05 * gaps.mean()
    boxes, _ = _boxes("nine squares in a 3 by 3 grid")
    centres = np.array([_centre(b) for b in boxes])
    assert len(np.unique(np.round(centres[:, 0], 6))) == 3 and len(np.unique(np.round(centres[:, 1], 6))) == 3


def test_n_around_a_shape_is_a_ring_around_it():
    node = parse_shape_prompt("five squares spaced evenly around a star").shape
    assert node.op == "around" and node.parts[0].op == "ring" and node.parts[0].copies == 5
    assert primitives(node) == ["rectangle", "star"]


def test_dots_are_one_robot_each_and_k_must_match():
    cfg = SynthConfig(robots=12)
    goals = synthesize("twelve dots in a ring", cfg)
    _check(goals, cfg)
    radii = np.linalg.norm(goals - goals.mean(axis=0), axis=1)
    assert np.ptp(radii) < 1e-6 * radii.mean() + 1e-9
    with pytest.raises(ShapeDoesNotFit, match=r"12 dots, one robot each, but there are 16 robots"):
        synthesize("twelve dots in a ring", SynthConfig(robots=16))


def test_n_marks_for_n_robots():
    cfg = SynthConfig(robots=4)
    result = synthesize_detailed("a ring of four stars", cfg)
    _check(result.goals, cfg)
    # One robot at each star's centre: four goals on a square.
    d = np.linalg.norm(result.goals - result.goals.mean(axis=0), axis=1)
    assert np.ptp(d) < 1e-6 * d.mean() + 1e-9


def test_when_the_parts_do_not_fit_k_the_error_says_so_with_the_numbers():
    with pytest.raises(ShapeDoesNotFit, match=r"for 14 robots: its 7 hearts get .* each, and a heart needs at least "
                                               r"4 robots to be seen — use at least \d+ robots, or 7 for one robot per part"):
        synthesize("a ring of seven hearts", SynthConfig(robots=14))
    with pytest.raises(UnknownShape, match=r"7 parts in a 2 x 3 grid \(it has 6 cells\)"):
        parse_shape_prompt("seven circles in a 2 by 3 grid")
    with pytest.raises(UnknownShape, match=r"7 parts in 2 rows"):
        parse_shape_prompt("seven circles in two rows")


def test_allot_gives_each_part_its_floor_and_the_rest_by_length():
    assert list(allot([1.0, 1.0], [2, 2], 10)) == [5, 5]
    assert list(allot([8.0, 1.0], [4, 8], 12)) == [4, 8]          # the short part's floor, the rest the other's
    assert list(allot([6.0, 3.0, 0.0, 0.0], [3, 4, 1, 1], 12)) == [6, 4, 1, 1]   # dots: one each
    assert list(allot([2.0, 1.0], [1, 1], 10)) == [7, 3]           # largest remainder
    assert allot([1.0, 1.0], [8, 8], 12) is None                   # the floors alone exceed K


@pytest.mark.parametrize("prompt, k", [("a heart in a circle", 12), ("a star inside a square", 12),
                                       ("a small heart inside a big circle", 12), ("a smiley face", 9)])
def test_a_part_short_of_its_floor_by_length_is_drawn_part_by_part(prompt, k):
    # By stroke length the inner part would get too few (a heart in a circle: 2 of 12); drawn part by part each
    # part gets at least what it needs to be seen, at the spacing.
    cfg = SynthConfig(robots=k)
    result = synthesize_detailed(prompt, cfg)
    _check(result.goals, cfg)
    strokes, labels, leaves = draw_parts(result.program, goals=k)
    from lgpf_pattern_synth.geometry import image_to_world
    from lgpf_pattern_synth.shape_language import min_goals, to_image
    world = image_to_world(to_image(strokes), cfg.half_width, cfg.margin)
    s = np.ptp(result.goals, axis=0).max() / np.ptp(np.concatenate(world), axis=0).max()
    counts = _goals_per_part(result.goals / s, world, labels, len(leaves), 1e-6)
    assert all(counts[i] >= min_goals(leaf) for i, leaf in enumerate(leaves)), counts


def test_where_the_floors_do_not_fit_the_refusal_names_the_robots_that_do():
    with pytest.raises(ShapeDoesNotFit, match=r"use at least 16 robots"):
        synthesize("two stars in a row", SynthConfig(robots=12))
    synthesize("two stars in a row", SynthConfig(robots=16))
    # Three goals on the face of a smiley are a triangle: a round part keeps half its share.
    with pytest.raises(ShapeDoesNotFit, match=r"use at least 9 robots"):
        synthesize("a smiley face", SynthConfig(robots=8))


@pytest.mark.parametrize("prompt, k", [
    ("a small heart above a big star", 20), ("a circle to the left of a small square", 30),
    ("a ring of six triangles", 30), ("eight squares in two rows", 40), ("a crescent beside a cross", 20),
])
def test_composed_goals_keep_the_spacing_and_fill_the_arena(prompt, k):
    cfg = SynthConfig(robots=k)
    goals = synthesize(prompt, cfg)
    _check(goals, cfg)
    assert np.abs(goals).max() > 0.8 * (cfg.half_width - cfg.margin)    # fitted to the arena, not shrunk


def test_goals_go_to_the_parts_by_stroke_length():
    cfg = SynthConfig(robots=40)
    result = synthesize_detailed("a big circle beside a small circle", cfg)
    strokes, labels, leaves = draw_parts(result.program, goals=40)
    from lgpf_pattern_synth.geometry import image_to_world
    from lgpf_pattern_synth.shape_language import to_image
    world = image_to_world(to_image(strokes), cfg.half_width, cfg.margin)
    pts = np.concatenate(world)
    s = np.ptp(result.goals, axis=0).max() / np.ptp(pts, axis=0).max()
    counts = _goals_per_part(result.goals / s, world, labels, len(leaves), 1e-6)
    assert counts.sum() == 40 and counts[0] / counts[1] == pytest.approx(1 / 0.6, rel=0.15)


def test_every_object_is_drawn_at_k_20_and_30_and_read_from_its_words():
    assert len(objects.names()) >= 25
    for name in objects.names():
        program = from_json({"shape": {"object": name}})
        assert isinstance(program.shape, Named)
        for k in (20, 30):
            cfg = SynthConfig(robots=k)
            _check(program_result(name, program, cfg, "builtin").goals, cfg)
        for word in objects.library()[name]["words"]:
            assert parse_shape_prompt(f"please make {word} formation").shape == program.shape, word


def test_objects_compose_like_any_shape():
    node = parse_shape_prompt("two snowmen in a row").shape
    assert node_to_json(node) == {"row": [{"object": "snowman"}], "count": 2}
    node = parse_shape_prompt("a small umbrella right of a bell").shape
    assert node_to_json(node) == {"row": [{"object": "bell"}, {"object": "umbrella", "scale": 0.6}]}


def test_a_user_adds_objects_in_a_yaml_file_of_their_own(tmp_path, monkeypatch):
    extra = tmp_path / "mine.yaml"
    extra.write_text("tent:\n  words: [tent, wigwam]\n"
                     "  shape: {union: [{draw: polygon, sides: 3}, {draw: line, rotate: 90, scale: 0.5, at: [0, -0.25]}]}\n"
                     "bell:\n  words: [bell]\n  shape: {draw: drop, rotate: 180}\n")
    monkeypatch.setenv(objects.ENV, str(extra))
    assert "tent" in objects.names()
    assert node_to_json(parse_shape_prompt("a wigwam").shape) == {"object": "tent"}
    assert primitives(from_json({"shape": {"object": "bell"}}).shape) == ["drop"]     # replaced
    _check(synthesize("a tent next to a tree", SynthConfig(robots=30)), SynthConfig(robots=30))
    monkeypatch.delenv(objects.ENV)
    assert "tent" not in objects.names()


def test_a_broken_object_library_is_a_clear_error(tmp_path, monkeypatch):
    loop = tmp_path / "loop.yaml"
    loop.write_text("ouroboros:\n  shape: {row: [{object: ouroboros}]}\n")
    monkeypatch.setenv(objects.ENV, str(loop))
    with pytest.raises(ValueError, match="defined by itself"):
        named("ouroboros")
    with pytest.raises(ValueError, match="unknown object 'dragon'"):
        from_json({"shape": {"object": "dragon"}})
    bad = tmp_path / "bad.yaml"
    bad.write_text("wheel: {words: [wheel]}\n")
    monkeypatch.setenv(objects.ENV, str(bad))
    with pytest.raises(ValueError, match="'wheel' needs a 'shape'"):
        objects.names()


def test_the_json_form_round_trips_and_checks_its_keys():
    programs = [
        {"column": [{"draw": "star", "points": 5}, {"draw": "heart", "scale": 0.6}], "gap": 0.0},
        {"grid": [{"draw": "circle"}], "rows": 2, "columns": 3},
        {"ring": [{"draw": "line", "rotate": 90}], "count": 12, "turn": True},
        {"around": {"ring": [{"draw": "dot"}], "count": 9}, "of": {"object": "house"}},
    ]
    for shape in programs:
        program = from_json({"target": "t", "shape": shape})
        assert to_json(program)["shape"] == shape
        assert validate_program({"target": "t", "shape": shape}).shape == program.shape
    for bad, why in [({"ring": [{"draw": "dot"}], "rows": 2}, "takes no rows"),
                     ({"union": [{"draw": "dot"}], "count": 2}, "takes no count"),
                     ({"grid": [{"draw": "dot"}], "count": 7, "rows": 2, "columns": 3}, "do not fit a grid of 2 x 3"),
                     ({"object": "house", "sides": 3}, "takes no sides")]:
        with pytest.raises(ValueError, match=why):
            from_json({"shape": bad})


def test_the_schema_and_grammar_come_from_the_language():
    node = PROGRAM_SCHEMA["$defs"]["node"]["anyOf"]
    keys = {next(iter(choice["required"])) for choice in node}
    assert keys == {"draw", "object", "row", "column", "grid", "ring", "union", "inside", "around"}
    objects_enum = next(c for c in node if c["required"] == ["object"])["properties"]["object"]["enum"]
    assert set(objects_enum) == set(objects.names())
    for op in ("row", "column", "grid", "ring", "union", "inside", "around", "object"):
        assert f"\n{op} ::= " in "\n" + PROGRAM_GRAMMAR
    assert all(f'\\"{name}\\"' in PROGRAM_GRAMMAR for name in objects.names())


def test_a_program_with_the_parts_swapped_does_not_answer_a_relation_prompt():
    prompt = "a hexagon above a heart"
    right = from_json({"target": prompt, "shape": {"column": [{"draw": "polygon", "sides": 6}, {"draw": "heart"}]}})
    swapped = from_json({"target": prompt, "shape": {"column": [{"draw": "heart"}, {"draw": "polygon", "sides": 6}]}})
    assert check_answers_prompt(prompt, right) is right
    with pytest.raises(LLMReplyError, match="does not answer the prompt"):
        check_answers_prompt(prompt, swapped)
    prompt = "a drop to the right of a circle"     # parts of about one size: the drawings are close
    swapped = from_json({"target": prompt, "shape": {"row": [{"draw": "drop"}, {"draw": "circle"}]}})
    with pytest.raises(LLMReplyError, match="where that has the circle, the program has the drop"):
        check_answers_prompt(prompt, swapped)
    inner = from_json({"target": "p", "shape": {"inside": {"draw": "drop"}, "of": {"draw": "circle"}}})
    assert check_answers_prompt("a drop inside a circle", inner) is inner
    house = from_json({"target": "a cottage", "shape": {"object": "house"}})
    assert check_answers_prompt("a cottage", house) is house
    with pytest.raises(LLMReplyError, match="does not answer the prompt"):
        check_answers_prompt("a cottage", from_json({"target": "a cottage", "shape": {"object": "car"}}))


def test_the_program_json_is_printed_for_an_object_by_name():
    assert json.dumps(node_to_json(parse_shape_prompt("draw me a sail boat").shape)) == '{"object": "sailboat"}'


def test_a_program_naming_an_unknown_object_is_re_asked_once_then_refused():
    from lgpf_pattern_synth.shape_program import request_program
    dragon = json.dumps({"target": "a cottage", "shape": {"object": "dragon"}})
    house = json.dumps({"target": "a cottage", "shape": {"object": "house"}})
    client = scripted_llm(dragon, house)
    assert node_to_json(request_program("a cottage", client, structured="json_schema").shape) == {"object": "house"}
    assert len(client.asked) == 2 and "'dragon' is not one of" in client.asked[1][-1]["content"]
    with pytest.raises(LLMReplyError, match=r"in two tries \(first: .*'dragon' is not one of"):
        request_program("a cottage", scripted_llm(dragon, dragon), structured="json_schema")
