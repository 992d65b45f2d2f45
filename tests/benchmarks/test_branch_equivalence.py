"""benchmarks/branch_equivalence.py on hand-made campaigns: the arithmetic, the verdicts and the refusals."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _case(name, gamma0, err):
    return {"case": name, "gamma0": gamma0, "gamma0_err": err, "lam": 3.0, "lam_err": 0.03, "R": 10.0, "R_err": 0.1,
            "decay_length": 1.5, "decay_length_err": 0.015, "theta_deg": 50.0, "theta_err_deg": 0.05}


def _run(campaign, *args):
    return subprocess.run([sys.executable, "benchmarks/branch_equivalence.py", str(campaign), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_the_difference_its_error_and_the_verdict_are_the_hand_worked_ones(tmp_path):
    campaign = tmp_path / "campaign.json"
    cases = [_case("b", 0.70, 0.006), _case("f1", 0.71, 0.008), _case("f2", 0.69, 0.006)]
    campaign.write_text(json.dumps({"cases": cases}))
    out = tmp_path / "eq.csv"
    done = _run(campaign, "--branched", "b", "--from-fill", "f1", "f2", "-o", str(out))
    assert done.returncode == 0, done.stderr
    with out.open(newline="") as handle:
        rows = {(r["comparison"], r["quantity"]): r for r in csv.DictReader(handle)}
    row = rows[("b vs f1 + f2", "gamma0")]
    # mean 0.70, its error sqrt(0.008^2 + 0.006^2) / 2 = 0.005; the seeds' chi2 = (0.01/0.008)^2 + (0.01/0.006)^2
    chi2 = (0.01 / 0.008) ** 2 + (0.01 / 0.006) ** 2
    expected_err = math.sqrt(0.006**2 + (math.sqrt(chi2) * 0.005) ** 2)
    assert abs(float(row["difference"])) < 1e-12
    assert math.isclose(float(row["difference_err"]), expected_err, rel_tol=1e-12)
    assert row["verdict"] == "holds"  # +-1.96 * 0.0107 / 0.70 = +-3.0%, inside 5%
    theta = rows[("b vs f1 + f2", "theta_deg")]
    assert theta["verdict"] == "holds" and float(theta["p_value"]) == 1.0
    seeds = rows[("f1 vs f2", "gamma0")]
    assert math.isclose(float(seeds["difference"]), 0.02, rel_tol=1e-9) and seeds["verdict"] == "inconclusive"


def test_a_branch_far_from_the_fills_fails(tmp_path):
    campaign = tmp_path / "campaign.json"
    campaign.write_text(json.dumps({"cases": [_case("b", 0.80, 0.005), _case("f1", 0.70, 0.005)]}))
    done = _run(campaign, "--branched", "b", "--from-fill", "f1")
    assert done.returncode == 0, done.stderr
    line = next(line for line in done.stdout.splitlines() if ": gamma0:" in line)
    assert line.endswith("within +-5%: fails") and "+14.29%" in line


def test_an_unknown_case_or_a_bad_file_is_one_line_and_writes_nothing(tmp_path):
    campaign = tmp_path / "campaign.json"
    campaign.write_text(json.dumps({"cases": [_case("b", 0.8, 0.005)]}))
    out = tmp_path / "eq.csv"
    done = _run(campaign, "--branched", "b", "--from-fill", "nope", "-o", str(out))
    assert done.returncode == 2 and not out.exists()
    assert done.stderr.strip().splitlines() == [f"branch_equivalence: {campaign}: no case 'nope' (its cases: b)"]
    campaign.write_text("{not json")
    done = _run(campaign, "--branched", "b", "--from-fill", "b")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert "not a judged campaign.json" in done.stderr


def test_a_quantity_without_an_error_is_not_tested(tmp_path):
    campaign = tmp_path / "campaign.json"
    branched = {**_case("b", 0.70, 0.006), "decay_length": None, "decay_length_err": None}
    campaign.write_text(json.dumps({"cases": [branched, _case("f1", 0.70, 0.006)]}))
    out = tmp_path / "eq.csv"
    done = _run(campaign, "--branched", "b", "--from-fill", "f1", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "b vs f1: decay_length: not tested (no value with an error)" in done.stdout
    with out.open(newline="") as handle:
        verdicts = {r["quantity"]: r["verdict"] for r in csv.DictReader(handle)}
    assert verdicts["decay_length"] == "not tested" and verdicts["gamma0"] == "holds"
