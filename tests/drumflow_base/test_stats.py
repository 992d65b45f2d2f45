"""drumflow_base.stats: Birge widening, weighted fits, p-values, verdicts and JSON-safe values, by hand, against known truths and at their edges."""

import doctest
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import drumflow_base.stats
from drumflow_base.stats import (
    birge_scale,
    birge_variance,
    chi2_pvalue,
    json_safe,
    verdict_from_bounds,
    weighted_line,
    weighted_linear_fit,
    weighted_polynomial,
)


def test_docstring_examples():
    result = doctest.testmod(drumflow_base.stats)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(("chi2", "dof", "scale"), [
    (4.0, 1, 2.0),      # chi2/dof = 4: errors twice as large
    (36.0, 4, 3.0),     # chi2/dof = 9
    (10.0, 10, 1.0),    # scatter as stated
    (0.5, 10, 1.0),     # smaller scatter never narrows
    (0.0, 3, 1.0),
    (7.0, 0, 1.0),      # no degrees of freedom: nothing to judge by
    (7.0, -2, 1.0),
    (math.inf, 2, math.inf),
])
def test_birge_scale_by_hand(chi2, dof, scale):
    assert birge_scale(chi2, dof) == scale
    assert birge_variance(chi2, dof) == scale**2


def test_birge_variance_is_the_reduced_chi2_above_one():
    assert birge_variance(12.0, 3) == 4.0
    assert birge_variance(3.0000001, 3) > 1.0
    assert birge_scale(2.0, 1) == pytest.approx(math.sqrt(2.0), rel=1e-15)


def test_a_nan_chi2_does_not_widen():
    assert birge_variance(math.nan, 3) == 1.0 and birge_scale(math.nan, 3) == 1.0


def test_a_line_through_exact_points_has_chi2_zero_and_the_slope():
    x = np.array([-3.0, -1.0, 0.5, 2.0, 7.0])
    coef, _, chi2, dof = weighted_line(x, 0.25 - 1.5 * x, [0.1, 0.2, 0.1, 0.3, 0.5])
    assert_allclose(coef, [0.25, -1.5], rtol=0, atol=1e-13)
    assert chi2 == pytest.approx(0.0, abs=1e-24) and dof == 3


def test_the_line_covariance_is_the_analytic_one():
    # var(a) = Sxx / D, var(b) = S / D, cov(a, b) = -Sx / D, D = S Sxx - Sx^2, sums weighted by 1/err^2
    rng = np.random.default_rng(7)
    x = rng.uniform(-4.0, 1.0, 12)
    err = rng.uniform(0.05, 0.5, 12)
    _, cov, _, _ = weighted_line(x, rng.normal(size=12), err)
    w = 1.0 / err**2
    S, Sx, Sxx = w.sum(), (w * x).sum(), (w * x * x).sum()
    D = S * Sxx - Sx**2
    assert_allclose(cov, [[Sxx / D, -Sx / D], [-Sx / D, S / D]], rtol=1e-12)


def test_the_line_by_hand_with_a_chi2():
    # y = 0, 2, 1 at x = 0, 1, 2, unit errors: b = 1/2, a = 1/2, residuals -1/2, 1, -1/2, chi2 = 3/2
    coef, cov, chi2, dof = weighted_line([0.0, 1.0, 2.0], [0.0, 2.0, 1.0], [1.0, 1.0, 1.0])
    assert_allclose(coef, [0.5, 0.5], rtol=1e-14)
    assert chi2 == pytest.approx(1.5, rel=1e-14) and dof == 1
    assert_allclose(cov, [[5 / 6, -0.5], [-0.5, 0.5]], rtol=1e-14)


def test_a_point_with_a_large_error_hardly_counts():
    x, y = [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 30.0]
    coef, _, chi2, _ = weighted_line(x, y, [1.0, 1.0, 1.0, 1e6])
    assert_allclose(coef, [0.0, 1.0], atol=1e-9)
    assert chi2 == pytest.approx((30.0 - 3.0) ** 2 / 1e12, rel=1e-3)


def test_the_polynomial_agrees_with_numpy_polyfit():
    rng = np.random.default_rng(11)
    x = np.linspace(-2.0, 3.0, 25)
    err = rng.uniform(0.01, 0.1, x.size)
    y = 1.0 - 0.5 * x + 0.3 * x**2 + err * rng.standard_normal(x.size)
    coef, cov, chi2, dof = weighted_polynomial(x, y, err, 2, x0=0.5)
    ref, ref_cov = np.polyfit(x - 0.5, y, 2, w=1.0 / err, cov="unscaled")
    assert_allclose(coef, ref[::-1], rtol=1e-10)
    assert_allclose(cov, ref_cov[::-1, ::-1], rtol=1e-8)
    assert chi2 == pytest.approx(float(np.sum(((np.polyval(ref, x - 0.5) - y) / err) ** 2)), rel=1e-10)
    assert dof == 22


def test_expanding_about_x0_shifts_the_coefficients_only():
    x = np.array([1.0, 2.0, 4.0, 5.0])
    y = 3.0 + 2.0 * x
    (a0, b0), *_ = weighted_line(x, y, np.ones(4))
    (a3, b3), _, chi2, _ = weighted_polynomial(x, y, np.ones(4), 1, x0=3.0)
    assert b3 == pytest.approx(b0) and a3 == pytest.approx(a0 + 3.0 * b0) and chi2 == pytest.approx(0.0, abs=1e-20)


def test_as_many_points_as_parameters_leaves_no_dof_and_nan_data_give_nan():
    coef, _, chi2, dof = weighted_polynomial([0.0, 1.0, 2.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], 2)
    assert_allclose(coef, [1.0, -2.0, 1.0], atol=1e-12)
    assert dof == 0 and chi2 == pytest.approx(0.0, abs=1e-20) and birge_scale(chi2, dof) == 1.0
    coef, _, chi2, _ = weighted_line([0.0, 1.0, 2.0], [1.0, np.nan, 5.0], [1.0, 1.0, 1.0])
    assert np.isnan(coef).all() and math.isnan(chi2)


def test_the_linear_fit_of_one_column_of_ones_is_the_weighted_mean():
    # weights 1, 1/4, 1/16: mean = (1 + 4/4 + 10/16) / (21/16) = 42/21 = 2, variance 16/21
    coef, cov, chi2, dof = weighted_linear_fit(np.ones((3, 1)), [1.0, 4.0, 10.0], [1.0, 2.0, 4.0])
    assert_allclose(coef, [2.0], rtol=1e-14)
    assert_allclose(cov, [[16.0 / 21.0]], rtol=1e-14)
    # residuals -1, 2, 8 over errors 1, 2, 4: chi2 = 1 + 1 + 4
    assert chi2 == pytest.approx(6.0, rel=1e-14) and dof == 2


def test_an_exact_two_point_fit_has_chi2_zero_and_the_inverse_normal_matrix_as_covariance():
    # y = a x + b x^2 through (1, 2) and (2, 2), errors 1 and 2: a = 3, b = -1; the weighted rows are
    # (1, 1) and (1, 2), A^T W A = [[2, 3], [3, 5]] of determinant 1, so the covariance is [[5, -3], [-3, 2]]
    coef, cov, chi2, dof = weighted_linear_fit([[1.0, 1.0], [2.0, 4.0]], [2.0, 2.0], [1.0, 2.0])
    assert_allclose(coef, [3.0, -1.0], rtol=1e-13)
    assert_allclose(cov, [[5.0, -3.0], [-3.0, 2.0]], rtol=1e-13)
    assert chi2 == pytest.approx(0.0, abs=1e-24) and dof == 0


def test_a_line_through_the_origin_by_hand():
    # y = b x at x = 1, 2, 3, y = 1, 2, 2, unit errors: b = Sxy / Sxx = 11/14, var(b) = 1/14,
    # residuals 3/14, 6/14, -5/14, chi2 = 70/196 = 5/14
    coef, cov, chi2, dof = weighted_linear_fit([[1.0], [2.0], [3.0]], [1.0, 2.0, 2.0], [1.0, 1.0, 1.0])
    assert coef[0] == pytest.approx(11.0 / 14.0, rel=1e-14)
    assert cov[0, 0] == pytest.approx(1.0 / 14.0, rel=1e-14)
    assert chi2 == pytest.approx(5.0 / 14.0, rel=1e-13) and dof == 2


def test_the_linear_fit_is_the_polynomial_fit_for_the_powers_of_x_bit_for_bit():
    rng = np.random.default_rng(3)
    x = rng.uniform(-5.0, 2.0, 15)
    y, err = rng.normal(size=15), rng.uniform(0.1, 1.0, 15)
    lin = weighted_linear_fit(np.column_stack([np.ones(15), x - 0.5, (x - 0.5) ** 2]), y, err)
    poly = weighted_polynomial(x, y, err, 2, x0=0.5)
    assert np.array_equal(lin[0], poly[0]) and np.array_equal(lin[1], poly[1]) and lin[2:] == poly[2:]


def test_scaling_every_error_scales_the_covariance_and_chi2_but_not_the_coefficients():
    rng = np.random.default_rng(5)
    design = np.column_stack([np.ones(10), rng.uniform(0.0, 3.0, 10), rng.uniform(-1.0, 1.0, 10)])
    y, err = rng.normal(size=10), rng.uniform(0.1, 0.5, 10)
    coef, cov, chi2, dof = weighted_linear_fit(design, y, err)
    coef3, cov3, chi2_3, dof3 = weighted_linear_fit(design, y, 3.0 * err)
    assert_allclose(coef3, coef, rtol=1e-12)
    assert_allclose(cov3, 9.0 * cov, rtol=1e-12)
    assert chi2_3 == pytest.approx(chi2 / 9.0, rel=1e-12) and dof3 == dof == 7


def test_the_linear_fit_takes_lists_and_gives_nan_for_nan_data():
    coef, cov, chi2, dof = weighted_linear_fit([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]], [1.0, np.nan, 5.0], [1.0, 1.0, 1.0])
    assert np.isnan(coef).all() and math.isnan(chi2) and dof == 1
    assert_allclose(cov, [[5 / 6, -0.5], [-0.5, 0.5]], rtol=1e-14)  # the covariance needs no values


@pytest.mark.parametrize(("design", "y", "err", "match"), [
    ([1.0, 1.0, 1.0], [1.0, 2.0, 3.0], [1.0, 1.0, 1.0], "two-dimensional design"),
    ([[1.0], [1.0], [1.0]], [1.0, 2.0], [1.0, 1.0], r"one value and one error per row.*design \(3, 1\)"),
    ([[1.0], [1.0]], [1.0, 2.0], [1.0, 1.0, 1.0], r"y \(2,\), err \(3,\)"),
    ([[1.0], [1.0]], [[1.0, 2.0]], [[1.0, 1.0]], "one value and one error per row"),
    ([[1.0], [1.0]], [1.0, 2.0], 1.0, "one value and one error per row"),
    ([[1.0], [1.0]], [1.0, 2.0], [1.0, 0.0], r"every error > 0.*\[0\.0\]"),
    ([[1.0], [1.0]], [1.0, 2.0], [-0.5, 1.0], r"every error > 0.*\[-0\.5\]"),
    ([[1.0], [1.0]], [1.0, 2.0], [1.0, np.nan], "every error > 0"),
])
def test_the_linear_fit_refuses_bad_input_by_name(design, y, err, match):
    with pytest.raises(ValueError, match=match):
        weighted_linear_fit(design, y, err)


def test_the_polynomial_refuses_mismatched_errors_through_the_linear_fit():
    with pytest.raises(ValueError, match="one value and one error per row"):
        weighted_polynomial([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], [1.0, 1.0], 1)


def test_linearly_dependent_columns_have_no_covariance():
    with pytest.raises(np.linalg.LinAlgError):
        weighted_linear_fit([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]], [1.0, 2.0, 3.0], [1.0, 1.0, 1.0])


def test_json_safe_writes_strict_json_with_null_for_what_was_not_measured():
    value = {"gamma0": np.float64(0.5), "n": np.int64(7), "ok": np.bool_(True), "lam": math.nan,
             "series": [np.float32(0.25), -math.inf, None], "pair": (1, "holds"), 3: "three"}
    safe = json_safe(value)
    assert safe == {"gamma0": 0.5, "n": 7, "ok": True, "lam": None, "series": [0.25, None, None], "pair": [1, "holds"],
                    "3": "three"}
    assert type(safe["gamma0"]) is float and type(safe["n"]) is int and type(safe["ok"]) is bool
    assert json.loads(json.dumps(safe, allow_nan=False)) == safe


def test_json_safe_can_keep_non_finite_values_for_a_writer_that_refuses_them():
    safe = json_safe({"x": [np.float64(math.nan)]}, nan_to_none=False)
    assert math.isnan(safe["x"][0]) and type(safe["x"][0]) is float
    with pytest.raises(ValueError, match="Out of range float values"):
        json.dumps(safe, allow_nan=False)


@pytest.mark.parametrize("value", [0.0, -0.0, 5e-324, 1e308, -7, "nan", "", None, False])
def test_json_safe_passes_plain_values_through(value):
    assert type(json_safe(value)) is type(value) and json_safe(value) == value
    assert json.dumps(json_safe(value)) == json.dumps(value)


def test_p_values_by_hand():
    assert chi2_pvalue(2.0, 2) == pytest.approx(math.exp(-1.0), rel=1e-14)  # two dof: exp(-chi2/2)
    assert chi2_pvalue(3.841458820694124, 1) == pytest.approx(0.05, rel=1e-12)  # 1.96^2, the 5% point of one dof
    assert chi2_pvalue(0.0, 5) == 1.0
    assert chi2_pvalue(math.inf, 5) == 0.0
    assert chi2_pvalue(3.0, 0) is None and chi2_pvalue(3.0, -1) is None


def test_chi2_equal_to_a_large_dof_is_near_the_median():
    for dof in (1000, 10000, 100000):
        # the median of chi2 is dof (1 - 2 / (9 dof))^3, so chi2 = dof has a p-value just below 1/2
        assert abs(chi2_pvalue(float(dof), dof) - 0.5) < 0.01
    assert chi2_pvalue(1000.0, 1000) < chi2_pvalue(999.0, 1000)


def test_p_values_of_true_fits_are_uniform():
    rng = np.random.default_rng(2)
    dof = 7
    chi2 = np.sum(rng.standard_normal((20000, dof)) ** 2, axis=1)
    p = np.array([chi2_pvalue(float(c), dof) for c in chi2])
    assert abs(np.mean(p < 0.05) - 0.05) < 0.006 and abs(np.mean(p) - 0.5) < 0.01


@pytest.mark.parametrize(("lo", "hi", "verdict"), [
    (0.75, 1.25, "holds"),          # touching both boundaries still holds (binary-exact numbers)
    (0.9, 1.1, "holds"),
    (0.7, 1.0, "inconclusive"),     # crosses -tolerance
    (1.0, 1.3, "inconclusive"),
    (0.5, 1.5, "inconclusive"),     # too wide to say
    (1.3, 1.6, "fails"),            # wholly above
    (0.4, 0.7, "fails"),            # wholly below
    (math.nan, 1.1, "inconclusive"),
    (-math.inf, 1.1, "inconclusive"),
])
def test_the_interval_against_the_tolerance(lo, hi, verdict):
    assert verdict_from_bounds(lo, hi, 1.0, 0.25) == verdict
    assert verdict_from_bounds(lo - 1.0, hi - 1.0, 0.0, 0.25) == verdict  # only the deviation counts


@pytest.mark.parametrize("tolerance", [0.0, -0.1, math.inf, math.nan])
def test_a_tolerance_must_be_finite_and_positive(tolerance):
    with pytest.raises(ValueError, match="must be a finite number > 0"):
        verdict_from_bounds(0.0, 1.0, 0.5, tolerance)


def test_random_effects_recovers_a_known_between_case_scatter():
    import numpy as np

    from drumflow_base.stats import random_effects_mean

    rng = np.random.default_rng(7)
    k, err, tau = 400, 0.05, 0.2
    values = 1.0 + rng.normal(0.0, tau, k) + rng.normal(0.0, err, k)
    mean, mean_err, tau_hat, _ = random_effects_mean(values, np.full(k, err))
    assert abs(tau_hat - tau) < 0.03
    # the pooled error is that of k cases each with err^2 + tau^2
    assert abs(mean_err - np.sqrt((err**2 + tau**2) / k)) < 0.002
    assert abs(mean - 1.0) < 3 * mean_err


def test_random_effects_interval_covers_the_truth_95_percent_of_the_time():
    import numpy as np

    from drumflow_base.stats import random_effects_mean

    rng = np.random.default_rng(11)
    errs = np.array([0.05, 0.08, 0.1, 0.06, 0.07, 0.09])
    hits = 0
    trials = 2000
    for _ in range(trials):
        values = 0.3 + rng.normal(0.0, 0.1, errs.size) + rng.normal(0.0, errs)
        mean, err, _, _ = random_effects_mean(values, errs)
        hits += abs(mean - 0.3) <= 1.96 * err
    # DerSimonian-Laird undercovers a little with six cases; it must not be far off
    assert 0.88 <= hits / trials <= 0.97


def test_random_effects_below_min_cases_uses_the_measured_seed_scatter():
    from drumflow_base.stats import random_effects_mean

    mean, err, tau, _ = random_effects_mean([1.0, 2.0], [0.1, 0.1], between_ratio=1.45)
    assert mean == 1.5
    assert abs(err - 0.1 * 1.45 / 2**0.5) < 1e-12
    assert abs(tau - 0.1 * (1.45**2 - 1) ** 0.5) < 1e-12
    assert abs(random_effects_mean([1.0, 2.0], [0.1, 0.1])[1] - 0.1 / 2**0.5) < 1e-15


def test_power_factor_by_hand():
    from drumflow_base.stats import power_factor

    # d = 0.05 inside tol 0.1: |d - tol| = 0.05; k = (2.8016 * 0.05 / 0.05)^2
    z = 1.959963984540054 + 0.8416212335729143
    assert abs(power_factor(1.05, 0.05, 1.0, 0.1) - z**2) < 1e-9
    # a systematic error eats part of the distance
    k = power_factor(1.05, 0.05, 1.0, 0.1, sys_err=0.01)
    assert abs(k - 0.05**2 / ((0.05 / z) ** 2 - 0.01**2)) < 1e-9
    assert power_factor(1.0, 0.001, 1.0, 0.1) == 1.0
