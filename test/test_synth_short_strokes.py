"""Short strokes get enough goals to read as strokes, and bold lanes keep a shape's openings open
(geometry.SHORT_STROKE_GOALS, geometry.shape_opening, lane_strokes(..., inward=True))."""
import numpy as np
import pytest

from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_pattern_synth.builtin_shapes import shape_strokes
from lgpf_pattern_synth.geometry import (OPENING_SPACINGS, SHORT_STROKE_GOALS, image_to_world,
                                         lane_strokes, min_pairwise_distance, resample_to_k,
                                         shape_opening)


def _on(points, stroke, tol=1e-6):
    """How many points lie on the polyline."""
    a, v = stroke[:-1], np.diff(stroke, axis=0)
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * v[None]).sum(-1) / (v * v).sum(-1)[None], 0.0, 1.0)
    dist = np.linalg.norm(rel - t[..., None] * v[None], axis=-1).min(axis=1)
    return int((dist <= tol).sum())


def _circle(n=200, r=2.0):
    t = np.linspace(0.0, 2 * np.pi, n)
    return np.column_stack((r * np.cos(t), r * np.sin(t)))


def test_a_short_stroke_through_a_loop_gets_its_goals_evenly_not_just_its_ends():
    # A tail crossing a loop, as in a Q: walked after the loop it kept only its two end anchors.
    tail = np.array([[1.0, -1.0], [2.2, -2.2]])
    strokes = [_circle(), tail]
    k, spacing = 20, 0.45
    goals = resample_to_k(strokes, k, spacing)
    assert goals.shape == (k, 2) and min_pairwise_distance(goals) >= spacing * (1 - 1e-9)
    length = np.linalg.norm(tail[1] - tail[0])
    share = k * length / (length + 4 * np.pi)
    expected = min(SHORT_STROKE_GOALS, int(np.ceil(share)) + 1)
    assert expected >= 3 and _on(goals, tail) == expected
    on_tail = goals[[_on(g[None], tail) == 1 for g in goals]]
    steps = np.sort(np.linalg.norm(on_tail - tail[0], axis=1))
    assert np.allclose(np.diff(steps), length / (expected - 1))          # evenly, ends included


def test_the_tail_of_a_q_at_k20_has_more_than_its_end_points():
    cfg = SynthConfig(robots=20)
    goals = synthesize("the letter Q", cfg)
    tail = image_to_world(shape_strokes("Q"), cfg.half_width, cfg.margin)[1]
    assert _on(goals, tail) >= 3
    assert min_pairwise_distance(goals) >= cfg.min_spacing


def test_long_strokes_and_strokes_too_short_for_the_spacing_are_left_to_the_walk():
    line = [np.array([[-2.0, 0.0], [2.0, 0.0]])]
    goals = resample_to_k(line, 9, 0.45)
    assert np.allclose(np.diff(np.sort(goals[:, 0])), 0.5)                 # as before: even
    bar = [np.array([[-2.0, 0.0], [2.0, 0.0]]), np.array([[0.0, 0.0], [0.0, 0.5]])]
    goals = resample_to_k(bar, 8, 0.45)                                     # 0.5 holds 2 goals only
    assert _on(goals, bar[1]) <= 2 and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)


def test_shape_opening():
    c = image_to_world(shape_strokes("C"))
    top, bottom = c[0][0], c[0][-1]
    assert shape_opening(c) == pytest.approx(np.linalg.norm(top - bottom))
    assert shape_opening(image_to_world(shape_strokes("O"))) == np.inf
    assert shape_opening(image_to_world(shape_strokes("L"))) == np.inf     # joined corner: one stroke
    assert shape_opening([np.array([[0.0, 0.0], [1.0, 0.0]])]) == np.inf  # a bar's own two ends
    two = [np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 0.3], [1.0, 0.3]])]
    assert shape_opening(two) == pytest.approx(0.3)


def test_inward_lanes_lie_inside_and_stop_short_of_free_ends():
    t = np.linspace(0.25 * np.pi, 1.75 * np.pi, 100)                      # a C, open to the right
    arc = np.column_stack((2 * np.cos(t), 2 * np.sin(t)))
    lanes = lane_strokes([arc], 2, 0.5, inward=True)
    assert len(lanes) == 2 and np.array_equal(lanes[0], arc)
    inner = lanes[1]
    assert np.allclose(np.linalg.norm(inner, axis=1), 1.5, atol=1e-3)     # inside, one spacing in
    ends = np.linalg.norm(inner[[0, -1]], axis=1)
    assert np.allclose(ends, 1.5, atol=1e-3)
    # Cut back by a spacing (0.5 of arc at radius 1.5) at each end, so the mouth stays as wide.
    angles = np.sort(np.mod(np.arctan2(inner[[0, -1], 1], inner[[0, -1], 0]), 2 * np.pi))
    assert angles[0] == pytest.approx(0.25 * np.pi + 0.5 / 1.5, abs=0.02)   # (a polygon)
    assert angles[1] == pytest.approx(1.75 * np.pi - 0.5 / 1.5, abs=0.02)
    with pytest.raises(ValueError):
        lane_strokes([arc], 3, 0.5, inward=True)


def test_a_bold_c_keeps_its_mouth_open():
    cfg = SynthConfig(robots=30)                      # one lane holds 29: the C is drawn bold
    goals = synthesize("the letter C", cfg)
    assert goals.shape == (30, 2) and min_pairwise_distance(goals) >= cfg.min_spacing
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9
    spacing = min_pairwise_distance(goals)
    right = goals[goals[:, 0] > goals[:, 0].max() - 1.0]
    upper, lower = right[right[:, 1] > 0], right[right[:, 1] < 0]
    mouth = np.linalg.norm(upper[:, None] - lower[None], axis=-1).min()
    assert mouth >= OPENING_SPACINGS * spacing       # centred lanes left 2.9 spacings here
    # Still bold: more goals than one lane holds, some of them off the thin C.
    thin = image_to_world(shape_strokes("C"), cfg.half_width, cfg.margin)[0] * (cfg.arena_limit / 2.6)
    assert _on(goals, thin, tol=1e-3) < 30


def test_where_every_stroke_is_short_none_is_fixed_and_the_walk_spaces_them_all():
    # An E for 10 robots: each bar's share is under 3, so each would fix its ends and more, 11 goals
    # for 10 in all, and the stem kept only its two ends and the middle bar's end.
    from lgpf_pattern_synth import geometry
    cfg = SynthConfig(robots=10)
    strokes = image_to_world(shape_strokes("E"), cfg.half_width, cfg.margin)
    dense = geometry._densify(strokes, np.inf)
    total = sum(arc[-1] for _, arc in dense)
    assert all(10 * arc[-1] / total < SHORT_STROKE_GOALS - 1 for _, arc in dense[1:])   # the bars are short
    assert len(geometry._short_stroke_points(dense, 10, cfg.min_spacing)) == 0
    goals = synthesize("the letter E", cfg)
    stem = strokes[0]
    assert _on(goals, stem) == 5          # its ends, the middle bar's end and one goal on each half
    assert min_pairwise_distance(goals) >= cfg.min_spacing
