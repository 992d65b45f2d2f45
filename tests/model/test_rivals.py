"""The rivals' depth problems against closed forms, their fits on synthetic profiles, and the comparison."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drumflow_base.profile_table import ProfileFormatError
from model.equations import velocity_profile
from model.errors import FitError, ParameterError
from model.rivals import (
    bagnold_velocity,
    compare_models,
    compare_profile_file,
    end_wall_friction_mu,
    fit_local_rheology,
    fit_nonlocal_fluidity,
    fluidity_profile,
    inertial_number_of_mu,
    local_rheology_velocity,
    mu_of_inertial_number,
    narrow_channel_flow_angle,
    nonlocal_fluidity_velocity,
    smooth_stress,
)

JOP = {"mu_s": math.tan(math.radians(20.9)), "mu_2": math.tan(math.radians(32.76)), "I_0": 0.279}  # glass beads, 2006


def test_mu_of_I_and_its_inverse():
    I = np.geomspace(1e-4, 3.0, 50)
    mu = mu_of_inertial_number(I, **JOP)
    assert_allclose(inertial_number_of_mu(mu, **JOP), I, rtol=1e-10)
    assert mu_of_inertial_number(JOP["I_0"], **JOP) == pytest.approx(0.5 * (JOP["mu_s"] + JOP["mu_2"]))
    assert inertial_number_of_mu([0.1, JOP["mu_s"]], **JOP).tolist() == [0.0, 0.0]  # no flow below mu_s
    assert inertial_number_of_mu([JOP["mu_2"] + 0.1], **JOP, cap=7.0).tolist() == [7.0]


@pytest.mark.parametrize(("name", "value"), [("mu_s", -0.1), ("mu_2", 0.2), ("I_0", 0.0), ("A", 0.0)])
def test_bad_parameters_are_named(name, value):
    params = {"mu_s": 0.3, "mu_2": 0.6, "I_0": 0.3, "A": 0.5}
    params[name] = value
    with pytest.raises(ParameterError, match=name):
        fluidity_profile(np.array([-2.0, -1.0, 0.0]), np.full(3, 0.5), np.ones(3), **params)


@pytest.mark.parametrize("theta_deg", [24.0, 28.0])
def test_local_rheology_gives_the_bagnold_profile_on_an_inclined_plane(theta_deg):
    theta, h, nu = math.radians(theta_deg), 20.0, 0.6
    z = np.linspace(-h, 0.0, 81)
    mu = np.full(z.size, math.tan(theta))
    pressure = nu * math.cos(theta) * np.abs(z)
    v = local_rheology_velocity(z, mu, pressure, **JOP)
    expected = bagnold_velocity(z, depth=h, theta=theta, volume_fraction=nu, **JOP)
    assert expected[-1] > 1.0  # it flows
    assert_allclose(v, expected, rtol=2e-4, atol=1e-6 * expected.max())
    # v proportional to h^{3/2} - |z|^{3/2}:
    shape = h**1.5 - np.abs(z) ** 1.5
    assert_allclose(v / v[-1], shape / shape[-1], rtol=2e-4, atol=1e-6)


def test_local_rheology_stops_where_mu_falls_below_mu_s():
    z = np.linspace(-10.0, 0.0, 41)
    mu = end_wall_friction_mu(z, theta=math.radians(40.0), wall_friction=0.3, gap=2.33)
    v = local_rheology_velocity(z, mu, 0.5 * np.abs(z), **JOP)
    stopped = z < -(math.tan(math.radians(40.0)) - JOP["mu_s"]) * 2.33 / 0.3
    assert np.all(v[stopped] == 0.0) and v[-1] > 0.1


def test_nonlocal_fluidity_matches_its_closed_form_under_uniform_stress():
    # Constant mu > mu_s and P: g = g_loc (1 - cosh(z / xi) / cosh(L / xi)), g'(0) = 0, g(-L) = 0.
    L, mu0, P, A = 6.0, 0.55, 2.0, 0.8
    z = np.linspace(-L, 0.0, 121)
    fine, g, _ = fluidity_profile(z, np.full(z.size, mu0), np.full(z.size, P), **JOP, A=A)
    xi = A / math.sqrt(mu0 - JOP["mu_s"])
    g_loc = math.sqrt(P) * float(inertial_number_of_mu(mu0, **JOP)) / mu0
    assert_allclose(g, g_loc * (1.0 - np.cosh(fine / xi) / math.cosh(L / xi)), rtol=0, atol=2e-4 * g_loc)
    v = nonlocal_fluidity_velocity(z, np.full(z.size, mu0), np.full(z.size, P), **JOP, A=A)
    closed = mu0 * g_loc * ((z + L) - xi * (np.sinh(z / xi) + math.sinh(L / xi)) / math.cosh(L / xi))
    assert_allclose(v, closed, rtol=0, atol=2e-4 * closed.max())


def test_nonlocal_creep_decays_over_the_cooperativity_length():
    # mu above mu_s in the top 3 d, 0.1 below it: there g ~ exp(z / xi), xi = A / sqrt(mu_s - 0.1).
    A = 0.6
    z = np.linspace(-20.0, 0.0, 201)
    mu = np.where(z > -3.0, 0.6, 0.1)
    fine, g, _ = fluidity_profile(z, mu, np.full(z.size, 1.0), **JOP, A=A)
    xi = A / math.sqrt(JOP["mu_s"] - 0.1)
    window = (fine < -5.0) & (fine > -12.0)
    slope = np.polyfit(fine[window], np.log(g[window]), 1)[0]
    assert slope == pytest.approx(1.0 / xi, rel=0.01)


def test_nonlocal_tends_to_local_as_the_cooperativity_vanishes():
    z = np.linspace(-10.0, 0.0, 41)
    mu = end_wall_friction_mu(z, theta=math.radians(40.0), wall_friction=0.3, gap=2.33)
    pressure = 0.5 * np.abs(z) + 0.05
    local = local_rheology_velocity(z, mu, pressure, **JOP)
    near = nonlocal_fluidity_velocity(z, mu, pressure, **JOP, A=1e-3)
    assert_allclose(near, local, rtol=0.01, atol=1e-3 * local.max())


def test_narrow_channel_relation():
    theta = narrow_channel_flow_angle(internal_friction=math.tan(math.radians(27.5)), wall_friction=0.3, depth=3.0,
                                      gap=2.33)
    assert math.tan(theta) == pytest.approx(math.tan(math.radians(27.5)) + 0.3 * 3.0 / 2.33)
    assert end_wall_friction_mu(-3.0, theta=theta, wall_friction=0.3, gap=2.33) == pytest.approx(
        math.tan(math.radians(27.5)))


# --- fits and the comparison on synthetic profiles ------------------------------------------------


def synthetic_stress(theta_deg=40.0):
    z = np.arange(-14.75, 0.0, 0.5)
    mu = end_wall_friction_mu(z, theta=math.radians(theta_deg), wall_friction=0.3, gap=2.33)
    pressure = 0.5 * math.cos(math.radians(theta_deg)) * np.abs(z) + 0.02
    return z, mu, pressure


def noisy(v, seed, relative=0.03, floor=1e-4):
    rng = np.random.default_rng(seed)
    err = np.sqrt((relative * np.abs(v)) ** 2 + floor**2)
    return v + err * rng.standard_normal(v.size), err


def test_fit_local_rheology_recovers_its_parameters():
    z, mu, pressure = synthetic_stress()
    truth = {"mu_s": 0.4, "mu_2": 0.9, "I_0": 0.3}
    v, err = noisy(local_rheology_velocity(z, mu, pressure, **truth), seed=1)
    fit = fit_local_rheology(z, v, err, mu, pressure)
    for name, value in truth.items():
        assert abs(fit.parameters[name] - value) < 5.0 * fit.errors[name] + 0.01 * value, name
    assert 0.3 < fit.chi2_red < 2.0


def test_fit_nonlocal_fluidity_recovers_its_parameters():
    z, mu, pressure = synthetic_stress()
    truth = {"mu_s": 0.45, "mu_2": 0.9, "I_0": 0.3, "A": 0.5}
    v, err = noisy(nonlocal_fluidity_velocity(z, mu, pressure, **truth), seed=2)
    fit = fit_nonlocal_fluidity(z, v, err, mu, pressure)
    assert fit.chi2_red < 2.0
    for name in ("mu_s", "A"):
        assert abs(fit.parameters[name] - truth[name]) < 5.0 * fit.errors[name] + 0.02, name


def _rows(z, v, err):
    return (v > 3.0 * err) & (z <= 0)


@pytest.mark.parametrize("truth", ["bonamy_mills", "nonlocal_fluidity"])
def test_the_comparison_prefers_the_model_that_made_the_data(truth):
    z, mu, pressure = synthetic_stress()
    if truth == "bonamy_mills":
        clean = velocity_profile(z, gamma0=0.5, lam=2.2, R=3.0)
    else:
        clean = nonlocal_fluidity_velocity(z, mu, pressure, mu_s=0.45, mu_2=0.9, I_0=0.3, A=0.5)
    v, err = noisy(clean, seed=3)
    result = compare_models(z, v, err, mu, pressure, _rows(z, v, err))
    scores = {s.model: s for s in result["scores"]}
    best = min(scores.values(), key=lambda s: s.aic)
    assert best.model == truth
    assert scores[truth].chi2_red < 2.0
    assert scores["local_mu_I"].creep_residual > 3.0  # the local model has no creep below mu_s
    assert min(scores.values(), key=lambda s: s.bic).model == truth


def test_too_few_rows_refuse_to_fit():
    z, mu, pressure = synthetic_stress()
    rows = np.zeros(z.size, dtype=bool)
    rows[-4:] = True
    with pytest.raises(FitError, match="4 rows to fit"):
        fit_local_rheology(z, np.ones(z.size), np.ones(z.size), mu, pressure, rows)


def test_smoothing_is_a_running_mean_over_resolved_rows():
    z = np.arange(-3.75, 0.0, 0.5)
    values = np.arange(z.size, dtype=float) ** 2
    resolved = np.ones(z.size, dtype=bool)
    resolved[-1] = False
    out = smooth_stress(z, values, resolved, 1.0)
    assert out[1] == pytest.approx(np.mean(values[0:3]))
    assert out[-2] == pytest.approx(np.mean(values[-3:-1]))  # the unresolved row is left out
    assert out[-1] == values[-1]
    assert_allclose(smooth_stress(z, values, resolved, 0.0), values)


def test_compare_profile_file_reads_the_stress_columns(tmp_path):
    z, mu, pressure = synthetic_stress()
    v, err = noisy(nonlocal_fluidity_velocity(z, mu, pressure, mu_s=0.45, mu_2=0.9, I_0=0.3, A=0.5), seed=4)
    columns = {"z": z, "velocity": v, "velocity_err": err, "volume_fraction": np.full(z.size, 0.5),
               "volume_fraction_err": np.full(z.size, 0.01), "temperature": np.zeros(z.size),
               "n_samples": np.full(z.size, 100), "velocity_rel": v, "velocity_rel_err": err,
               "pressure": pressure, "shear_stress": mu * pressure, "stress_resolved": np.ones(z.size)}
    lines = [",".join(columns)] + [",".join(f"{columns[c][k]:.10g}" for c in columns) for k in range(z.size)]
    path = tmp_path / "p.csv"
    path.write_text("\n".join(lines) + "\n")
    (tmp_path / "p.json").write_text(json.dumps({"noise_floor": 3e-4}))
    result = compare_profile_file(path, smoothing=0.0)
    assert result["noise_floor"] == 3e-4
    assert not result["rows"][:3].any()  # next to the drum wall
    best = min(result["scores"], key=lambda s: s.aic)
    assert best.model == "nonlocal_fluidity"
    (tmp_path / "q.csv").write_text("z,velocity_rel,velocity_rel_err\n-1,1,0.1\n")
    with pytest.raises(ProfileFormatError, match="missing column 'pressure'"):
        compare_profile_file(tmp_path / "q.csv")


def test_docstring_examples():
    import doctest

    import model.rivals

    result = doctest.testmod(model.rivals, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 3 and result.failed == 0
