"""The predicted regime and cost of a scene, against hand-worked numbers."""

import csv
import math
import statistics
from pathlib import Path

import pytest
import yaml
from numpy.testing import assert_allclose

from dem_cases import domain, physics, regimes
from dem_cases.regimes import estimate_cost, predict_regime, scene_numbers, throughput
from dem_cases.spec import builtin_scene, parse_scene

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"
TIME_UNIT = math.sqrt(0.003 / 9.81)  # sqrt(d/g) of the bundled scenes' 3 mm grains, s


def _scene(data, **changes):
    for dotted, value in changes.items():
        group, name = dotted.split("__")
        data[group][name] = value
    return parse_scene(data)


@pytest.fixture
def default_data():
    """The bundled default scene (H = 20 d, Omega = 0.025), as plain data."""
    return yaml.safe_load(builtin_scene("default").read_text().replace("5.0e6", "5.0e+6"))


def test_the_default_drum_rolls_without_a_flag_but_outside_the_model_s_domain(default_data):
    prediction = predict_regime(parse_scene(default_data))
    assert prediction.regime == "rolling"
    assert prediction.flags == () and prediction.warnings == ()
    # Fr = 0.025^2 * 20
    assert_allclose(prediction.numbers["froude"], 0.0125, rtol=1e-12)
    # R_17 = 20 (4 * 0.025 / (3 * 0.65))^(1/2) = 4.53 d; R = (-lambda + (4 R_17^2 - lambda^2)^(1/2)) / 2 = 2.87 d
    r17 = 20 * math.sqrt(0.1 / 1.95)
    assert_allclose(prediction.numbers["flowing_layer_thickness_eq17"], r17, rtol=1e-12)
    assert_allclose(prediction.numbers["flowing_layer_thickness"], (-2.85 + math.sqrt(4 * r17**2 - 2.85**2)) / 2,
                    rtol=1e-12)
    # R/lambda = 1.008 < 3: seven claims cannot be tested, so the model is not said to apply
    assert_allclose(prediction.numbers["layer_over_lambda"], 1.00845, rtol=1e-5)
    assert len(prediction.domain["claims_outside_domain"]) == 7
    assert not prediction.model_applies


def test_the_smoke_drum_rolls_but_its_layer_is_within_lambda(smoke_data):
    prediction = predict_regime(parse_scene(smoke_data))
    assert prediction.regime == "rolling"
    # R_17 = 10 (0.12 / 1.95)^(1/2) = 2.48 d; R = (-2.85 + (4 R_17^2 - 2.85^2)^(1/2)) / 2 = 0.61 d, under lambda
    assert prediction.flags == ("layer_within_lambda",)
    assert not prediction.model_applies
    assert prediction.warnings[0].startswith("layer_within_lambda: R = 0.61 d (R^2 + lambda R + lambda^2/2 = R_17^2,"
                                             " R_17 = 2.5 d by Eq. 17)")


def test_a_layer_the_creep_alone_carries_is_within_lambda(smoke_data):
    # H = 10 d, Omega = 0.015: R_17 = 10 (0.06 / 1.95)^(1/2) = 1.75 d < lambda / 2^(1/2) = 2.02 d: R = 0
    smoke_data["phases"]["transient"] = {"seconds": 2.0}
    prediction = predict_regime(_scene(smoke_data, drum__omega=0.015))
    assert prediction.numbers["flowing_layer_thickness"] == 0.0
    assert prediction.numbers["radius_over_layer"] is None
    assert "layer_within_lambda" in prediction.flags
    assert any(w.startswith("layer_within_lambda: R_17 = 1.8 d (Eq. 17) is under lambda/sqrt(2) = 2.02 d: the creep"
                            " alone carries the flux") for w in prediction.warnings), prediction.warnings
    assert "R_scaling" in prediction.domain["claims_outside_domain"]


def test_omega_3_centrifuges(default_data):
    prediction = predict_regime(_scene(default_data, drum__omega=3.0))
    assert prediction.regime == "centrifuging"
    assert_allclose(prediction.numbers["froude"], 180.0, rtol=1e-12)  # 3^2 * 20
    assert "Froude number Omega^2 H = 180" in prediction.reason
    assert prediction.warnings[0].startswith("centrifuging: the grains ride round on the wall")


def test_omega_1e_5_never_flows(default_data):
    prediction = predict_regime(_scene(default_data, drum__omega=1e-5))
    assert prediction.regime == "static"
    # transient 1.6 s and average 2.6 s, rounded up to 46 + 75 dump intervals of 0.035 s = 242 sqrt(d/g):
    # the drum turns 2.4 mrad
    turned = prediction.numbers["rotation_before_average_rad"] + prediction.numbers["rotation_averaged_rad"]
    assert_allclose(turned, 1e-5 * (46 + 75) * 0.035 / TIME_UNIT, rtol=1e-4)
    assert "0.00242 rad in the whole run" in prediction.reason
    assert "never flows" in prediction.warnings[0]


def test_a_drum_five_grains_across_is_a_thin_bed(default_data):
    prediction = predict_regime(_scene(default_data, drum__radius=2.5))
    assert "thin_bed" in prediction.flags
    assert_allclose(prediction.numbers["bed_depth"], 2.5, rtol=1e-9)  # half full: H deep at the centre
    assert prediction.numbers["grains_across_drum"] == 5.0
    assert not prediction.model_applies


def test_a_gap_of_one_grain_with_periodic_end_walls_is_a_single_layer(default_data):
    default_data["drum"].update(thickness=1.01, end_walls="periodic")
    del default_data["friction"]["particle_end_wall"]
    prediction = predict_regime(parse_scene(default_data))
    assert "single_layer" in prediction.flags
    assert prediction.numbers["layers_across_gap"] == 1.01


def test_real_steel_takes_54_million_steps_and_hours(default_data):
    scene = _scene(default_data, grains__youngs_modulus_pa=2e11)
    cost = estimate_cost(scene)
    # t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)); dt = 0.06 t_R
    shear = 2e11 / (2 * 1.3)
    dt = 0.06 * math.pi * 0.0015 * math.sqrt(7800 / shear) / (0.1631 * 0.3 + 0.8766)
    # fill 1.0 s, transient 1.6 s and average 2.6 s, each rounded up to whole dump intervals of 0.035 s
    interval = math.ceil(0.035 / dt)
    steps = (math.ceil(1.0 / 0.035) + math.ceil(1.6 / 0.035) + math.ceil(2.6 / 0.035)) * interval
    assert_allclose(cost.steps, steps, rtol=1e-6)
    assert 53e6 < cost.steps < 55e6
    # 1414 grains at the measured 4.5e6 particle-steps per core-second
    assert cost.particles == 1414
    assert_allclose(cost.core_hours, 1414 * steps / 4.5e6 / 3600, rtol=1e-6)
    assert 4.6 < cost.core_hours < 4.8


def test_the_smoke_cost_is_grains_times_steps_over_the_measured_rate(smoke_data):
    cost = estimate_cost(parse_scene(smoke_data))
    # the smoke drum holds fewer grains than the smallest measured drum: its rate is held at 4.5e6
    assert cost.particle_steps_per_core_second == 4.5e6
    assert_allclose(cost.core_seconds, 346 * cost.steps / 4.5e6, rtol=1e-12)


@pytest.mark.parametrize(("particles", "rate"), [(1414, 4.50e6), (5720, 3.86e6), (20211, 3.18e6), (100, 4.50e6),
                                                 (1e6, 3.18e6)])
def test_the_throughput_passes_through_the_measured_points(particles, rate):
    assert_allclose(throughput(particles), rate, rtol=1e-12)


def test_the_throughput_falls_between_the_measured_points():
    # halfway in log N between 1414 and 5720
    assert_allclose(throughput(math.sqrt(1414 * 5720)), (4.50e6 + 3.86e6) / 2, rtol=1e-9)


@pytest.mark.parametrize(("name", "particles"), [("dem_throughput.csv", 1414), ("dem_throughput_h40.csv", 5720),
                                                 ("dem_throughput_paper.csv", 20211)])
def test_the_throughput_constants_are_the_committed_medians(name, particles):
    with open(RESULTS / name) as handle:
        rows = [r for r in csv.DictReader(handle) if r["variant"] == "deck" and r["nprocs"] == "1"]
    median = statistics.median(float(r["particle_steps_per_second"]) for r in rows)
    assert int(rows[0]["atoms"]) == particles
    assert_allclose(dict(regimes.THROUGHPUT)[particles], median, rtol=0.01)


def _at_froude(data, froude):
    return _scene(data, drum__omega=math.sqrt(froude / data["drum"]["radius"]))


@pytest.mark.parametrize(("low", "high", "regime"), [
    ("FROUDE_CASCADING", "FROUDE_CATARACTING", "cascading"),
    ("FROUDE_CATARACTING", "FROUDE_CENTRIFUGING", "cataracting"),
    ("FROUDE_CENTRIFUGING", None, "centrifuging"),
])
def test_the_froude_number_orders_the_fast_regimes(default_data, low, high, regime):
    lo = getattr(regimes, low)
    hi = getattr(regimes, high) if high else lo * 10
    prediction = predict_regime(_at_froude(default_data, math.sqrt(lo * hi)))
    assert prediction.regime == regime
    assert_allclose(prediction.numbers["froude"], math.sqrt(lo * hi), rtol=1e-9)


@pytest.mark.parametrize(("omega", "regime"), [(0.001, "avalanching"), (0.0013, "avalanching"),
                                               (0.0015, "rolling"), (0.01, "rolling")])
def test_the_avalanching_boundary_of_the_default_drum(default_data, omega, regime):
    # H = 20 d: measured avalanching at 0.001, rolling at 0.002; the boundary is their geometric mean, 0.0014
    default_data["phases"]["transient"] = {"seconds": 20.0}  # long enough to tilt the bed at these rates
    prediction = predict_regime(_scene(default_data, drum__omega=omega))
    assert prediction.regime == regime
    assert_allclose(prediction.numbers["avalanching_omega"], 0.0014, rtol=1e-12)


@pytest.mark.parametrize(("radius", "omega"), [(5.0, 0.0084), (10.0, 0.0084), (14.142135623730951, 0.0034292856),
                                               (20.0, 0.0014), (40.0, 0.0007), (75.0, 0.0014 * 20 / 75)])
def test_the_avalanching_boundary_is_held_interpolated_and_extrapolated(radius, omega):
    # halfway in log H between 10 and 20 d: the geometric mean of 0.0084 and 0.0014
    assert_allclose(regimes.avalanching_omega(radius), omega, rtol=1e-7)


def test_the_boundaries_are_ordered():
    assert regimes.FROUDE_CASCADING < regimes.FROUDE_CATARACTING < regimes.FROUDE_CENTRIFUGING
    (h_small, w_small), (h_large, w_large) = regimes.AVALANCHING_OMEGA
    assert h_small < h_large and w_small > w_large  # bigger drums roll at lower rates
    # the avalanching boundary lies below the cascading one at both measured sizes
    assert w_small**2 * h_small < regimes.FROUDE_CASCADING and w_large**2 * h_large < regimes.FROUDE_CASCADING
    assert regimes.REGIMES[0] == "static" and regimes.REGIMES[-1] == "centrifuging"


def test_a_slow_drum_avalanches_and_says_how_many_avalanches_it_will_see(smoke_data):
    # Fr = 0.002^2 * 10 = 4e-5; smoke phases: the drum turns 0.002 * 1.8 s / sqrt(d/g) = 0.21 rad
    smoke_data["phases"]["transient"] = {"seconds": 8.0}
    smoke_data["drum"]["omega"] = 0.002
    prediction = predict_regime(parse_scene(smoke_data))
    assert prediction.regime == "avalanching"
    assert_allclose(prediction.numbers["rotation_averaged_rad"], 0.002 * 0.8 / TIME_UNIT, rtol=0.01)
    assert "few_avalanches" in prediction.flags


def test_a_transient_too_short_to_tilt_the_bed_is_flagged(default_data):
    # Fr = 0.0125: rolling, but a transient of 0.2 s turns the drum 0.025 * 0.2 / sqrt(d/g) = 0.29 rad
    default_data["phases"]["transient"] = {"seconds": 0.2}
    prediction = predict_regime(parse_scene(default_data))
    assert prediction.regime == "rolling"
    assert "short_transient" in prediction.flags


@pytest.mark.parametrize("restitution", [0.1, 0.6, 0.99])
def test_restitution_sets_no_flag(default_data, restitution):
    # measured: 0.1-0.99 all rolled (benchmarks/results/stability.csv)
    assert predict_regime(_scene(default_data, grains__restitution=restitution)).flags == ()


@pytest.mark.parametrize(("fill", "flagged"), [(0.5, False), (regimes.FILL_RANGE[0] - 0.05, True),
                                               (regimes.FILL_RANGE[1] + 0.05, True)])
def test_a_fill_far_from_half_is_flagged(default_data, fill, flagged):
    default_data["phases"]["fill"] = {"seconds": 3.0}
    prediction = predict_regime(_scene(default_data, drum__fill_fraction=fill))
    assert ("fill_off_half" in prediction.flags) is flagged


def test_eq_17_scales_with_h_and_the_root_of_omega():
    def r17(omega, H=75.0):
        return domain.layer_thickness(omega, H).R_17

    assert_allclose(r17(0.004), 75 * math.sqrt(4 * 0.004 / (3 * 0.65)), rtol=1e-12)
    assert_allclose(r17(0.012) / r17(0.003), 2.0, rtol=1e-12)
    assert_allclose(r17(0.01, 60.0) / r17(0.01, 30.0), 2.0, rtol=1e-12)


def test_there_is_one_eq_17_the_model_s():
    assert not hasattr(regimes, "flowing_layer_thickness")


def test_the_scene_numbers_of_the_smoke_drum(smoke_data):
    numbers = scene_numbers(parse_scene(smoke_data))
    assert_allclose(numbers["froude"], 0.009, rtol=1e-12)
    assert numbers["grains_across_drum"] == 20.0 and numbers["layers_across_gap"] == 2.33
    # transient 1.0 s and average 0.8 s, rounded up to whole dump intervals
    assert_allclose(numbers["rotation_before_average_rad"], 0.03 * 1.0 / TIME_UNIT, rtol=0.02)
    assert_allclose(numbers["timestep_fraction_rayleigh"], 0.06, rtol=1e-12)


def test_the_time_step_bounds_stay_below_the_measured_blow_up():
    assert physics.HERTZ_BOUND < regimes.TIMESTEP_BLOWUP_HERTZ / 2
    assert physics.RAYLEIGH_BOUND < regimes.TIMESTEP_BLOWUP_RAYLEIGH / 2


def test_a_drum_between_avalanching_and_steady_rolling_is_flagged(default_data):
    # H = 20 d, Omega = 0.002: 1.43 times the avalanching boundary 0.0014, within the factor 1.75
    default_data["phases"]["transient"] = {"seconds": 10.0}
    prediction = predict_regime(_scene(default_data, drum__omega=0.002))
    assert prediction.regime == "rolling"
    assert "near_avalanching" in prediction.flags


@pytest.mark.parametrize(("radius", "fill", "flagged"), [(6.0, 0.5, False), (4.0, 0.5, True), (10.0, 0.2, True),
                                                         (10.0, 0.3, False)])
def test_a_bed_under_5_5_d_deep_is_thin(smoke_data, radius, fill, flagged):
    # measured: 4 d deep and 5.1 d deep (fill 0.2) slid on the wall; 6 d and 6.8 d (fill 0.3) did not
    smoke_data["drum"].update(radius=radius, fill_fraction=fill)
    smoke_data["phases"]["fill"] = {"seconds": 1.5}
    assert ("thin_bed" in predict_regime(parse_scene(smoke_data)).flags) is flagged
