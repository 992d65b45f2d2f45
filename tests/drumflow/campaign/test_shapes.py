"""drumflow.campaign.shapes: the per-case measurements cover the truth of model-true profiles, and see departures."""

import numpy as np
import pytest

from drumflow.campaign.shapes import relative_curvature
from drumflow.campaign.synthetic import interval_coverage


@pytest.fixture(scope="module")
def covered():
    return interval_coverage(20, seed0=100).set_index("measure")


@pytest.mark.parametrize("measure", ["layer_curvature", "creep_curvature", "creep_stretch", "creep_length_ratio",
                                     "creep_over_layer_lambda", "layer_slope"])
def test_the_95_percent_intervals_cover_the_truth(covered, measure):
    row = covered.loc[measure]
    assert row["cases"] >= 18
    assert row["covered_95"] >= 0.85


def test_the_intervals_are_narrow_enough_to_decide(covered):
    assert covered.loc["creep_length_ratio", "median_half_width_95"] < 0.15
    assert covered.loc["layer_slope", "median_half_width_95"] < 0.1 * 0.63
    assert covered.loc["creep_stretch", "median_half_width_95"] < 0.25  # decides |beta - 1| against creep_stretch


def test_the_relative_curvature_is_exact_on_a_parabola():
    """y = 1 + 2 (z - zm) + 0.5 (z - zm)^2 over a span of 4: 2 c span / b = 2 * 0.5 * 4 / 2 = 2."""
    z = np.linspace(-5.0, -1.0, 9)
    y = 1.0 + 2.0 * (z + 3.0) + 0.5 * (z + 3.0) ** 2
    value, stat, p_line, chi2, dof = relative_curvature(z, y, np.full(z.size, 1e-3))
    assert value == pytest.approx(2.0, rel=1e-9)
    assert p_line < 1e-6 and dof == 6


def test_a_concave_creep_is_seen():
    """ln v steepening by half across the window, as the paper-scale profile's creep does."""
    z = np.linspace(-12.0, -4.0, 17)
    k0, k1 = 1.0, 1.5  # decay rate at the top and at the bottom of the window
    c = (k1 - k0) / (2.0 * 8.0)
    lnv = -2.0 + k0 * (z + 4.0) - c * (z + 4.0) ** 2
    value, stat, *_ = relative_curvature(z, lnv, np.full(z.size, 0.02))
    assert value == pytest.approx(-(k1 - k0) / ((k0 + k1) / 2), rel=1e-6)
    assert abs(value) > 5 * stat
