"""Image -> world mapping, ordering loose points into strokes, and resampling to exactly K goals."""
import numpy as np
import pytest

from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, synthesize
from lgpf_pattern_synth.builtin_shapes import shape_strokes
from lgpf_pattern_synth.geometry import (image_to_world, min_pairwise_distance, order_into_strokes,
                                         resample_to_k, shape_anchors, stroke_length)


def _dense(stroke, step=0.01):
    pieces = []
    for a, b in zip(stroke[:-1], stroke[1:]):
        n = max(2, int(np.linalg.norm(b - a) / step) + 1)
        pieces.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return np.concatenate(pieces)


def _distance_to_goals(points, goals):
    return np.linalg.norm(points[:, None, :] - goals[None, :, :], axis=-1).min(axis=1)


# ---------------------------------------------------------------- mapping

def test_image_corners_map_to_the_nominal_placement_with_y_up():
    hw, margin = 3.0, 0.4
    pts = np.array([[0, 0], [512, 0], [512, 512], [0, 512]], dtype=float)
    world = image_to_world(pts, hw, margin)
    np.testing.assert_allclose(world, [[-2.6, 2.6], [2.6, 2.6], [2.6, -2.6], [-2.6, -2.6]])


def test_mapping_centres_the_bounding_box_and_scales_the_larger_side():
    pts = np.array([[100, 300], [300, 300], [300, 400]], dtype=float)   # 200 wide, 100 tall
    world = image_to_world(pts, half_width=5.0, margin=0.4)
    lo, hi = world.min(axis=0), world.max(axis=0)
    np.testing.assert_allclose((lo + hi) / 2, [0, 0], atol=1e-12)
    np.testing.assert_allclose(hi - lo, [9.2, 4.6])
    # image y down -> world y up: the point lowest in the image is lowest in the world
    assert world[2, 1] == pytest.approx(lo[1])


def test_mapping_of_stroke_lists_shares_one_transform():
    a, b = np.array([[0.0, 0.0], [256.0, 0.0]]), np.array([[256.0, 512.0], [512.0, 512.0]])
    wa, wb = image_to_world([a, b], 3.0)
    np.testing.assert_allclose(wa, [[-2.6, 2.6], [0.0, 2.6]])
    np.testing.assert_allclose(wb, [[0.0, -2.6], [2.6, -2.6]])


def test_size_factor_shrinks_the_placement():
    world = image_to_world(np.array([[0.0, 0.0], [512.0, 512.0]]), 3.0, size=0.5)
    assert np.abs(world).max() == pytest.approx(1.3)


# ---------------------------------------------------------------- resampling

@pytest.mark.parametrize("k", [2, 3, 7, 20, 64, 150])
def test_exactly_k_goals_at_least_the_minimum_spacing_apart(k):
    strokes = image_to_world(shape_strokes("spiral"), half_width=12.0)
    goals = resample_to_k(strokes, k, min_spacing=0.45)
    assert goals.shape == (k, 2)
    assert min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)


def test_a_line_gets_evenly_spaced_goals_including_both_ends():
    line = [np.array([[0.0, 0.0], [10.0, 0.0]])]
    goals = resample_to_k(line, 11, min_spacing=0.5)
    xs = np.sort(goals[:, 0])
    np.testing.assert_allclose(xs, np.arange(11.0), atol=2e-3)
    np.testing.assert_allclose(goals[:, 1], 0.0)


def test_a_circle_gets_evenly_spaced_goals():
    t = np.linspace(0, 2 * np.pi, 200)
    circle = [np.column_stack((np.cos(t), np.sin(t))) * 2.0]
    goals = resample_to_k(circle, 24, min_spacing=0.3)
    angles = np.sort(np.arctan2(goals[:, 1], goals[:, 0]))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    assert gaps.max() / gaps.min() < 1.05


@pytest.mark.parametrize("name", ["E", "R", "X", "8", "star", "heart", "arrow", "word:LGPF"])
def test_every_stroke_is_covered(name):
    strokes = image_to_world(shape_strokes(name), half_width=14.0)
    k = 80
    goals = resample_to_k(strokes, k, min_spacing=0.45)
    nearest = np.sort(np.linalg.norm(goals[:, None] - goals[None], axis=-1), axis=1)[:, 1]
    spacing = float(np.median(nearest))
    for stroke in strokes:
        if stroke_length([stroke]) < spacing:
            continue   # a stroke shorter than the spacing may share its goal with a neighbour
        gap = _distance_to_goals(_dense(stroke), goals).max()
        assert gap <= 1.25 * spacing, f"{name}: a stroke is {gap:.2f} from the nearest goal (spacing {spacing:.2f})"


def test_corners_and_stroke_ends_get_goals():
    strokes = image_to_world(shape_strokes("L"), half_width=3.0)
    goals = resample_to_k(strokes, 10, min_spacing=0.45)
    for anchor in shape_anchors(strokes):
        assert _distance_to_goals(anchor[None], goals)[0] < 1e-6


@pytest.mark.parametrize("glyph", list("ACGKLMUVWZ12345679"))
def test_key_points_are_kept_at_low_k_and_the_spacing_holds(glyph):
    # K = 12 is the lowest K the letters are measured at: every stroke end and sharp corner
    # (the M's middle vertex, the ends of a C) is a goal, and the goals keep the minimum spacing.
    strokes = image_to_world(shape_strokes(glyph), half_width=3.0)
    anchors = np.unique(np.round(shape_anchors(strokes), 9), axis=0)
    assert len(anchors) <= 12
    goals = resample_to_k(strokes, 12, min_spacing=0.45)
    assert len(goals) == 12
    assert _distance_to_goals(anchors, goals).max() < 1e-6, f"{glyph}: a key point has no goal"
    assert min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)


def _gaps_top_and_bottom(goals, stroke):
    """Distance between the two goals nearest the top of the U's left arm, and between the two
    nearest its lowest point (goals ordered along the stroke)."""
    dense = _dense(stroke)
    order = np.argsort([np.linalg.norm(dense - g, axis=1).argmin() for g in goals])
    ordered = goals[order]
    gaps = np.linalg.norm(np.diff(ordered, axis=0), axis=1)
    bottom = int(np.argmin(ordered[:-1, 1] + ordered[1:, 1]))
    return gaps[0], gaps[bottom]


@pytest.mark.parametrize("k", [10, 11, 12, 13, 14, 20])
def test_a_u_crowds_its_goals_onto_its_bowl(k, monkeypatch):
    from lgpf_pattern_synth import geometry
    strokes = image_to_world(shape_strokes("U"), half_width=3.0)
    goals = resample_to_k(strokes, k, min_spacing=0.45)
    monkeypatch.setattr(geometry, "HAIRPIN_WEIGHT", 0.0)
    even = resample_to_k(strokes, k, min_spacing=0.45)
    assert len(goals) == k and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    top, bottom = _gaps_top_and_bottom(goals, strokes[0])
    even_top, even_bottom = _gaps_top_and_bottom(even, strokes[0])
    assert bottom < 0.85 * top and even_bottom > 0.9 * even_top
    # half of each vertex's turn is counted on either side of it: the U stays mirror-symmetric
    axis = strokes[0][:, 0].min() + strokes[0][:, 0].max()
    assert _distance_to_goals(goals * [-1.0, 1.0] + [axis, 0.0], goals).max() < 1e-6
    for end in (strokes[0][0], strokes[0][-1]):        # the stroke ends stay goals
        assert _distance_to_goals(end[None], goals)[0] < 1e-6


@pytest.mark.parametrize("glyph", list("VCJSOD2"))
def test_only_a_hairpin_between_two_straight_arms_is_respaced(glyph, monkeypatch):
    # a V turns at a corner, C and O turn too far, J and 2 have one arm, S turns both ways
    from lgpf_pattern_synth import geometry
    strokes = image_to_world(shape_strokes(glyph), half_width=3.0)
    goals = resample_to_k(strokes, 12, min_spacing=0.45)
    monkeypatch.setattr(geometry, "HAIRPIN_WEIGHT", 0.0)
    np.testing.assert_allclose(goals, resample_to_k(strokes, 12, min_spacing=0.45))


def test_a_shape_too_small_is_scaled_up_to_the_limit_before_failing():
    line = [np.array([[-1.0, 0.0], [1.0, 0.0]])]          # 2 units; 9 goals need 8 * 0.45 = 3.6
    goals = resample_to_k(line, 9, min_spacing=0.45, max_scale=2.0)
    assert min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    assert np.abs(goals[:, 0]).max() == pytest.approx(1.8, rel=1e-3)   # scaled by 1.8 <= 2.0


def test_shape_does_not_fit_names_the_largest_k_that_does():
    line = [np.array([[-1.0, 0.0], [1.0, 0.0]])]
    with pytest.raises(ShapeDoesNotFit, match="use at most 9 robots") as info:
        resample_to_k(line, 12, min_spacing=0.45, max_scale=2.0)
    assert info.value.largest_k == 9
    assert len(resample_to_k(line, info.value.largest_k, 0.45, max_scale=2.0)) == 9


def test_the_largest_k_reported_by_synthesize_really_fits():
    cfg = SynthConfig(robots=60)
    with pytest.raises(ShapeDoesNotFit) as info:
        synthesize("the letter T", cfg)
    largest = info.value.largest_k
    assert 5 < largest < 60 and f"at most {largest} robots" in str(info.value)
    goals = synthesize("the letter T", SynthConfig(robots=largest))
    assert len(goals) == largest and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9


# ---------------------------------------------------------------- ordering loose points

def test_shuffled_circle_points_are_ordered_into_one_closed_stroke():
    t = np.linspace(0, 2 * np.pi, 30, endpoint=False)
    pts = np.column_stack((256 + 200 * np.cos(t), 256 + 200 * np.sin(t)))
    rng = np.random.default_rng(0)
    strokes = order_into_strokes(pts[rng.permutation(len(pts))])
    assert len(strokes) == 1
    stroke = strokes[0]
    assert len(stroke) == 31 and np.allclose(stroke[0], stroke[-1])
    steps = np.linalg.norm(np.diff(stroke, axis=0), axis=1)
    assert steps.max() < 1.1 * steps.min()


def test_separate_parts_are_not_joined():
    left = np.column_stack((np.full(10, 100.0), np.linspace(50, 450, 10)))
    right = np.column_stack((np.full(10, 400.0), np.linspace(50, 450, 10)))
    strokes = order_into_strokes(np.vstack([right, left])[::-1])
    assert len(strokes) == 2
    assert sorted(len(s) for s in strokes) == [10, 10]
    for s in strokes:
        assert np.ptp(s[:, 0]) == 0   # each stroke stays on its own line


def test_a_branching_point_set_keeps_its_junction():
    # A "T" drawn as shuffled boxes: the stem meets the bar in the middle.
    bar = np.column_stack((np.linspace(56, 456, 11), np.full(11, 56.0)))
    stem = np.column_stack((np.full(10, 256.0), np.linspace(96, 456, 10)))
    pts = np.vstack([bar, stem])[np.random.default_rng(3).permutation(21)]
    strokes = order_into_strokes(pts)
    assert len(strokes) == 3                      # left arm, right arm, stem
    junction = np.array([256.0, 56.0])
    assert all(min(np.linalg.norm(s[0] - junction), np.linalg.norm(s[-1] - junction)) < 1e-9 for s in strokes)
    total = sum(np.linalg.norm(np.diff(s, axis=0), axis=1).sum() for s in strokes)
    assert total == pytest.approx(400 + 400, rel=1e-6)   # no spurious edges
    goals = resample_to_k(image_to_world(strokes, 3.0), 15, 0.45)
    world_junction = image_to_world([junction[None], *strokes], 3.0)[0][0]
    assert _distance_to_goals(world_junction[None], goals)[0] < 1e-6   # a goal at the junction


# ---------------------------------------------------------------- property test over random strokes

from hypothesis import assume, given, settings, strategies as st  # noqa: E402

coord = st.floats(-2.0, 2.0, allow_nan=False)
polyline = st.lists(st.tuples(coord, coord), min_size=2, max_size=6)


@settings(max_examples=60, deadline=None)
@given(st.lists(polyline, min_size=1, max_size=3), st.integers(2, 30))
def test_random_strokes_give_exactly_k_on_the_shape_or_an_honest_largest_k(raw, k):
    strokes = [np.array(s, dtype=float) for s in raw]
    allpts = np.concatenate(strokes)
    assume(np.ptp(allpts, axis=0).max() > 0.2)
    min_spacing, max_scale = 0.3, 1.5
    try:
        goals = resample_to_k(strokes, k, min_spacing, max_scale=max_scale)
    except ShapeDoesNotFit as exc:
        assert exc.largest_k is not None and 1 <= exc.largest_k < k
        fewer = resample_to_k(strokes, exc.largest_k, min_spacing, max_scale=max_scale)
        assert len(fewer) == exc.largest_k
        return
    assert goals.shape == (k, 2)
    assert min_pairwise_distance(goals) >= min_spacing
    # Every goal lies on the strokes, scaled about the origin by one s in [1, max_scale].
    from scipy.spatial import cKDTree
    tree = cKDTree(np.concatenate([_dense(s, step=0.002) for s in strokes]))

    def off_shape(scale):
        return tree.query(goals / scale)[0].max()
    grid = np.linspace(1.0, max_scale, 101)
    best = grid[np.argmin([off_shape(s) for s in grid])]
    fine = np.linspace(max(1.0, best - 0.01), min(max_scale, best + 0.01), 101)
    assert min(off_shape(s) for s in fine) < 0.01


@settings(max_examples=200, deadline=None)
@given(st.tuples(coord, coord), st.tuples(st.floats(-1e-4, 1e-4), st.floats(-1e-4, 1e-4)),
       st.sampled_from([1e-8, 1e-9, 1e-3]))
def test_same_point_is_np_allclose_for_two_points(a, delta, atol):
    from lgpf_pattern_synth.geometry import _same_point
    a = np.array(a)
    for b in (a + np.array(delta), a + np.array(delta) * 1e-5, a.copy()):
        assert _same_point(a, b, atol=atol) == np.allclose(a, b, atol=atol)


def test_row_lengths_are_np_linalg_norm_to_the_last_bit():
    from lgpf_pattern_synth.geometry import _row_lengths
    rows = np.random.default_rng(0).normal(size=(1000, 2)) * np.logspace(-6, 6, 1000)[:, None]
    np.testing.assert_array_equal(_row_lengths(rows), np.linalg.norm(rows, axis=1))
