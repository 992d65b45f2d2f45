"""model.profile_fit: one profile file to one fit record, by the command line and by the workflow alike."""

import json
import math
import runpy
import sys
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from drumflow_base.cli import run_cli
from drumflow_base.profile_table import ProfileFormatError
from model import fit_profile_file, flowing_layer_thickness, select_fit_rows, velocity_profile
from model.cli import main
from model.errors import ParameterError
from model.profile_fit import RECORD_KEYS

REPO = Path(__file__).resolve().parents[2]
GAMMA0, LAM, H, OMEGA = 0.5, 2.0, 20.0, 0.02


def _write_case(folder, *, noise=None, seed=3):
    """A profile CSV of Eq. 11 with R from Eq. 17, and its sidecar, as postproc writes them."""
    z = np.arange(-H + 0.25, 0.5, 0.5)  # one row above the surface
    R = flowing_layer_thickness(H=H, omega=OMEGA, gamma0=GAMMA0)
    v = velocity_profile(np.minimum(z, 0.0), gamma0=GAMMA0, lam=LAM, R=R)
    err = 0.02 * v + 1e-4
    if noise:
        v = v + noise * err * np.random.default_rng(seed).standard_normal(z.size)
    folder.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame({"z": z, "velocity": v, "velocity_err": err, "volume_fraction": 0.6 + 0 * z,
                          "volume_fraction_err": 0.01 + 0 * z, "temperature": 1e-3 + 0 * z, "n_samples": 100,
                          "velocity_rel": v, "velocity_rel_err": err})
    table.to_csv(folder / "profiles.csv", index=False)
    sidecar = {"drum_radius": H, "omega": OMEGA, "theta_deg": 35.0, "theta_err_deg": 0.2, "bed_omega": OMEGA,
               "noise_floor": 1e-4}
    (folder / "profiles.json").write_text(json.dumps(sidecar))
    return folder / "profiles.csv", R


def test_the_record_recovers_the_profile_parameters(tmp_path):
    csv, R = _write_case(tmp_path / "a")
    record = fit_profile_file(csv, wall_margin=1.0)
    assert tuple(record) == RECORD_KEYS
    assert record["status"] == "fitted", record["reason"]
    assert_allclose([record["fit"][k] for k in ("gamma0", "lam", "R")], [GAMMA0, LAM, R], rtol=1e-3)
    assert_allclose(record["comparison"]["R_eq17"], R, rtol=1e-3)
    assert record["omega_source"] == "sidecar" and record["rows"]["above_surface"] == 1
    assert record["z_range"][0] >= -H + 1.0


def test_python_dash_m_model_fit_and_the_workflow_write_the_same_record(tmp_path, capsys):
    """The workflow's fit_profile glue and the command line, on one profile: the same JSON."""
    csv, _ = _write_case(tmp_path / "case", noise=1.0)
    by_cli = tmp_path / "cli.json"
    status = run_cli(main, ["fit", str(csv), "--omega", "0.02", "--wall-margin", "1.5", "--form", "asymptotic",
                            "-o", str(by_cli)])
    capsys.readouterr()
    assert status == 0
    by_rule = tmp_path / "rule.json"
    snakemake = types.SimpleNamespace(
        input=types.SimpleNamespace(profiles=str(csv)), output=types.SimpleNamespace(fit=str(by_rule)),
        params=types.SimpleNamespace(omega=0.02, form="asymptotic", wall_margin=1.5),
        log=[str(tmp_path / "rule.log")], wildcards=types.SimpleNamespace(case="case"))
    stderr = sys.stderr
    try:
        runpy.run_path(str(REPO / "workflow" / "scripts" / "fit_profile.py"), init_globals={"snakemake": snakemake})
    finally:
        sys.stderr.close()
        sys.stderr = stderr
    assert json.loads(by_rule.read_text()) == json.loads(by_cli.read_text())


def test_a_profile_lost_in_its_noise_says_so_and_what_to_do(tmp_path):
    """Errors as large as the velocity at every depth: no row resolves it, and the reason says why."""
    csv, _ = _write_case(tmp_path / "noisy")
    table = pd.read_csv(csv)
    table["velocity_rel_err"] = table["velocity_rel"].abs() + 1e-3
    table.to_csv(csv, index=False)
    record = fit_profile_file(csv, wall_margin=1.0)
    assert record["status"] == "failed" and record["fit"] is None
    assert "does not resolve its velocity" in record["reason"] and "longer" in record["reason"]
    assert str(csv) in record["reason"]


def test_rows_are_selected_in_the_documented_order():
    z = np.array([0.75, 0.25, -0.25, -0.75, -1.25, -1.75, -2.25, -2.75, -3.25])
    v = np.array([1.0, 0.9, 0.8, 0.4, 0.1, 2e-3, 1e-5, 3e-3, 5e-3])  # the wall rows rise again
    rows = select_fit_rows(z, v, np.full(z.size, 1e-4), wall_margin=1.0, noise_floor=1e-3)
    # by hand: z > 0 out (2 rows); z < -3.25 + 1.0 out (2 rows); then from the peak down the first
    # v <= 3 max(1e-4, 1e-3) is 2e-3 at z = -1.75, which and all below it go (2 rows); 3 remain
    assert rows.mask.tolist() == [False, False, True, True, True, False, False, False, False]
    assert rows.counts() == {"total": 9, "above_surface": 2, "in_wall_margin": 2, "below_noise_floor": 2, "fitted": 3}


@pytest.mark.parametrize(("kwargs", "pattern"), [
    ({"wall_margin": -1.0}, r"wall_margin=-1\.0 must be a finite depth >= 0"),
    ({"noise_floor": math.nan}, r"noise_floor=nan must be a finite velocity >= 0"),
    ({"noise_floor": -1e-3}, r"noise_floor=-0\.001 must be"),
    ({"omega": 0.0}, r"omega=0\.0 must be a finite number > 0"),
    ({"form": "exact"}, r"form='exact'"),
    ({"frame": "drum"}, r"frame='drum'"),
])
def test_bad_arguments_are_named(tmp_path, kwargs, pattern):
    csv, _ = _write_case(tmp_path / "a")
    with pytest.raises(ParameterError, match=pattern):
        fit_profile_file(csv, **kwargs)


def test_a_zero_error_bar_below_the_surface_is_refused_with_its_line(tmp_path):
    csv, _ = _write_case(tmp_path / "a")
    table = pd.read_csv(csv)
    table.loc[4, "velocity_rel_err"] = 0.0
    table.to_csv(csv, index=False)
    with pytest.raises(ProfileFormatError, match=r"'velocity_rel_err' has 0\.0 on line 6"):
        fit_profile_file(csv)


PAPER_CHECK = REPO / "benchmarks" / "results" / "paper_check"


def _committed_parameters(record: dict) -> dict:
    """(value, error) of gamma0, lam and R in a committed fit record: under ``fit`` (both layouts) or at its top."""
    fit = record.get("fit") or record
    return {name: (fit.get(name), fit.get(f"{name}_err")) for name in ("gamma0", "lam", "R")}


def test_the_committed_paper_scale_profile_fits_as_it_did():
    """Regression on real DEM output: the paper-scale check's profile (H = 75 d, 21931 grains, Omega = 0.004).

    The committed fit.json was written by the fit path of its day (its old
    layout); fitting the committed profiles.csv and sidecar again with its
    wall margin and form must give gamma0, lam and R within the errors it
    recorded.
    """
    committed = json.loads((PAPER_CHECK / "fit.json").read_text())
    fit_block = committed.get("fit") or {}
    form = committed.get("form", fit_block.get("form", "asymptotic"))
    record = fit_profile_file(PAPER_CHECK / "profiles.csv", wall_margin=committed["wall_margin"], form=form,
                              frame=committed.get("frame", "bed"))
    assert record["status"] == committed["status"] == "fitted"
    assert record["noise_floor_source"] == "sidecar"
    assert record["noise_floor"] == pytest.approx(committed["noise_floor"], rel=1e-12)
    for name, (value, error) in _committed_parameters(committed).items():
        assert value is not None and error is not None and error > 0, f"{name}: not in the committed fit.json"
        got = record["fit"][name]
        assert abs(got - value) <= error, f"{name} = {got:.6g}, committed {value:.6g} +- {error:.2g}"
