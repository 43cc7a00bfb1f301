"""Where strokes cross, a goal stands on the crossing (geometry.stroke_crossings, anchors of the
resampling next to stroke ends and corners)."""
import numpy as np

from lgpf_pattern_synth import SynthConfig
from lgpf_pattern_synth.builtin_shapes import shape_strokes
from lgpf_pattern_synth.geometry import image_to_world, min_pairwise_distance, resample_to_k, stroke_crossings


def test_crossings_of_two_strokes_and_of_a_stroke_with_itself_not_ends_or_touching_ends():
    x = [np.array([[-1.0, -1.0], [1.0, 1.0]]), np.array([[-1.0, 1.0], [1.0, -1.0]])]
    np.testing.assert_allclose(stroke_crossings(x), [[0.0, 0.0]], atol=1e-12)
    # A figure of eight as one closed stroke crosses itself at its waist.
    t = np.pi / 2 + np.linspace(0.0, 2 * np.pi, 401)          # from the top round and back
    eight = [np.column_stack((np.sin(2 * t) / 2, np.sin(t)))]
    np.testing.assert_allclose(stroke_crossings(eight), [[0.0, 0.0]], atol=1e-9)
    # A T: the stem ends on the bar (its end is an anchor already); an L: two strokes share an end.
    tee = [np.array([[-1.0, 1.0], [1.0, 1.0]]), np.array([[0.0, 1.0], [0.0, -1.0]])]
    ell = [np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]])]
    assert len(stroke_crossings(tee)) == 0 and len(stroke_crossings(ell)) == 0


def test_a_cross_gets_a_goal_on_its_crossing_and_even_arms():
    cross = [np.array([[-2.0, 0.0], [2.0, 0.0]]), np.array([[0.0, -2.0], [0.0, 2.0]])]
    goals = resample_to_k(cross, 9, 0.45)
    assert np.linalg.norm(goals, axis=1).min() < 1e-9                     # the crossing
    radii = np.sort(np.linalg.norm(goals, axis=1))[1:]
    np.testing.assert_allclose(radii, [1.0] * 4 + [2.0] * 4, atol=1e-6)   # each arm: its middle and end


def test_the_letter_x_for_few_robots_has_its_crossing():
    for k in (10, 11):
        cfg = SynthConfig(robots=k)
        goals = resample_to_k(image_to_world(shape_strokes("X"), cfg.half_width, cfg.margin), k, cfg.min_spacing)
        centre = (goals.min(axis=0) + goals.max(axis=0)) / 2.0
        assert np.linalg.norm(goals - centre, axis=1).min() < 1e-6 * cfg.half_width
        assert min_pairwise_distance(goals) >= cfg.min_spacing
