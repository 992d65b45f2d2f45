"""The measured flow regime: the avalanche sawtooth and the centroid tests, on series with a known truth."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dem_cases import diagnostics as dg
from dem_cases.diagnostics import compute_diagnostics, measure_flow_regime, theta_rise_statistics
from dem_cases.logs import ThermoRow
from dem_cases.regimes import REGIMES
from dem_cases.spec import builtin_scene, load_scene

SPACING = 0.5  # the thermo interval, sqrt(d/g)


def sawtooth(omega, *, period_rad=0.2, drop_time=20.0, low_deg=28.0, noise_deg=0.0, cycles=6, seed=0):
    """theta rising at omega for period_rad, then falling linearly back in drop_time: the truth is avalanching."""
    rise_time = period_rad / omega
    cycle = rise_time + drop_time
    t = np.arange(0.0, cycles * cycle, SPACING)
    phase = t % cycle
    amplitude = math.degrees(period_rad)
    theta = np.where(phase < rise_time, math.degrees(omega) * phase,
                     amplitude * (1.0 - (phase - rise_time) / drop_time)) + low_deg
    rng = np.random.default_rng(seed)
    return t, theta + noise_deg * rng.standard_normal(t.size)


def steady(n=800, *, mean_deg=40.0, noise_deg=1.5, correlation_time=5.0, seed=0):
    """A rolling bed: theta fluctuating about its mean as an AR(1) process, no trend, no sawtooth."""
    rng = np.random.default_rng(seed)
    a = math.exp(-SPACING / correlation_time)
    x = np.zeros(n)
    for i in range(1, n):
        x[i] = a * x[i - 1] + math.sqrt(1 - a * a) * rng.standard_normal()
    return np.arange(n) * SPACING, mean_deg + noise_deg * x


def test_an_exact_sawtooth_counts_its_avalanches_and_their_fall():
    t, theta = sawtooth(0.002, cycles=6)
    stats = theta_rise_statistics(t, theta, omega=0.002)
    # six cycles, the last one cut by the window's end before its drop finishes
    assert stats["avalanche_count"] in (5, 6)
    assert_allclose(stats["avalanche_drop_deg"], math.degrees(0.2), rtol=0.05)
    # rising 100 of every 120 time units; fits straddling a turn are neither
    assert 0.7 < stats["rigid_rise_fraction"] < 100 / 120 + 1e-9
    assert stats["theta_rate_skewness"] < -1.5


@pytest.mark.parametrize("omega", [0.001, 0.002, 0.005])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_noisy_sawtooth_is_avalanching(omega, seed):
    t, theta = sawtooth(omega, noise_deg=0.3, seed=seed)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.2), omega=omega, settled_distance=4.2)
    assert regime.regime == "avalanching", regime.reason
    assert "sawtooth" in regime.reason


@pytest.mark.parametrize("omega", [0.002, 0.01, 0.03])
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_steady_noisy_series_is_not_a_sawtooth(omega, seed):
    t, theta = steady(seed=seed)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.2), omega=omega, settled_distance=4.2)
    assert regime.regime == "rolling", regime.reason
    assert abs(regime.measures["theta_rate_skewness"]) < 0.6


def test_a_slow_oscillation_of_a_rolling_bed_is_not_a_sawtooth():
    t = np.arange(0.0, 400.0, SPACING)
    theta = 40.0 + 2.0 * np.sin(2 * math.pi * t / 40.0)
    assert measure_flow_regime(t, theta, np.full(t.size, 4.2), omega=0.03, settled_distance=4.2).regime == "rolling"


def test_a_bed_turning_with_the_drum_is_static():
    omega = 1e-3
    t = np.arange(0.0, 200.0, SPACING)
    theta = 5.0 + math.degrees(omega) * t + 0.002 * np.random.default_rng(0).standard_normal(t.size)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.2), omega=omega, settled_distance=4.2)
    assert regime.regime == "static", regime.reason
    assert regime.measures["avalanche_count"] == 0


@pytest.mark.parametrize(("ratio", "expected"), [(0.05, "centrifuging"), (0.29, "centrifuging"),
                                                 (0.5, "cataracting"), (0.84, "cataracting"), (0.98, "rolling")])
def test_the_centroid_moving_to_the_axis_is_cataracting_then_centrifuging(ratio, expected):
    t, theta = steady(n=200)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.0 * ratio), omega=0.3, settled_distance=4.0)
    assert regime.regime == expected
    assert_allclose(regime.measures["centroid_distance_ratio"], ratio, rtol=1e-12)


def test_a_window_shorter_than_a_few_lags_is_unresolved():
    t = np.arange(0.0, 6.0, SPACING)
    regime = measure_flow_regime(t, np.full(t.size, 40.0), np.full(t.size, 4.0), omega=0.03, settled_distance=4.0)
    assert regime.regime == "unresolved"
    assert "spans" in regime.reason


def test_the_measured_regimes_are_the_predicted_ones_and_unresolved():
    names = {"static", "avalanching", "rolling", "cataracting", "centrifuging", "unresolved"}
    assert names - {"unresolved"} <= set(REGIMES)


@settings(max_examples=25, deadline=None)
@given(omega=st.floats(0.0005, 0.008), period=st.floats(0.08, 0.3), drop=st.floats(5.0, 30.0),
       noise=st.floats(0.0, 0.5), seed=st.integers(0, 1000))
def test_any_clear_sawtooth_is_found(omega, period, drop, noise, seed):
    # Clear: theta falls by 4.6 deg or more, the rise lasts at least three rate windows and three times
    # the drop, and the noise of one thermo line is at most half of the rise over one rate window.
    period = max(period, 3 * dg.RATE_WINDOW * omega)
    drop = min(drop, period / omega / 3)
    t, theta = sawtooth(omega, period_rad=period, drop_time=drop,
                        noise_deg=noise * math.degrees(omega * dg.RATE_WINDOW), seed=seed)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.0), omega=omega, settled_distance=4.0)
    assert regime.regime == "avalanching", regime.reason


@settings(max_examples=25, deadline=None)
@given(omega=st.floats(0.001, 0.05), noise=st.floats(0.1, 3.0), tau=st.floats(1.0, 20.0), seed=st.integers(0, 1000))
def test_no_steady_series_is_taken_for_a_sawtooth(omega, noise, tau, seed):
    t, theta = steady(noise_deg=noise, correlation_time=tau, seed=seed)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.0), omega=omega, settled_distance=4.0)
    assert regime.regime != "avalanching", regime.reason


def _derived(omega=0.002, radius=10.0):
    d = 0.003
    unit = math.sqrt(d / 9.81)
    return {
        "steps": {"fill": 100, "transient": 400, "average": 0, "total": 0},
        "grain_diameter_si": d, "timestep_si": unit * SPACING / 10, "time_unit_si": unit,
        "particle_mass_si": 1e-4, "gravity_si": 9.81, "drum_radius": radius, "packing_fraction": 0.517,
        "omega": omega, "timestep_fraction_rayleigh": 0.06, "timestep_fraction_hertz": 0.03,
    }


def test_compute_diagnostics_writes_the_measured_regime_of_a_sawtooth_run():
    omega = 0.002
    t, theta = sawtooth(omega, cycles=5)
    derived = _derived(omega)
    derived["steps"]["average"] = 10 * t.size
    derived["steps"]["total"] = derived["steps"]["fill"] + derived["steps"]["transient"] + derived["steps"]["average"]
    d = derived["grain_diameter_si"]
    distance = 4.2 * d
    rows = [ThermoRow(step=0, atoms=346, ke=0.0, bed_x=0.0, bed_y=-distance, wall_slip=0.0),
            ThermoRow(step=derived["steps"]["fill"], atoms=346, ke=0.0, bed_x=0.0, bed_y=-distance, wall_slip=0.0)]
    start = derived["steps"]["fill"] + derived["steps"]["transient"]
    for k, angle in enumerate(np.radians(theta)):
        rows.append(ThermoRow(step=start + 10 * (k + 1), atoms=346, ke=1e-6, bed_x=distance * math.sin(angle),
                              bed_y=-distance * math.cos(angle), wall_slip=0.9))
    scene = load_scene(builtin_scene("smoke")).to_dict()
    scene["drum"]["omega"] = omega
    scene["phases"].update(transient={"seconds": 8.0}, average={"seconds": 8.0})
    data = {"derived": derived, "scene": scene}
    out = compute_diagnostics(data, rows, [], resumed_from=[], wall_time_s=1.0, nprocs=1)
    assert out["flow_regime"] == "avalanching", out["flow_regime_reason"]
    assert out["flow_regime_flags"] == []  # wall slip 0.9
    assert out["flow_regime_measures"]["avalanche_count"] >= 4
    assert_allclose(out["flow_regime_measures"]["centroid_distance_ratio"], 1.0, rtol=1e-9)
    assert_allclose(out["series"]["centroid_distance"][-1], 4.2, rtol=1e-9)
    assert out["flow_regime_measures"]["revolutions_averaged"] == pytest.approx(
        omega * (t[-1] - t[0] + SPACING) / (2 * math.pi), rel=0.02)
    # the scene predicted the same: Fr = 0.002^2 * 10 = 4e-5
    assert out["flow_regime_predicted"]["regime"] == "avalanching"
    assert out["flow_regime_predicted"]["numbers"]["froude"] == pytest.approx(4e-5)


def test_a_scene_outside_the_schema_is_measured_but_not_predicted():
    scene = load_scene(builtin_scene("smoke")).to_dict()
    scene["numerics"]["timestep_fraction"] = 0.5
    predicted = dg.predicted_flow_regime(scene)
    assert predicted["regime"] is None
    assert predicted["reason"].startswith("not predicted: scene.json: numerics.timestep_fraction=0.5")


def test_the_thresholds_are_ordered():
    assert dg.CENTRIFUGING_RATIO < dg.CATARACTING_RATIO < 1.0
    assert dg.AVALANCHE_RIGID_FRACTION < dg.STATIC_RIGID_FRACTION < 1.0
    assert dg.RIGID_RATE_BAND[0] < 1.0 < dg.RIGID_RATE_BAND[1]


@pytest.mark.parametrize(("slip", "flagged"), [(0.6, True), (0.79, True), (0.9, False), (None, False)])
def test_a_bed_sliding_on_the_wall_is_flagged_slipping(slip, flagged):
    t, theta = steady(n=200)
    regime = measure_flow_regime(t, theta, np.full(t.size, 4.0), omega=0.03, settled_distance=4.0, wall_slip=slip)
    assert regime.regime == "rolling"
    assert ("slipping" in regime.flags) is flagged
    assert ("slips on the drum wall" in regime.reason) is flagged
    assert regime.to_dict()["flags"] == (["slipping"] if flagged else [])
