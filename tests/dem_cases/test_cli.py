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


def check(capsys, path):
    status = run_cli(main, ["check", str(path)])
    out = capsys.readouterr()
    return status, out.out, out.err


def summary_of(stdout: str) -> dict:
    return json.loads(stdout[stdout.index("\n{") + 1:])


def lines_of(stdout: str) -> list[str]:
    return stdout[:stdout.index("\n{")].splitlines()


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


def test_the_cost_figure_is_the_hand_worked_estimate(capsys):
    _, out, _ = check(capsys, builtin_scene("smoke"))
    summary = summary_of(out)
    steps = summary["steps"]["total"]
    # 346 grains at the measured 4.5e6 particle-steps per core-second, one core
    expected_hours = 346 * steps / 4.5e6 / 3600
    assert_allclose(summary["cost"]["core_hours"], expected_hours, rtol=1e-12)
    assert f"cost: {expected_hours:.3g} core-hours" in out
    assert f"346 grains x {steps:,} steps" in out


def test_a_scene_in_the_model_s_regime_says_so(capsys):
    _, out, _ = check(capsys, builtin_scene("default"))
    assert "warning:" not in out
    assert "model: the Bonamy-Mills model applies" in out
    assert summary_of(out)["regime"]["regime"] == "rolling"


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
    status, out, _ = check(capsys, write_scene(default_data))
    assert status == 0
    assert warning in out
    if regime is not None:
        assert summary_of(out)["regime"]["regime"] == regime
        assert lines_of(out)[1].startswith(f"regime: {regime} (")
    assert "model: the Bonamy-Mills model applies" not in out


def test_real_steel_shows_its_54_million_steps_and_hours(capsys, write_scene, default_data):
    default_data["grains"]["youngs_modulus_pa"] = 2e11
    _, out, _ = check(capsys, write_scene(default_data))
    summary = summary_of(out)
    assert 53e6 < summary["steps"]["total"] < 55e6
    hours = 1414 * summary["steps"]["total"] / 4.5e6 / 3600
    assert_allclose(summary["cost"]["core_hours"], hours, rtol=1e-12)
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
    status, out, _ = check(capsys, write_scene(default_data))
    assert status == 0 and "single_layer" in out
    assert math.isclose(summary_of(out)["regime"]["numbers"]["layers_across_gap"], thickness)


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
    assert summary_of(out)["cost"] == summary_of(out_fixed)["cost"]  # max is the fixed span: the same most
    line = next(line for line in lines_of(out) if line.startswith("averaging: "))
    assert "gamma0 <= 5%, theta <= 1%" in line and "the most it takes" in line
    assert summary_of(out)["average"]["until_error"] == {"gamma0": 0.05, "theta": 0.01}
    assert not any(line.startswith("averaging: ") for line in lines_of(out_fixed))
