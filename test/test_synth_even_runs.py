"""Goals move between the runs along the strokes so that no run is left with gaps much longer than
the rest (geometry._even_runs, EVEN_FRACTION, EVEN_GAIN)."""
import numpy as np
import pytest

import lgpf_pattern_synth.geometry as geometry
from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_pattern_synth.geometry import EVEN_FRACTION, min_pairwise_distance, resample_to_k

# A P-like shape: a stem, and a bowl from its top back to its middle (the junction is no vertex
# of the stem, so the stem is two runs: above and below the junction).
STEM = np.array([[0.0, 5.0], [0.0, -5.0]])
BOWL = np.array([[0.0, 5.0], [3.0, 5.0], [4.0, 4.0], [4.0, 1.0], [3.0, 0.0], [0.0, 0.0]])


def _lower_stem_gaps(points):
    """Gaps between consecutive goals on the stem from the junction (0, 0) down to its end."""
    on = points[(np.abs(points[:, 0]) < 1e-6) & (points[:, 1] < 1e-6)]
    return np.diff(np.sort(on[:, 1]))


def _without_evening(monkeypatch, *args):
    monkeypatch.setattr(geometry, "EVEN_GAIN", 2.0)   # a ratio can never drop by 200 %
    try:
        return resample_to_k(*args)
    finally:
        monkeypatch.undo()


def test_a_run_left_with_long_gaps_gets_a_goal_from_the_densest_run(monkeypatch):
    k, min_spacing = 11, 0.45
    before = _without_evening(monkeypatch, [STEM, BOWL], k, min_spacing)
    after = resample_to_k([STEM, BOWL], k, min_spacing)
    assert len(after) == k
    # The walk left the stem below the bowl two gaps of 2.5; now three of 5/3.
    np.testing.assert_allclose(_lower_stem_gaps(before), [2.5, 2.5])
    np.testing.assert_allclose(_lower_stem_gaps(after), [5 / 3] * 3, atol=1e-9)
    # The goals came closer only down to EVEN_FRACTION of the walk's spacing.
    assert min_pairwise_distance(after) >= EVEN_FRACTION * min_pairwise_distance(before) - 1e-9
    assert min_pairwise_distance(after) >= min_spacing


def _nn_ratio(points):
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    nn = d.min(axis=1)
    return nn.max() / nn.min()


@pytest.mark.parametrize("k", range(10, 20))
def test_evening_never_crowds_goals_below_the_floor_and_never_makes_spacing_less_even(monkeypatch, k):
    before = _without_evening(monkeypatch, [STEM, BOWL], k, 0.45)
    after = resample_to_k([STEM, BOWL], k, 0.45)
    assert len(after) == k
    assert min_pairwise_distance(after) >= EVEN_FRACTION * min_pairwise_distance(before) - 1e-9
    assert _nn_ratio(after) <= _nn_ratio(before) + 1e-9


@pytest.mark.parametrize("strokes", [
    [np.array([[-3.0, 0.0], [3.0, 0.0]])],                               # one run
    [np.column_stack((2 * np.cos(t), 2 * np.sin(t))) for t in [np.linspace(0, 2 * np.pi, 100)]],
    [np.array([[-2.0, -2.0], [-2.0, 2.0], [2.0, 2.0]])],                  # an L: two equal runs
])
def test_shapes_whose_runs_are_already_even_are_left_as_they_were(monkeypatch, strokes):
    for k in (7, 12, 20):
        before = _without_evening(monkeypatch, strokes, k, 0.3)
        np.testing.assert_array_equal(resample_to_k(strokes, k, 0.3), before)


def test_the_letter_p_at_15_goals_has_the_stem_below_its_bowl_as_dense_as_the_rest():
    goals = synthesize("the letter P", SynthConfig(robots=15))
    assert len(goals) == 15
    stem_x = goals[:, 0].min()
    junction_y = goals[np.abs(goals[:, 0] - stem_x) < 1e-6][:, 1]
    on_stem = np.sort(junction_y)
    gaps = np.diff(on_stem)
    # Was 0.91 above the junction and 1.24 below it; now every gap on the stem within 15 %.
    assert gaps.max() / gaps.min() < 1.15
    assert min_pairwise_distance(goals) >= 3 * 0.15


def test_two_short_runs_side_by_side_each_get_a_goal_at_once():
    """The 5 for 10 robots: its top bar and its stem are two short runs that the walk leaves with
    their corners only; one goal moved at a time cannot fill either (neither move alone lowers
    the ratio by EVEN_GAIN), both filled at once (geometry._allot_runs) can."""
    from lgpf_pattern_synth.builtin_shapes import text_strokes
    from lgpf_pattern_synth.geometry import image_to_world
    cfg = SynthConfig(robots=10)
    (five,) = image_to_world(text_strokes("5"), cfg.half_width, cfg.margin)
    goals = resample_to_k([five], 10, cfg.min_spacing)
    top = five[:, 1].max()
    bar = five[np.abs(five[:, 1] - top) < 1e-9]
    corner = bar[np.argmin(bar[:, 0])]
    stem_end = five[2]   # where the stem meets the bowl (the font's third vertex)
    on_bar = goals[(np.abs(goals[:, 1] - top) < 1e-6) & (goals[:, 0] > corner[0] + 0.1)
                   & (goals[:, 0] < bar[:, 0].max() - 0.1)]
    seg = stem_end - corner
    t = (goals - corner) @ seg / (seg @ seg)
    off = np.abs((goals - corner) @ np.array([-seg[1], seg[0]])) / np.linalg.norm(seg)
    on_stem = goals[(t > 0.1) & (t < 0.9) & (off < 1e-6)]
    assert len(on_bar) == 1 and len(on_stem) == 1
    assert min_pairwise_distance(goals) >= cfg.min_spacing
