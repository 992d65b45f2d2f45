"""benchmarks/analysis_bias.py: its --smoke run from a fresh process, its refusals, and the bias arithmetic by hand."""

import csv
import importlib.util
import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "analysis_bias.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def analysis_bias():
    spec = importlib.util.spec_from_file_location("analysis_bias", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_smoke_writes_the_table_into_the_given_folder(tmp_path, analysis_bias):
    out = tmp_path / "out"
    done = _run("--smoke", "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    with (out / "analysis_bias.csv").open(newline="") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
    assert tuple(reader.fieldnames) == analysis_bias.TABLE_COLUMNS
    choices = {r["choice"] for r in rows}
    assert {"heaviside_frame", "gaussian_kernel", "mean_surface", "top_down", "bottom_up", "bottom_down"} <= choices
    assert {r["quantity"] for r in rows} == {"gamma0", "lam", "R", "theta_deg"}
    assert all(int(r["n_seeds"]) == 2 for r in rows)
    assert all(math.isfinite(float(r["bias"])) and math.isfinite(float(r["half_spread"])) for r in rows)
    summary = json.loads((out / "analysis_bias.json").read_text())
    assert summary["smoke"] is True and summary["settings"]["seeds"] == 2
    assert summary["settings"]["judge_variants"] == ["gaussian_kernel", "mean_surface"]
    assert (out / "analysis_bias_fits.csv").is_file()
    assert "half spread %" in done.stdout


@pytest.mark.parametrize(("args", "flag"), [(("--seeds", "1"), "--seeds=1"), (("--frames", "3"), "--frames=3"),
                                            (("--offset-jitter", "-1"), "--offset-jitter=-1.0")])
def test_a_bad_value_is_refused_in_one_line_with_exit_2(tmp_path, args, flag):
    done = _run(*args, "--output-dir", str(tmp_path / "out"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "allowed" in lines[0], done.stderr
    assert not (tmp_path / "out").exists()


@dataclass(frozen=True)
class _Truth:
    name: str = "t"
    H: float = 30.0
    lam: float = 2.0
    R_over_lambda: float = 3.0
    gamma0: float = 0.5
    theta_deg: float = 40.0

    @property
    def R(self):
        return self.lam * self.R_over_lambda

    def value(self, q):
        return {"gamma0": self.gamma0, "lam": self.lam, "R": self.R, "theta_deg": self.theta_deg}[q]


def _rec(seed, choice, gamma0, err=0.01, status="fitted"):
    return {"truth": "t", "seed": seed, "choice": choice, "status": status, "gamma0": gamma0, "gamma0_err": err}


def test_the_bias_its_error_the_paired_difference_and_the_half_spread_by_hand(analysis_bias):
    # truth gamma0 = 0.5; baseline 0.51, 0.53 (mean 0.52, bias 0.02, se 0.01);
    # variant 0.49, 0.55 (bias 0.02, se 0.03; paired differences -0.02, +0.02);
    # other 0.50 then a failed fit (one seed: no error over seeds).
    records = [_rec(1, "base", 0.51, 0.004), _rec(2, "base", 0.53, 0.006),
               _rec(1, "var", 0.49), _rec(2, "var", 0.55),
               _rec(1, "other", 0.50), _rec(2, "other", None, status="failed")]
    rows = analysis_bias.measure_bias(records, [_Truth()], baseline="base", judge_choices=["var"],
                                      campaign_err_rel={"gamma0": 0.02}, quantities=("gamma0",))
    got = {r["choice"]: r for r in rows}
    base, var, other = got["base"], got["var"], got["other"]
    assert base["bias"] == pytest.approx(0.02) and base["bias_rel"] == pytest.approx(0.04)
    assert base["bias_se"] == pytest.approx(0.01) and base["pull"] == pytest.approx(2.0)
    assert base["stat_err"] == pytest.approx(0.005) and base["bias_over_stat"] == pytest.approx(4.0)
    assert base["bias_over_campaign_err"] == pytest.approx(2.0)
    assert base["unbiased"] is True and math.isnan(base["diff_pull"])
    assert var["bias"] == pytest.approx(0.02) and var["bias_se"] == pytest.approx(0.03)
    assert var["diff_vs_baseline"] == pytest.approx(0.0) and var["diff_se"] == pytest.approx(0.02)
    # half the range over base and var, per seed: 0.01 and 0.01
    assert base["half_spread"] == pytest.approx(0.01) and var["half_spread"] == pytest.approx(0.01)
    assert base["judge_variant"] and var["judge_variant"] and not other["judge_variant"]
    assert other["n_seeds"] == 1 and other["n_failed"] == 1 and math.isnan(other["bias_se"])
    assert other["unbiased"] is False
    summary = analysis_bias.summarise(rows, baseline="base")
    # |bias| 0.02 +- 0.01 against a half spread of 0.01: within 2 errors, comparable
    assert summary["judge_half_spread_vs_baseline_bias"]["gamma0"]["by_truth"]["t"]["verdict"] == "comparable"
    assert summary["choices"]["base"]["gamma0"]["n_truths_unbiased"] == 1
    assert summary["unbiased_in_every_truth"]["gamma0"] == ["base", "var"]


def test_a_half_spread_far_above_the_bias_overstates_it(analysis_bias):
    records = [_rec(1, "base", 0.500), _rec(2, "base", 0.502), _rec(1, "var", 0.60), _rec(2, "var", 0.62)]
    rows = analysis_bias.measure_bias(records, [_Truth()], baseline="base", judge_choices=["var"],
                                      quantities=("gamma0",))
    summary = analysis_bias.summarise(rows, baseline="base")
    assert summary["judge_half_spread_vs_baseline_bias"]["gamma0"]["by_truth"]["t"]["verdict"] == "overstates"
