"""Geometric fidelity against built-in outlines, on patterns with known answers."""
import numpy as np
import pytest

from lgpf_pattern_synth import SynthConfig, synthesize
from lgpf_pattern_synth.builtin_shapes import shape_strokes
from lgpf_pattern_synth.quality.fidelity import fidelity, reference_samples


def test_a_shape_against_its_own_reference_scores_perfectly():
    for name in ("R", "ellipse", "star"):
        strokes = shape_strokes(name)
        f = fidelity(reference_samples(strokes), strokes, points_y_up=False)
        assert f.chamfer == pytest.approx(0.0, abs=1e-12)
        assert f.hausdorff == pytest.approx(0.0, abs=1e-12)
        assert f.coverage == 1.0


def test_the_builtin_letter_is_close_to_its_own_outline_and_far_from_another():
    goals = synthesize("the letter R", SynthConfig(robots=20))
    own = fidelity(goals, shape_strokes("R"))
    other = fidelity(goals, shape_strokes("E"))
    assert own.chamfer < 0.04 and own.coverage > 0.9
    assert other.chamfer > 2 * own.chamfer and other.coverage < own.coverage


def test_random_scatter_is_far_from_the_outline():
    strokes = shape_strokes("K")
    good = fidelity(synthesize("the letter K", SynthConfig(robots=20)), strokes)
    rng = np.random.default_rng(1)
    scatter = [fidelity(rng.uniform(-2.6, 2.6, (20, 2)), strokes) for _ in range(5)]
    assert all(s.chamfer > 2 * good.chamfer for s in scatter)
    assert all(s.coverage < 0.7 for s in scatter)
    assert np.mean([s.spacing_cv for s in scatter]) > 2 * good.spacing_cv


def test_placement_and_scale_do_not_count():
    goals = synthesize("the letter Z", SynthConfig(robots=15))
    base = fidelity(goals, shape_strokes("Z"))
    moved = fidelity(goals * 0.5 + np.array([1.0, -0.7]), shape_strokes("Z"))
    for field in ("chamfer", "hausdorff", "coverage", "spacing_cv"):
        assert getattr(moved, field) == pytest.approx(getattr(base, field), rel=1e-9, abs=1e-12)


def test_spacing_uniformity():
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    even = np.column_stack((np.cos(t), np.sin(t)))
    bunched = np.column_stack((np.cos(t ** 1.5 / (2 * np.pi) ** 0.5), np.sin(t ** 1.5 / (2 * np.pi) ** 0.5)))
    circle = shape_strokes("circle")
    assert fidelity(even, circle).spacing_cv < 0.01
    assert fidelity(bunched, circle).spacing_cv > 0.2
    # Half a circle is stretched to the whole circle's size, and still leaves most of it uncovered.
    half = fidelity(even[:12], circle)
    assert half.coverage < 0.6 and half.chamfer > 0.1


def test_a_single_point_is_rejected():
    with pytest.raises(ValueError, match="at least two distinct points"):
        fidelity(np.zeros((3, 2)), shape_strokes("circle"))
