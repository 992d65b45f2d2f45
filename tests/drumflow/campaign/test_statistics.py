"""drumflow.campaign.statistics: intervals, verdicts from them, weighted fits and what would decide, by hand."""

import doctest
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drumflow.campaign import statistics
from drumflow.campaign.statistics import (
    Estimate,
    birge_scale,
    chi2_pvalue,
    verdict_from_interval,
    weighted_mean,
    weighted_polynomial,
)


def test_docstring_examples():
    assert doctest.testmod(statistics).failed == 0


def test_the_interval_adds_statistics_and_systematics_in_quadrature():
    est = Estimate(1.0, 0.03, 0.04)
    assert est.err == pytest.approx(0.05)
    assert est.interval == pytest.approx((1.0 - 1.959964 * 0.05, 1.0 + 1.959964 * 0.05), rel=1e-6)


@pytest.mark.parametrize(("value", "err", "verdict"), [
    (0.0, 0.01, "holds"),
    (0.08, 0.005, "holds"),       # 0.08 +- 0.0098 inside +-0.1
    (0.095, 0.005, "inconclusive"),
    (0.3, 0.05, "fails"),          # 0.3 - 0.098 > 0.1
    (-0.3, 0.05, "fails"),
    (0.0, 0.2, "inconclusive"),    # too wide to say
])
def test_verdicts_from_the_interval(value, err, verdict):
    assert verdict_from_interval(Estimate(value, err), 0.0, 0.1) == verdict


def test_a_tolerance_must_be_positive():
    with pytest.raises(ValueError, match="tolerance=0"):
        verdict_from_interval(Estimate(0.0, 1.0), 0.0, 0.0)


def test_weighted_mean_and_birge_by_hand():
    est, chi2, dof = weighted_mean([1.0, 2.0, 3.0], [0.1, 0.1, 0.1])
    assert est.value == pytest.approx(2.0)
    assert chi2 == pytest.approx(200.0) and dof == 2
    assert est.stat_err == pytest.approx(0.1 / math.sqrt(3) * math.sqrt(100.0))
    assert birge_scale(0.5, 2) == 1.0


def test_weighted_polynomial_recovers_a_quadratic_and_its_errors():
    rng = np.random.default_rng(3)
    x = np.linspace(-2.0, 2.0, 41)
    err = np.full(x.size, 0.01)
    pulls = []
    for _ in range(200):
        y = 1.0 + 0.5 * x + 0.2 * x**2 + err * rng.standard_normal(x.size)
        coef, cov, chi2, dof = weighted_polynomial(x, y, err, 2)
        pulls.append((coef[2] - 0.2) / math.sqrt(cov[2, 2]))
    assert dof == 38
    assert_allclose(np.std(pulls), 1.0, atol=0.12)  # the stated error is the real one


def test_chi2_pvalue_with_its_real_degrees_of_freedom():
    assert chi2_pvalue(10.0, 10) == pytest.approx(0.4405, abs=1e-4)
    assert chi2_pvalue(3.0, 0) is None
