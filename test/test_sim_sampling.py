"""Poisson-disc sampling: spacing, bounds, determinism and the error when points cannot fit."""
import numpy as np
import pytest
from scipy.spatial.distance import pdist

from lgpf_sim.world.sampling import SamplingError, poisson_disc


@pytest.mark.parametrize("n, spacing, half_width",
                         [(30, 0.675, 3.0), (30, 0.315, 3.0), (300, 0.315, 6.0), (1, 1.0, 1.0)])
def test_points_are_spaced_and_inside_the_arena(n, spacing, half_width):
    points = poisson_disc(n, spacing, half_width, np.random.default_rng(0))
    assert points.shape == (n, 2)
    assert np.abs(points).max() <= half_width
    if n > 1:
        assert pdist(points).min() >= spacing


def test_same_seed_same_points():
    a = poisson_disc(20, 0.5, 3.0, np.random.default_rng(7))
    b = poisson_disc(20, 0.5, 3.0, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


def test_too_many_points_raise_a_readable_error():
    with pytest.raises(SamplingError, match=r"100 points at spacing 0\.675.*larger arena"):
        poisson_disc(100, 0.675, 3.0, np.random.default_rng(0))
    with pytest.raises(SamplingError, match="cannot place"):
        poisson_disc(10_000, 0.675, 3.0, np.random.default_rng(0))
    assert issubclass(SamplingError, ValueError)
