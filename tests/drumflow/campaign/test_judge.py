"""drumflow.campaign.judge and python -m drumflow judge: a case table in, verdicts.csv and campaign.json out."""

import csv
import json
import re
import subprocess
import sys

import pytest

from drumflow.__main__ import main
from drumflow.campaign.errors import CampaignError
from drumflow.campaign.judge import CASE_COLUMNS, assemble_case_table, read_case_table, scene_family, write_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS, VERDICT_COLUMNS


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    folder = tmp_path_factory.mktemp("campaign")
    cases = [{"omega": w, "H": 20.0} for w in (0.01, 0.02, 0.03)]
    return write_synthetic_campaign(folder, cases, Truth(), seed=21)


def test_judge_writes_the_verdict_table_and_the_campaign(table, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["judge", str(table), "-o", str(out)]) == 0
    with (out / "verdicts.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == VERDICT_COLUMNS
    assert [r["claim_id"] for r in rows] == list(CLAIMS)
    campaign = json.loads((out / "campaign.json").read_text())
    assert [v["verdict"] for v in campaign["verdicts"]] == [r["verdict"] for r in rows]
    assert all(c["status"] == "fitted" for c in campaign["cases"])
    assert "creep_exponential" in capsys.readouterr().out


def test_sidecar_values_can_be_overridden_and_the_sidecar_may_then_be_missing(table, tmp_path):
    rows = read_case_table(table)
    for row in rows:
        (table.parent / row["profiles"]).with_suffix(".json").rename(tmp_path / f"{row['case']}.json")
    try:
        overridden = [{**r, "profiles": str(table.parent / r["profiles"]), "theta_deg": 40.0 + 100 * r["omega"],
                       "theta_err_deg": 0.3, "noise_floor": 2e-4} for r in rows]
        path = tmp_path / "cases.csv"
        write_case_table(path, overridden)
        assert main(["judge", str(path), "-o", str(tmp_path / "out")]) == 0
        campaign = json.loads((tmp_path / "out" / "campaign.json").read_text())
        assert [c["theta_deg"] for c in campaign["cases"]] == pytest.approx([41.0, 42.0, 43.0])
    finally:
        for row in rows:
            (tmp_path / f"{row['case']}.json").rename((table.parent / row["profiles"]).with_suffix(".json"))


@pytest.mark.parametrize(("content", "pattern"), [
    ("case,profiles,omega\n", r"missing column 'H'"),
    ("case,profiles,omega,H,colour\na,a.csv,0.02,20,red\n", r"unknown column 'colour'"),
    ("case,profiles,omega,H\n", r"a header and no cases"),
    ("case,profiles,omega,H\na,a.csv,fast,20\n", r"line 2: column 'omega' has a non-numeric value 'fast'"),
    ("case,profiles,omega,H\na,a.csv,0.02,-20\n", r"line 2: column 'H' has '-20'; allowed: 1 < H <= 100000 \("),
    ("case,profiles,omega,H\na,a.csv,0.02,20\na,b.csv,0.03,20\n", r"line 3: case 'a' appears twice"),
    ("case,profiles,omega,H\na,missing.csv,0.02,20\n", r"missing\.csv: no such file"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, content, pattern):
    path = tmp_path / "cases.csv"
    path.write_text(content)
    out = tmp_path / "out"
    assert main(["judge", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert re.search(pattern, err[0]), err[0]
    assert not out.exists()


def test_a_bad_tolerance_in_the_config_is_named(table, tmp_path, capsys):
    config = tmp_path / "config.yaml"
    config.write_text("verdicts:\n  gamma0_change: 0\n")
    assert main(["judge", str(table), "-o", str(tmp_path / "out"), "--config", str(config)]) == 2
    assert "verdicts.gamma0_change=0: allowed: a finite number > 0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_python_dash_m_drumflow(table, tmp_path):
    bad = subprocess.run([sys.executable, "-m", "drumflow", "judge"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_a_family_is_the_scene_apart_from_omega_H_restitution_seed_and_numerics():
    scene = {"drum": {"omega": 0.02, "radius": 20.0, "end_walls": "rotating"}, "grains": {"restitution": 0.6},
             "seed": 1, "phases": {"fill": 1.0}, "numerics": {"timestep_fraction": 0.06}}
    other = {"drum": {"omega": 0.04, "radius": 40.0, "end_walls": "rotating"}, "grains": {"restitution": 0.9},
             "seed": 7, "phases": {"fill": 1.6}, "numerics": {"timestep_fraction": 0.12}}
    walls = {**scene, "drum": {**scene["drum"], "end_walls": "frictionless"}}
    assert scene_family(scene) == scene_family(other) != scene_family(walls)


def test_the_case_table_columns_are_the_documented_ones():
    assert CASE_COLUMNS[:4] == ("case", "profiles", "omega", "H")


def test_the_spread_over_analysis_variants_joins_the_systematic_error(tmp_path):
    """A variant whose theta and layer differ widens the intervals that rest on them."""
    cases = [{"omega": w, "H": 75.0} for w in (0.011, 0.014, 0.018)]  # R/lambda 3.5-4.8: the layer is measured
    nominal = write_synthetic_campaign(tmp_path / "nominal", cases, Truth(gamma0=0.55, lam=2.8), seed=31)
    other = write_synthetic_campaign(tmp_path / "other", cases, Truth(gamma0=0.6, lam=2.8, phi_M_deg=36.0), seed=32)
    rows = read_case_table(nominal)
    variants = {r["case"]: r["profiles"] for r in read_case_table(other)}
    with_variants = [{**r, "variants": [variants[r["case"]]]} for r in rows]
    path = tmp_path / "with_variants.csv"
    write_case_table(path, with_variants)
    assert "variants" in path.read_text().splitlines()[0]
    plain = {c["case"]: c for c in json.loads((_judge(nominal, tmp_path / "a")).read_text())["cases"]}
    widened = {c["case"]: c for c in json.loads((_judge(path, tmp_path / "b")).read_text())["cases"]}
    for name, case in widened.items():
        slope = case["shapes"]["layer_slope"]
        assert slope["analysis_sys_err"] > 0.01  # gamma0 0.55 against 0.6: half the spread is 0.025
        assert slope["sys_err"] > plain[name]["shapes"]["layer_slope"]["sys_err"] == 0.0  # no window systematic
        assert case["theta_analysis_err_deg"] > 0.3
        assert [v["profiles"] for v in case["variants"]] == [str(tmp_path / "other" / variants[name])]


def _judge(table, out):
    assert main(["judge", str(table), "-o", str(out)]) == 0
    return out / "campaign.json"


def test_a_measured_flow_regime_decides_the_rolling_precondition(table, tmp_path):
    rows = read_case_table(table)
    rows[0]["flow_regime"] = "avalanching"
    path = tmp_path / "cases.csv"
    write_case_table(path, rows)
    campaign = json.loads(_judge(path, tmp_path / "out").read_text())
    first, second = campaign["cases"][0]["preconditions"]["rolling"], campaign["cases"][1]["preconditions"]["rolling"]
    assert not first["ok"] and "measured flow regime avalanching" in first["reason"]
    assert second["ok"] and "Froude number" in second["reason"] and "measured" not in second["reason"]
    creep = {v["claim_id"]: v for v in campaign["verdicts"]}["creep_exponential"]
    assert f"left out: {rows[0]['case']}: Froude number" in creep["evidence"]
    assert "measured flow regime avalanching" in creep["evidence"]


def test_the_workflow_case_table_reads_cpu_regime_and_variants(tmp_path):
    # The cost is the runner's cpu_time_s: 1,414 grains on 2 ranks, 812.5 CPU seconds (Snakemake's sampled
    # benchmark of the same job, which the case table no longer reads, would say less).
    diag = tmp_path / "d.json"
    diag.write_text('{"flow_regime": "rolling", "cpu_time_s": 812.5, "nprocs": 2}')
    variant = tmp_path / "v" / "c1" / "gaussian_kernel" / "profiles.csv"
    rows = assemble_case_table([{"case": "c1", "omega": 0.02, "H": 20.0}], profiles=[str(tmp_path / "p.csv")],
                               diagnostics=[str(diag)],
                               variants=[str(variant), str(tmp_path / "v" / "c2" / "mean" / "profiles.csv")],
                               outdir=tmp_path)
    assert rows == [{"case": "c1", "omega": 0.02, "H": 20.0, "profiles": "p.csv", "cpu_s": 812.5,
                     "variants": ["v/c1/gaussian_kernel/profiles.csv"], "flow_regime": "rolling"}]


def test_a_run_without_cpu_seconds_has_no_cost_and_a_bad_diagnostics_file_is_one_error(tmp_path):
    diag = tmp_path / "d.json"
    diag.write_text('{"cpu_time_s": null}')  # compute_diagnostics writes null where nothing was measured
    [row] = assemble_case_table([{"case": "c1", "omega": 0.02, "H": 20.0}], profiles=["p.csv"], diagnostics=[diag],
                                variants=[], outdir=tmp_path)
    assert row["cpu_s"] is None
    diag.write_text('{"cpu_time_s": "812.5"}')
    with pytest.raises(CampaignError, match=r"d.json: cpu_time_s is '812.5'; expected a number$"):
        assemble_case_table([{"case": "c1", "omega": 0.02, "H": 20.0}], profiles=["p.csv"], diagnostics=[diag],
                            variants=[], outdir=tmp_path)
    with pytest.raises(CampaignError, match=r"missing.json: not found"):
        assemble_case_table([{"case": "c1", "omega": 0.02, "H": 20.0}], profiles=["p.csv"],
                            diagnostics=[tmp_path / "missing.json"], variants=[], outdir=tmp_path)


def test_a_run_stopped_at_its_errors_prices_the_averaging_it_did(tmp_path):
    stopped = tmp_path / "d.json"
    # planned: 4 s of averaging after 4 s of fill and transient, f = 1/2; it averaged 1 s of the 4.
    stopped.write_text(json.dumps({"average_stop": {"average_time": 1.0, "average_time_max": 4.0, "stopped": True}}))
    plain = tmp_path / "e.json"
    plain.write_text("{}")
    cases = [{"case": c, "omega": 0.02, "H": 20.0, "average_fraction": 0.5} for c in ("c1", "c2")]
    rows = assemble_case_table(cases, profiles=["p1.csv", "p2.csv"], diagnostics=[str(stopped), str(plain)],
                               variants=[], outdir=tmp_path)
    assert rows[0]["average_fraction"] == pytest.approx(1.0 / 5.0)  # 1 s of the 5 s it ran
    assert rows[1]["average_fraction"] == 0.5
