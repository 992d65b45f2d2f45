"""``python -m dem_cases check``: the predicted regime, the cost and the warnings; refusals in one line."""

import json
import math

import pytest
import yaml
from numpy.testing import assert_allclose

from dem_cases.cli import main
from dem_cases.spec import builtin_scene
from drumflow_base.cli import run_cli


@pytest.fixture
def default_data():
    return yaml.safe_load(builtin_scene("default").read_text().replace("5.0e6", "5.0e+6"))


def check(capsys, path, *flags):
    status = run_cli(main, ["check", str(path), *flags])
    out = capsys.readouterr()
    return status, out.out, out.err


def summary(capsys, path) -> dict:
    """The summary `check --json` prints: one JSON document and nothing else."""
    status, out, err = check(capsys, path, "--json")
    assert status == 0 and err == ""
    return json.loads(out)


def lines_of(stdout: str) -> list[str]:
    assert "{" not in stdout  # text only, without --json
    return stdout.splitlines()


def test_check_prints_regime_numbers_cost_and_warnings(capsys):
    status, out, err = check(capsys, builtin_scene("smoke"))
    assert status == 0 and err == ""
    lines = lines_of(out)
    assert lines[0].endswith("smoke.yaml: valid scene")
    assert lines[1].startswith("regime: rolling (Omega = 0.03 above the avalanching boundary 0.0084 and Froude number")
    assert lines[2].startswith("numbers: Omega = 0.03 (avalanching below 0.0084 at this H); Froude number"
                               " Omega^2 H = 0.009;")
    assert lines[3].startswith("cost: ")
    assert [line for line in lines if line.startswith("warning: ")] == [lines[4]]
    assert "layer_within_lambda" in lines[4]
    assert not any(line.startswith("model: ") for line in lines)


def test_the_cost_figure_is_the_hand_worked_estimate(capsys):
    _, out, _ = check(capsys, builtin_scene("smoke"))
    summed = summary(capsys, builtin_scene("smoke"))
    steps = summed["steps"]["total"]
    # 346 grains at the measured 4.5e6 particle-steps per core-second, one core
    expected_hours = 346 * steps / 4.5e6 / 3600
    assert_allclose(summed["cost"]["core_hours"], expected_hours, rtol=1e-12)
    assert f"cost: {expected_hours:.3g} core-hours" in out
    assert f"346 grains x {steps:,} steps" in out


def test_the_json_comes_only_with_json_and_keeps_its_fields(capsys):
    _, out, _ = check(capsys, builtin_scene("default"))
    assert "{" not in out and '"particle_count"' not in out
    summed = summary(capsys, builtin_scene("default"))
    assert set(summed) == {"particle_count", "timestep_si", "steps", "regime", "cost"}
    numbers = summed["regime"]["numbers"]
    for name in ("froude", "flowing_layer_thickness", "radius_over_layer", "layer_over_lambda", "particles"):
        assert name in numbers
    domain = summed["regime"]["domain"]
    assert {"claims_outside_domain", "domain_omega_min", "domain_H_min"} <= set(domain)


def test_a_rolling_drum_at_r_over_lambda_1_says_which_claims_it_cannot_test(capsys):
    # H = 20 d, Omega = 0.025: R_17 = 20 (0.1 / 1.95)^(1/2) = 4.529 d, R = (-2.85 + (4 R_17^2 - 2.85^2)^(1/2)) / 2
    r17 = 20 * math.sqrt(0.1 / 1.95)
    R = (-2.85 + math.sqrt(4 * r17**2 - 2.85**2)) / 2
    assert round(R / 2.85, 2) == 1.01
    _, out, _ = check(capsys, builtin_scene("default"))
    lines = lines_of(out)
    assert "warning:" not in out and "the Bonamy-Mills model applies" not in out
    assert ("domain: this case cannot test creep_exponential, creep_length, layer_linear, gamma0_vs_R,"
            " gamma0_vs_theta, gamma0_vs_restitution, nu_two_plateaus: R/lambda = 1.01 < 3") in out
    assert "domain: R_scaling is judged at any R/lambda with the finite-lambda R (H/R = 6.96 >= 3)" in out
    # R = 3 lambda needs R_17^2 = 12.5 lambda^2: Omega = 3 0.65 12.5 2.85^2 / (4 20^2) = 0.124 (Froude 0.31,
    # cascading) at H = 20 d, or H = 12.5^(1/2) 2.85 / (0.1 / 1.95)^(1/2) = 44.5 d at Omega = 0.025 (Froude 0.0278)
    assert ("domain: to reach R/lambda >= 3: at H = 20 d, no rolling Omega (Omega >= 0.124 would, at a Froude"
            " number 0.306 >= 0.03: cascading); at Omega = 0.025, H >= 44.5 d (Froude number 0.0278, rolling)") in lines
    assert lines[-1] == ("model: a steady rolling flow, flat at the centre, but outside the model's domain for 7 of"
                         " its claims (domain: above)")
    domain = summary(capsys, builtin_scene("default"))["regime"]["domain"]
    assert domain["domain_omega_min"] is None
    assert_allclose(domain["domain_H_min"], math.sqrt(12.5) * 2.85 / math.sqrt(0.1 / 1.95), rtol=1e-9)


def test_the_30_d_drum_at_omega_0_015_is_outside_and_needs_a_57_d_drum(capsys, write_scene, default_data):
    default_data["drum"].update(radius=30.0, omega=0.015)
    path = write_scene(default_data)
    _, out, _ = check(capsys, path)
    # R_17 = 30 (0.06 / 1.95)^(1/2) = 5.262 d (R/lambda 1.85 at leading order); R = 3.64 d, R/lambda = 1.28
    assert ("R = 3.64 d (R^2 + lambda R + lambda^2/2 = R_17^2, R_17 = 5.26 d by Eq. 17; H/R = 8.24,"
            " R/lambda = 1.28)") in out
    assert "this case cannot test creep_exponential" in out and "R/lambda = 1.28 < 3" in out
    assert "the Bonamy-Mills model applies" not in out
    numbers, domain = (summary(capsys, path)["regime"][k] for k in ("numbers", "domain"))
    r17 = 30 * math.sqrt(4 * 0.015 / (3 * 0.65))
    assert_allclose(numbers["flowing_layer_thickness_eq17"], r17, rtol=1e-12)
    assert_allclose(numbers["layer_over_lambda"], (-2.85 + math.sqrt(4 * r17**2 - 2.85**2)) / 2 / 2.85, rtol=1e-12)
    assert domain["claims_outside_domain"] == ["creep_exponential", "creep_length", "layer_linear", "gamma0_vs_R",
                                               "gamma0_vs_theta", "gamma0_vs_restitution", "nu_two_plateaus"]
    assert domain["domain_omega_min"] is None  # 0.055 at H = 30 d: Froude 0.091, past rolling
    assert_allclose(domain["domain_H_min"], 57.4436, rtol=1e-5)


def test_a_scene_in_the_model_s_domain_says_so(capsys, write_scene, default_data):
    # H = 60 d, Omega = 0.015: R_17^2 = 3600 0.06 / 1.95 = 110.77 d^2, R = (-2.85 + (4 R_17^2 - 2.85^2)^(1/2)) / 2
    # = 9.003 d: R/lambda = 3.16, H/R = 6.66
    default_data["drum"].update(radius=60.0, omega=0.015)
    default_data["phases"]["fill"] = {"seconds": 1.2}  # 12,917 grains in three batches
    path = write_scene(default_data)
    _, out, _ = check(capsys, path)
    assert "warning:" not in out and "domain:" not in out
    assert lines_of(out)[-1] == ("model: the Bonamy-Mills model applies (a steady rolling flow, flat at the centre,"
                                 " R/lambda = 3.16 and H/R = 6.66): every claim can be tested")
    domain = summary(capsys, path)["regime"]["domain"]
    assert domain["claims_outside_domain"] == [] and domain["claims_outside_domain_why"] == {}
    assert_allclose(domain["R_over_lambda"], (-2.85 + math.sqrt(4 * 60**2 * 0.06 / 1.95 - 2.85**2)) / 2 / 2.85,
                    rtol=1e-12)
    # the domain begins at Omega = 3 0.65 12.5 2.85^2 / (4 60^2) = 0.01375 here, and at H = 57.44 d at this Omega
    assert_allclose(domain["domain_omega_min"], 3 * 0.65 * 12.5 * 2.85**2 / (4 * 60**2), rtol=1e-9)
    assert_allclose(domain["domain_H_min"], 57.4436, rtol=1e-5)


@pytest.mark.parametrize(("change", "regime", "warning"), [
    ({"drum": {"omega": 3.0}}, "centrifuging", "warning: centrifuging: the grains ride round on the wall"),
    ({"drum": {"omega": 1e-5}}, "static", "the bed never flows"),
    ({"drum": {"radius": 2.5}}, None, "warning: thin_bed: the bed is 2.5 d deep at the drum centre"),
    ({"drum": {"thickness": 1.01, "end_walls": "periodic"}}, None, "warning: single_layer: the gap W = 1.01 d"),
])
def test_the_scenes_check_once_called_valid_without_a_word_now_warn(capsys, write_scene, default_data, change,
                                                                    regime, warning):
    for group, values in change.items():
        default_data[group].update(values)
    if default_data["drum"]["end_walls"] == "periodic":
        del default_data["friction"]["particle_end_wall"]
    path = write_scene(default_data)
    status, out, _ = check(capsys, path)
    assert status == 0
    assert warning in out
    if regime is not None:
        assert summary(capsys, path)["regime"]["regime"] == regime
        assert lines_of(out)[1].startswith(f"regime: {regime} (")
    assert "model: " not in out


def test_real_steel_shows_its_54_million_steps_and_hours(capsys, write_scene, default_data):
    default_data["grains"]["youngs_modulus_pa"] = 2e11
    path = write_scene(default_data)
    _, out, _ = check(capsys, path)
    summed = summary(capsys, path)
    assert 53e6 < summed["steps"]["total"] < 55e6
    hours = 1414 * summed["steps"]["total"] / 4.5e6 / 3600
    assert_allclose(summed["cost"]["core_hours"], hours, rtol=1e-12)
    assert f"cost: {hours:.3g} core-hours" in out and "1,414 grains x 53," in out


@pytest.mark.parametrize(("change", "field"), [
    ({"drum": {"thickness": 1.01}}, "drum.thickness"),      # one layer cannot even be filled between end walls
    ({"drum": {"thickness": 1.2}}, "drum.thickness"),
    ({"drum": {"thickness": 0.9, "end_walls": "periodic"}}, "drum.thickness"),  # a gap below one grain
    ({"numerics": {"timestep_fraction": 0.75}}, "numerics.timestep_fraction"),  # measured blow-up
    ({"drum": {"radius": 1.5}}, "drum.radius"),            # LIGGGHTS cannot fill it
    ({"drum": {"fill_fraction": 0.002}}, "drum.fill_fraction"),  # 2 grains in H = 20 d
])
@pytest.mark.parametrize("command", ["check", "render"])
def test_a_scene_that_cannot_run_is_refused_in_one_line(capsys, write_scene, default_data, tmp_path, change, field,
                                                        command):
    for group, values in change.items():
        default_data[group].update(values)
    if default_data["drum"]["end_walls"] == "periodic":
        del default_data["friction"]["particle_end_wall"]
    out_dir = tmp_path / "run"
    argv = [command, str(write_scene(default_data))] + (["-o", str(out_dir)] if command == "render" else [])
    status = run_cli(main, argv)
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1 and field in captured.err, captured.err
    assert not out_dir.exists()


def test_the_gap_refusal_names_the_region_and_the_least_gap(capsys, write_scene, default_data):
    default_data["drum"]["thickness"] = 1.1
    run_cli(main, ["check", str(write_scene(default_data))])
    err = capsys.readouterr().err
    # half a neighbour skin (0.125 d) off each end wall: 1.1 - 0.25 = 0.85 d
    assert "drum.thickness=1.1 leaves a fill region 0.85 d wide between rotating end walls" in err
    assert "narrower than a grain" in err and "allowed: >= 1.25" in err


@pytest.mark.parametrize("thickness", [1.25, 1.3])
def test_just_wide_enough_gaps_pass(capsys, write_scene, default_data, thickness):
    # measured: W = 1.25 d and 1.3 d fill and run (benchmarks/results/stability.csv)
    default_data["drum"]["thickness"] = thickness
    path = write_scene(default_data)
    status, out, _ = check(capsys, path)
    assert status == 0 and "single_layer" in out
    assert math.isclose(summary(capsys, path)["regime"]["numbers"]["layers_across_gap"], thickness)


def test_the_grain_count_refusal_names_the_count_and_the_least(capsys, write_scene, default_data):
    # H = 20 d, W = 2.33 d: a fill of 0.002 packs 0.517 W (0.002 pi H^2 - 0.215 * 2 alpha H) into 2 grains
    default_data["drum"]["fill_fraction"] = 0.002
    run_cli(main, ["check", str(write_scene(default_data))])
    err = capsys.readouterr().err
    assert "drum.fill_fraction=0.002 fills the drum with 2 grains" in err and "at least 10 grains" in err


@pytest.mark.parametrize(("radius", "fill"), [(2.0, 0.5), (10.0, 0.02)])
def test_the_smallest_beds_that_ran_pass_and_are_flagged(capsys, write_scene, default_data, radius, fill):
    # measured: 11 grains in H = 2 d and 10 grains filling 0.02 of H = 10 d ran (and slid on the wall)
    default_data["drum"].update(radius=radius, fill_fraction=fill)
    default_data["phases"]["fill"] = {"seconds": 2.0}
    status, out, _ = check(capsys, write_scene(default_data))
    assert status == 0 and "warning: thin_bed" in out


def test_check_of_an_error_target_prices_the_most_it_can_take(capsys, default_data, tmp_path):
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text(yaml.safe_dump(default_data))
    default_data["phases"]["average"] = {"until_error": {"gamma0": 0.05, "theta": 0.01},
                                         "max": default_data["phases"]["average"]}
    target = tmp_path / "target.yaml"
    target.write_text(yaml.safe_dump(default_data))
    _, out_fixed, _ = check(capsys, fixed)
    status, out, _ = check(capsys, target)
    assert status == 0
    assert summary(capsys, target)["cost"] == summary(capsys, fixed)["cost"]  # max is the fixed span: the same most
    line = next(line for line in lines_of(out) if line.startswith("averaging: "))
    assert "gamma0 <= 5%, theta <= 1%" in line and "the most it takes" in line
    assert summary(capsys, target)["average"]["until_error"] == {"gamma0": 0.05, "theta": 0.01}
    assert not any(line.startswith("averaging: ") for line in lines_of(out_fixed))
