"""Bold shapes: when K goals do not fit along a shape's strokes at the minimum spacing even grown
to the arena limit, the strokes are drawn several lanes thick instead of raising ShapeDoesNotFit."""
import string

import numpy as np
import pytest

from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, synthesize
from lgpf_pattern_synth.geometry import lane_strokes, min_pairwise_distance, resample_to_k


def _check(goals, k, cfg):
    assert goals.shape == (k, 2) and np.isfinite(goals).all()
    assert min_pairwise_distance(goals) >= cfg.min_spacing * (1 - 1e-9)
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9
    assert len(np.unique(goals.round(9), axis=0)) == k


@pytest.mark.parametrize("letter", ["I", "L"])
def test_a_k30_i_and_l_fit_the_default_arena_drawn_bold(letter):
    cfg = SynthConfig(robots=30)
    goals = synthesize(f"the letter {letter}", cfg)
    _check(goals, 30, cfg)
    # More than one lane: the stem has goals side by side, not one column.
    stem = goals[goals[:, 1] > 0.5]
    assert len(np.unique(stem[:, 0].round(3))) >= 2


def test_every_letter_fits_at_k15_20_30_in_the_default_arena():
    for k in (15, 20, 30):
        cfg = SynthConfig(robots=k)
        for letter in string.ascii_uppercase:
            _check(synthesize(f"the letter {letter}", cfg), k, cfg)


def test_a_bold_i_still_reads_as_a_tall_bar():
    goals = synthesize("the letter I", SynthConfig(robots=30))
    width, height = np.ptp(goals, axis=0)
    assert height > 2.5 * width and height > 4.0


def test_a_line_too_short_for_one_lane_gets_two_lanes_inside_the_limit():
    line = [np.array([[-1.0, 0.0], [1.0, 0.0]])]         # one lane at the limit (2.0): 9 goals
    with pytest.raises(ShapeDoesNotFit):
        resample_to_k(line, 14, min_spacing=0.45, max_scale=2.0)
    goals = resample_to_k(line, 14, min_spacing=0.45, max_scale=2.0, max_lanes=2)
    assert goals.shape == (14, 2) and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    assert np.abs(goals).max() <= 2.0 + 1e-9
    rows = np.unique(goals[:, 1].round(6))
    assert len(rows) == 2 and rows[1] - rows[0] >= 0.45 * (1 - 1e-9)


def test_lanes_are_offset_curves_at_the_spacing():
    segment = [np.array([[0.0, 0.0], [4.0, 0.0]])]
    assert lane_strokes(segment, 1, 0.5)[0].tolist() == segment[0].tolist()
    two = lane_strokes(segment, 2, 0.5)
    assert len(two) == 1 and np.allclose(two[0][0], two[0][-1])          # one closed outline
    assert set(np.abs(two[0][:, 1]).round(9)) == {0.25}                   # at +-spacing/2
    three = lane_strokes(segment, 3, 0.5)
    ys = sorted(set(np.concatenate(three)[:, 1].round(9)))
    assert ys == [-0.5, 0.0, 0.5]                                         # the stroke itself and +-spacing


def test_impossible_k_still_raises_with_an_honest_largest_k():
    cfg = SynthConfig(robots=60)
    with pytest.raises(ShapeDoesNotFit, match=r"lanes thick.*use at most \d+ robots") as info:
        synthesize("the letter I", cfg)
    largest = info.value.largest_k
    assert 30 <= largest < 60
    goals = synthesize("the letter I", SynthConfig(robots=largest))
    _check(goals, largest, cfg)
    with pytest.raises(ShapeDoesNotFit):
        synthesize("the letter I", SynthConfig(robots=largest + 1))


def test_max_lanes_1_keeps_the_old_limit():
    with pytest.raises(ShapeDoesNotFit) as info:
        synthesize("the letter I", SynthConfig(robots=30, max_lanes=1))
    assert info.value.largest_k == 13
    with pytest.raises(ValueError, match="max_lanes"):
        SynthConfig(max_lanes=0)


@pytest.mark.parametrize("seed", range(6))
def test_random_strokes_drawn_bold_keep_spacing_and_limit(seed):
    rng = np.random.default_rng(seed)
    strokes = [rng.uniform(-1.0, 1.0, size=(int(rng.integers(2, 6)), 2)) for _ in range(int(rng.integers(1, 4)))]
    limit = 2.0 * float(np.abs(np.concatenate(strokes)).max())
    k = 40
    try:
        goals = resample_to_k(strokes, k, min_spacing=0.45, max_scale=2.0, max_lanes=3)
    except ShapeDoesNotFit as exc:
        assert exc.largest_k is not None and 1 <= exc.largest_k < k
        goals = resample_to_k(strokes, exc.largest_k, min_spacing=0.45, max_scale=2.0, max_lanes=3)
        k = exc.largest_k
    assert len(goals) == k and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    assert np.abs(goals).max() <= limit + 1e-9


def test_straight_free_ends_are_carried_on_by_the_outer_lane_offset():
    ell = [np.array([[0.0, 4.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [2.0, 0.0]])]
    lanes = lane_strokes(ell, 3, 0.5)
    pts = np.concatenate(lanes)
    assert np.isclose(pts[:, 0].max(), 2.5) and np.isclose(pts[:, 1].max(), 4.5)   # foot and stem, + 0.5
    middle = lanes[-1]                                                             # the centre line, carried on too
    assert {tuple(middle[0].round(9)), tuple(middle[-1].round(9))} == {(0.0, 4.5), (2.5, 0.0)}
    tee = [np.array([[0.0, 0.0], [0.0, 4.0]]), np.array([[0.0, 2.0], [2.0, 2.0]])]
    bar = lane_strokes(tee, 3, 0.5)[-1]                                            # ends on the stem: not carried on there
    assert np.isclose(bar[:, 0].min(), 0.0) and np.isclose(bar[:, 0].max(), 2.5)
    t = np.linspace(0.0, np.pi, 60)
    arc = [np.c_[np.cos(t), np.sin(t)]]                                            # curled ends stay where they are
    assert np.concatenate(lane_strokes(arc, 3, 0.25))[:, 1].min() > -0.05           # not -0.25: the flat cap only
