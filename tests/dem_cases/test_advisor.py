"""The advisor: cheapest admissible settings from a measured table, combined within the tolerance."""

import csv
import json
import math

import pytest

from dem_cases.advisor import AdviceError, advise, read_table
from dem_cases.cli import main
from dem_cases.spec import builtin_scene, load_scene, parse_scene

QUANTITY_NAMES = ("gamma0", "lam", "theta", "decay")


def row(knob, value, cpu_ratio, rel=0.0, half=0.01, **per_quantity):
    """A table row whose every quantity shifts by `rel` +- `half` (95%), unless given per quantity."""
    out = {"knob": knob, "value": str(value), "cpu_ratio": cpu_ratio, "n_seeds": 5}
    for q in QUANTITY_NAMES:
        r, h = per_quantity.get(q, (rel, half))
        out.update({f"rel_{q}": r, f"rel_lo_{q}": r - h, f"rel_hi_{q}": r + h})
    return out


REFERENCE_ROW = {"knob": "reference", "value": "reference", "cpu_ratio": 1.0, "n_seeds": 6,
                 **{f"{k}_{q}": math.nan for q in QUANTITY_NAMES for k in ("rel", "rel_lo", "rel_hi")}}


def write(tmp_path, rows):
    path = tmp_path / "tradeoff.csv"
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


@pytest.fixture
def default_scene():
    return load_scene(builtin_scene("default"))


def reference_at_002(scene):
    data = scene.to_dict()
    data["drum"]["omega"] = 0.02
    return parse_scene(data)


def test_the_cheapest_admissible_value_of_each_knob_is_taken(default_scene):
    table = [REFERENCE_ROW,
             row("timestep_fraction", 0.12, 0.55, rel=0.01, half=0.02),
             row("timestep_fraction", 0.18, 0.40, rel=0.04, half=0.03)]   # crosses +5%: not admissible
    advice = advise(reference_at_002(default_scene), 0.05, ["gamma0"], table=table)
    assert advice.overrides == {"numerics.timestep_fraction": 0.12}
    assert advice.speedup == pytest.approx(2.0, rel=1e-3)   # steps halve with the time step
    assert advice.differences == []
    # A looser tolerance admits the cheaper one.
    assert advise(reference_at_002(default_scene), 0.10, ["gamma0"], table=table).overrides == {
        "numerics.timestep_fraction": 0.18}


def test_only_the_quantities_asked_for_are_judged(default_scene):
    table = [REFERENCE_ROW, row("contact_model", "hooke", 0.8, theta=(0.2, 0.01))]
    scene = reference_at_002(default_scene)
    assert advise(scene, 0.05, ["gamma0", "lam"], table=table).overrides == {"grains.contact_model": "hooke"}
    assert advise(scene, 0.05, ["gamma0", "theta"], table=table).overrides == {}


def test_knobs_combine_only_while_their_summed_bounds_stay_within_the_tolerance(default_scene):
    table = [REFERENCE_ROW,
             row("timestep_fraction", 0.12, 0.5, rel=0.02, half=0.02),      # hi +0.04
             row("youngs_modulus_pa", 5.0e5, 0.3, rel=0.015, half=0.02)]    # hi +0.035: cheapest, taken first
    advice = advise(reference_at_002(default_scene), 0.05, ["gamma0"], table=table)
    assert list(advice.overrides) == ["grains.youngs_modulus_pa"]
    assert any("summed 95% bounds" in text for text in advice.rejected)
    both = advise(reference_at_002(default_scene), 0.08, ["gamma0"], table=table)
    assert set(both.overrides) == {"grains.youngs_modulus_pa", "numerics.timestep_fraction"}
    assert both.combined["gamma0"] == pytest.approx((-0.005, 0.075))
    assert any(line.startswith("combined: measured one knob at a time") for line in both.lines())


def test_a_knob_whose_cheapest_value_does_not_combine_falls_back_to_its_next(default_scene):
    table = [REFERENCE_ROW,
             row("youngs_modulus_pa", 5.0e5, 0.3, rel=0.015, half=0.02),    # hi +0.035: cheapest, taken first
             row("timestep_fraction", 0.18, 0.4, rel=0.02, half=0.02),      # hi +0.04: with it +0.075
             row("timestep_fraction", 0.12, 0.5, rel=0.0, half=0.01)]       # hi +0.01: with it +0.045
    advice = advise(reference_at_002(default_scene), 0.05, ["gamma0"], table=table)
    assert advice.overrides == {"grains.youngs_modulus_pa": 5.0e5, "numerics.timestep_fraction": 0.12}
    assert advice.combined["gamma0"] == pytest.approx((-0.015, 0.045))
    assert any(text.startswith("timestep_fraction = 0.18 as well") for text in advice.rejected)


def test_a_setting_that_breaks_the_scene_is_not_advised(default_scene):
    # Soft grains tighten the Hertz bound: 0.18 of the Rayleigh time is past it at E = 1e5 Pa.
    table = [REFERENCE_ROW, row("youngs_modulus_pa", 1.0e5, 0.2), row("timestep_fraction", 0.18, 0.4)]
    advice = advise(reference_at_002(default_scene), 0.05, ["gamma0"], table=table)
    assert [c.knob for c in advice.choices] == ["youngs_modulus_pa"]   # the larger saving, taken first
    assert any(text.startswith("timestep_fraction = 0.18 with the others:") and "Hertz" in text
               for text in advice.rejected), advice.rejected


def test_what_defines_the_drum_is_never_advised(default_scene):
    table = [REFERENCE_ROW, row("drum_radius", 12.0, 0.2), row("restitution", 0.1, 0.5),
             row("end_walls", "periodic", 0.5)]
    assert advise(reference_at_002(default_scene), 0.5, ["gamma0"], table=table).overrides == {}


def test_rolling_friction_is_turned_off_when_its_measured_shift_allows(default_scene):
    data = reference_at_002(default_scene).to_dict()
    data["friction"]["rolling"] = 0.05
    table = [REFERENCE_ROW, row("rolling_friction", 0.05, 1.25)]
    advice = advise(parse_scene(data), 0.05, ["gamma0"], table=table)
    assert advice.overrides == {"friction.rolling": None}
    assert advice.speedup == pytest.approx(1.25)
    # At a value the table did not measure, nothing is said about it.
    data["friction"]["rolling"] = 0.2
    assert advise(parse_scene(data), 0.05, ["gamma0"], table=table).overrides == {}


def test_a_shorter_average_is_advised_only_when_its_shift_is_measured_within(default_scene):
    table = [REFERENCE_ROW, row("average_seconds", 0.5, 0.4, rel=0.0, half=0.2),
             row("average_seconds", 2.0, 0.7, rel=0.0, half=0.03)]
    advice = advise(reference_at_002(default_scene), 0.05, ["gamma0"], table=table)
    assert advice.overrides == {"phases.average": {"seconds": 2.0}}
    assert advice.speedup > 1.0


def test_a_scene_unlike_the_measured_drum_is_advised_with_each_difference_said(default_scene, tmp_path, capsys):
    table = write(tmp_path, [REFERENCE_ROW, row("timestep_fraction", 0.12, 0.55)])
    advice = advise(default_scene, 0.05, ["gamma0"], table=table)   # Omega = 0.025, not 0.02
    assert advice.overrides == {"numerics.timestep_fraction": 0.12}
    assert advice.differences and "drum.omega = 0.025" in advice.differences[0]
    path = tmp_path / "scene.yaml"
    path.write_text(builtin_scene("default").read_text())
    assert main(["advise", str(path), "--tolerance", "0.05", "--table", str(table)]) == 0
    out = capsys.readouterr().out
    assert "outside what was measured: drum.omega = 0.025" in out
    assert "{" not in out  # the JSON only with --json
    assert main(["advise", str(path), "--tolerance", "0.05", "--table", str(table), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["extrapolated"] is True and summary["overrides"] == {"numerics.timestep_fraction": 0.12}


@pytest.mark.parametrize(("args", "words"), [
    (["--tolerance", "0"], "--tolerance 0.0 must lie between 0 and 1"),
    (["--tolerance", "1.5"], "must lie between 0 and 1"),
    (["--tolerance", "0.05", "--quantities", "gamma0,viscosity"], "allowed: decay"),
    (["--tolerance", "0.05", "--strict"], "outside what the table measured"),
])
def test_bad_requests_are_refused_in_one_line(tmp_path, capfd, args, words):
    from drumflow_base.cli import run_cli

    table = write(tmp_path, [REFERENCE_ROW, row("timestep_fraction", 0.12, 0.55)])
    with pytest.raises(SystemExit) as info:
        raise SystemExit(run_cli(main, ["advise", str(builtin_scene("default")), "--table", str(table), *args]))
    assert info.value.code == 2
    err = capfd.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


def test_a_damaged_table_is_refused_naming_the_cell(tmp_path):
    rows = [REFERENCE_ROW, row("timestep_fraction", 0.12, 0.55)]
    rows[1]["rel_lo_gamma0"] = "low"
    with pytest.raises(AdviceError, match=r"line 3: rel_lo_gamma0='low' is not a number"):
        read_table(write(tmp_path, rows))
    (tmp_path / "other.csv").write_text("knob,value\nx,1\n")
    with pytest.raises(AdviceError, match="not a tradeoff table"):
        read_table(tmp_path / "other.csv")
