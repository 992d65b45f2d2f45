"""Fits of one profile give back the parameters of synthetic profiles, say when a profile is degenerate,
and their error bars cover the truth as often as they claim."""

import itertools
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from model import FitError, fit_profile, flowing_layer_thickness, velocity_profile
from model.synthetic import depth_grid, synthetic_profile

# The parameter box the tests span: a small DEM drum (R ~ 4, slope 0.42-0.64,
# creep decay length 1.0-1.25 d, i.e. lam 2.0-2.5) out to the paper's values.
GAMMA0 = (0.4, 0.9)
LAM = (1.5, 4.0)
R_BOX = (3.0, 12.0)
H = 75.0


def _profile(gamma0, lam, R, *, seed, form="asymptotic", omega=0.0, rel_noise=0.03):
    z = depth_grid(gamma0=gamma0, lam=lam, R=R)
    kwargs = {"omega": omega, "H": H} if omega else {}
    v, v_err = synthetic_profile(z, gamma0=gamma0, lam=lam, R=R, form=form, rel_noise=rel_noise, rng=np.random.default_rng(seed), **kwargs)
    return z, v, v_err, kwargs


# --- known truth -------------------------------------------------------------------------


@pytest.mark.parametrize("form", ["asymptotic", "full"])
def test_noise_free_profile_gives_back_its_parameters(form):
    z = depth_grid(gamma0=0.55, lam=2.2, R=4.0)
    v = velocity_profile(z, gamma0=0.55, lam=2.2, R=4.0, form=form)
    fit = fit_profile(z, v, 1e-3 * np.abs(v) + 1e-9, form=form)
    assert fit.converged and not fit.degenerate
    assert_allclose([fit.gamma0, fit.lam, fit.R], [0.55, 2.2, 4.0], rtol=1e-6)


@pytest.mark.parametrize(
    ("gamma0", "lam", "R"),
    [*itertools.product(GAMMA0, LAM, R_BOX), (0.63, 3.62, 7.5)],
)
@pytest.mark.parametrize("form", ["asymptotic", "full"])
def test_converges_from_the_default_start_over_the_box(gamma0, lam, R, form):
    seed = int(1000 * gamma0 + 100 * lam + R) + (7 if form == "full" else 0)
    z, v, v_err, _ = _profile(gamma0, lam, R, seed=seed, form=form)
    fit = fit_profile(z, v, v_err, form=form)
    assert fit.converged, fit.reason
    truth = np.array([gamma0, lam, R])
    est = np.array([fit.gamma0, fit.lam, fit.R])
    err = np.array([fit.gamma0_err, fit.lam_err, fit.R_err])
    assert np.all(np.abs(est - truth) <= 4.5 * err), (est, err)


@pytest.mark.parametrize(("gamma0", "lam", "R_target"), [(0.4, 1.5, 3.0), (0.9, 4.0, 12.0), (0.63, 3.62, 5.0)])
def test_lab_frame_eq16_fit(gamma0, lam, R_target):
    omega = 0.75 * gamma0 * (R_target / H) ** 2  # Eq. 17 inverted
    R = flowing_layer_thickness(H=H, omega=omega, gamma0=gamma0)
    z, v, v_err, kwargs = _profile(gamma0, lam, R, seed=11, omega=omega)
    assert np.min(v) < 0.0  # the rigid rotation makes the deep lab velocity negative
    fit = fit_profile(z, v, v_err, **kwargs)
    assert fit.converged, fit.reason
    assert np.all(np.abs(np.array([fit.gamma0, fit.lam, fit.R]) - [gamma0, lam, R]) <= 4.5 * np.array([fit.gamma0_err, fit.lam_err, fit.R_err]))


def test_regimes_measure_lam_over_2_and_gamma0():
    gamma0, lam, R = 0.5, 2.2, 6.0
    z, v, v_err, _ = _profile(gamma0, lam, R, seed=3)
    fit = fit_profile(z, v, v_err)
    exp, lin = fit.regimes.exponential, fit.regimes.linear
    assert fit.regimes.exponential_reason is None and fit.regimes.linear_reason is None
    assert abs(exp.decay_length - lam / 2) <= 4 * exp.decay_length_err
    assert abs(lin.slope - gamma0) <= 4 * lin.slope_err
    margin = min(fit.lam / 2, fit.R / 4)
    assert exp.z_max < -fit.R - margin and lin.z_min >= -fit.R + margin
    # decades spanned: the fitted exponential between z_min and z_max
    assert_allclose(exp.decades, (exp.z_max - exp.z_min) / (exp.decay_length * math.log(10)), rtol=1e-12)
    # the creep runs from gamma0 lam / 2 = 0.55 at -R down to about 3 sigma of the 1e-4 floor: ~3 decades
    assert 2.5 < exp.decades < 3.7
    assert exp.r2 > 0.99 and lin.r2 > 0.98


def test_deep_points_below_zero_and_uneven_error_bars():
    gamma0, lam, R = 0.5, 2.2, 4.0
    z = depth_grid(gamma0=gamma0, lam=lam, R=R, margin=8.0)
    rng = np.random.default_rng(21)
    truth = velocity_profile(z, gamma0=gamma0, lam=lam, R=R)
    v_err = np.sqrt((0.03 * truth) ** 2 + 1e-8) * np.exp(rng.uniform(-1.5, 1.5, z.size))
    v = truth + v_err * rng.standard_normal(z.size)
    assert np.sum(v < 0) >= 3
    fit = fit_profile(z, v, v_err)
    assert fit.converged, fit.reason
    assert np.all(np.abs(np.array([fit.gamma0, fit.lam, fit.R]) - [gamma0, lam, R]) <= 4 * np.array([fit.gamma0_err, fit.lam_err, fit.R_err]))


def test_estimated_errors_without_v_err():
    z, v, _, _ = _profile(0.6, 2.5, 5.0, seed=8)
    fit = fit_profile(z, v)
    assert fit.errors == "estimated" and fit.converged
    assert_allclose(fit.chi2_red, 1.0, rtol=0.1)
    assert np.all(np.abs(np.array([fit.gamma0, fit.lam, fit.R]) - [0.6, 2.5, 5.0]) <= 4 * np.array([fit.gamma0_err, fit.lam_err, fit.R_err]))


def test_error_bars_cover_the_truth():
    # 120 trials from the box; the 1-sigma coverage must be 0.683 within about 2.5 binomial errors (0.043).
    rng = np.random.default_rng(20030101)
    hits = np.zeros(3)
    n = 120
    for _ in range(n):
        truth = np.array([rng.uniform(*GAMMA0), rng.uniform(*LAM), rng.uniform(*R_BOX)])
        z = depth_grid(gamma0=truth[0], lam=truth[1], R=truth[2])
        v, v_err = synthetic_profile(z, gamma0=truth[0], lam=truth[1], R=truth[2], rng=rng)
        fit = fit_profile(z, v, v_err)
        assert fit.converged, fit.reason
        est = np.array([fit.gamma0, fit.lam, fit.R])
        hits += np.abs(est - truth) <= np.array([fit.gamma0_err, fit.lam_err, fit.R_err])
    coverage = hits / n
    assert np.all((coverage > 0.57) & (coverage < 0.80)), coverage


# --- degenerate profiles ---------------------------------------------------------------

Z = np.arange(-30.0, 0.0, 0.5) + 0.25


def _noisy(truth, seed, floor=1e-4):
    rng = np.random.default_rng(seed)
    v_err = np.sqrt((0.03 * truth) ** 2 + floor**2)
    return truth + v_err * rng.standard_normal(truth.size), v_err


@pytest.mark.parametrize("given", [True, False])
def test_no_flowing_layer(given):
    v, v_err = _noisy(0.3 * np.exp(Z / 1.1), seed=1)
    fit = fit_profile(Z, v, v_err if given else None)
    assert fit.degenerate and not fit.converged
    assert fit.gamma0 is None and fit.lam is None and fit.R is None
    assert fit.reason.startswith("no flowing layer")
    assert fit.regimes.linear is None and fit.regimes.linear_reason.startswith("no flowing layer")


@pytest.mark.parametrize("given", [True, False])
def test_flowing_all_the_way_down(given):
    v, v_err = _noisy(0.5 * (Z + 35.0), seed=2)
    fit = fit_profile(Z, v, v_err if given else None)
    assert fit.degenerate and fit.gamma0 is None
    assert "no exponential regime" in fit.reason and "flows all the way down" in fit.reason
    assert fit.regimes.exponential is None
    assert abs(fit.regimes.linear.slope - 0.5) <= 4 * fit.regimes.linear.slope_err


@pytest.mark.parametrize("given", [True, False])
def test_flowing_layer_without_creep(given):
    v, v_err = _noisy(np.maximum(0.5 * (Z + 8.0), 0.0), seed=3)
    fit = fit_profile(Z, v, v_err if given else None)
    assert fit.degenerate and fit.gamma0 is None
    assert fit.regimes.exponential is None and fit.regimes.exponential_reason.startswith("no exponential regime")
    assert fit.regimes.linear is not None


@pytest.mark.parametrize("given", [True, False])
def test_noise_only(given):
    v, v_err = _noisy(np.zeros_like(Z), seed=4)
    fit = fit_profile(Z, v, v_err if given else None)
    assert fit.degenerate and fit.gamma0 is None and fit.chi2_red is None
    assert fit.reason.startswith("noise only")
    assert "no flowing layer" in fit.reason and "no exponential regime" in fit.reason
    with pytest.raises(FitError, match="no parameters"):
        fit.velocity(Z)


def test_fit_result_is_json_ready():
    z, v, v_err, _ = _profile(0.5, 2.2, 4.0, seed=5)
    out = fit_profile(z, v, v_err).to_dict()
    text = json.dumps(out, allow_nan=False)
    back = json.loads(text)
    assert set(back["regimes"]) == {"exponential", "exponential_reason", "linear", "linear_reason"}
    assert set(back["regimes"]["exponential"]) >= {"decay_length", "decay_length_err", "r2", "z_min", "z_max", "decades"}
    assert set(back["regimes"]["linear"]) >= {"slope", "slope_err", "r2", "z_min", "z_max"}
    cov = np.array(back["covariance"])
    assert_allclose(np.sqrt(np.diag(cov)), [back["gamma0_err"], back["lam_err"], back["R_err"]], rtol=1e-12)


# --- bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "kwargs", "pattern"),
    [
        ((Z, np.where(Z > -1, np.nan, 1.0)), {}, r"^v contains nan at index"),
        ((Z, np.ones_like(Z), np.zeros_like(Z)), {}, r"^v_err contains 0\.0 at index 0"),
        ((Z, np.ones_like(Z), np.full_like(Z, np.inf)), {}, r"^v_err contains inf"),
        ((Z, np.ones(3)), {}, r"^v has shape \(3,\) but z has shape \(60,\)"),
        ((-Z, np.ones_like(Z)), {}, r"^z contains .* > 0"),
        ((Z, np.ones_like(Z)), {"omega": 0.01}, r"^H is required when omega=0\.01"),
        ((Z, np.ones_like(Z)), {"form": "exact"}, r"^form='exact' must be one of"),
    ],
)
def test_fit_profile_rejects_bad_input(args, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        fit_profile(*args, **kwargs)


def test_fit_profile_needs_six_points():
    with pytest.raises(FitError, match=r"at least 6 points, got 5"):
        fit_profile(Z[:5], np.ones(5), np.ones(5))


def test_profile_the_model_does_not_describe_exactly():
    # DEM-like: a softplus joins the creep (decay length 1.1 d) to a linear layer (slope 0.5, ~4 d thick),
    # with uneven error bars and points below zero at depth. The fit converges, finds both regimes,
    # and widens its errors by sqrt(chi2_red) because the shape is not Eq. 11.
    rng = np.random.default_rng(0)
    z = np.arange(-16.0, 0.0, 0.25) + 0.125
    truth = 0.5 * 1.1 * np.logaddexp(0.0, (z + 4.0) / 1.1)
    v_err = np.sqrt((0.02 * truth) ** 2 + 1e-8) * np.exp(rng.uniform(-1.2, 1.2, z.size))
    v = truth + v_err * rng.standard_normal(z.size)
    assert np.any(v < 0.0)
    fit = fit_profile(z, v, v_err)
    assert fit.converged, fit.reason
    assert fit.chi2_red > 2.0
    assert_allclose(fit.error_scale, math.sqrt(fit.chi2_red), rtol=1e-12)
    # the softplus still bends just below -R, which lengthens the measured decay a little
    assert_allclose(fit.regimes.exponential.decay_length, 1.1, rtol=0.12)
    assert fit.regimes.exponential.decades > 2.4
    assert_allclose(fit.regimes.linear.slope, 0.5, rtol=0.15)


def test_regime_not_found_without_degeneracy():
    # The full form with R < lam has almost no shear in its layer (slope gamma0 (1 - e^{z/lam})^2):
    # the model fit stands, but the straight-line regime is reported as not found, with its reason.
    z, v, v_err, _ = _profile(0.9, 4.0, 3.0, seed=1310, form="full")
    fit = fit_profile(z, v, v_err, form="full")
    assert fit.converged and not fit.degenerate
    assert np.all(np.abs(np.array([fit.gamma0, fit.lam, fit.R]) - [0.9, 4.0, 3.0]) <= 4 * np.array([fit.gamma0_err, fit.lam_err, fit.R_err]))
    assert fit.regimes.linear is None
    assert fit.regimes.linear_reason.startswith("linear regime not found: the slope above")
    assert fit.regimes.exponential is not None
