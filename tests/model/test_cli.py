"""``python -m model fit`` and ``paper-figure``: FIT.json layout, one-line errors, nothing written on failure."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drumflow_base.cli import run_cli
from model import velocity_profile
from drumflow_base.profile_table import PROFILE_COLUMNS
from model.cli import main
from model.profile_fit import RECORD_KEYS
from model.synthetic import depth_grid, synthetic_profile

GAMMA0, LAM, R, OMEGA, H = 0.55, 2.2, 4.0, 0.002, 30.0


def _write_profiles(path, *, rows=None, sidecar=True, columns=PROFILE_COLUMNS, seed=1):
    """A postproc-like profile CSV: lab velocity with a rigid rotation, and velocity_rel with it removed."""
    z = depth_grid(gamma0=GAMMA0, lam=LAM, R=R)
    rng = np.random.default_rng(seed)
    v_rel, v_rel_err = synthetic_profile(z, gamma0=GAMMA0, lam=LAM, R=R, rng=rng)
    v_lab = v_rel + OMEGA * z  # bed turning rigidly about the drum centre on the free surface
    table = {
        "z": z,
        "velocity": v_lab,
        "velocity_err": v_rel_err,
        "volume_fraction": np.full_like(z, 0.6),
        "volume_fraction_err": np.full_like(z, 0.01),
        "temperature": np.full_like(z, 0.01),
        "n_samples": np.full_like(z, 400.0),
        "velocity_rel": v_rel,
        "velocity_rel_err": v_rel_err,
        "extra_column": np.zeros_like(z),
    }
    names = [*columns, "extra_column"]
    lines = [",".join(names)]
    for i in range(z.size):
        lines.append(",".join(repr(float(table[c][i])) for c in names))
    if rows is not None:
        lines = lines[: rows + 1]
    path.write_text("\n".join(lines) + "\n")
    if sidecar:
        side = {"theta_deg": 28.1, "theta_err_deg": 0.2, "bed_omega": OMEGA * 0.98, "omega": OMEGA, "drum_radius": H}
        path.with_suffix(".json").write_text(json.dumps(side))
    return path


def _run(argv, capsys):
    status = run_cli(main, argv)
    out = capsys.readouterr()
    return status, out.out, out.err


def test_fit_writes_the_documented_layout(tmp_path, capsys):
    csv = _write_profiles(tmp_path / "profiles.csv")
    out = tmp_path / "fit.json"
    status, stdout, stderr = _run(["fit", str(csv), "-o", str(out)], capsys)
    assert status == 0, stderr
    assert stderr == "" and "gamma0=" in stdout
    record = json.loads(out.read_text())
    assert tuple(record) == RECORD_KEYS
    fit = record["fit"]
    for key in ("gamma0", "gamma0_err", "lam", "lam_err", "R", "R_err", "chi2_red", "converged", "form", "regimes"):
        assert key in fit
    assert record["frame"] == "bed" and record["form"] == "asymptotic" and record["equation"] == "Eq. 11"
    assert record["omega"] == OMEGA and record["omega_source"] == "sidecar" and record["H"] == H
    assert record["status"] == "fitted" and fit["converged"] is True
    assert record["wall_margin"] == 1.5 and record["rows"]["in_wall_margin"] == 3
    for name, truth in (("gamma0", GAMMA0), ("lam", LAM), ("R", R)):
        assert abs(fit[name] - truth) <= 4 * fit[f"{name}_err"]
    exp, lin = fit["regimes"]["exponential"], fit["regimes"]["linear"]
    assert set(exp) >= {"decay_length", "decay_length_err", "r2", "z_min", "z_max", "decades"}
    assert set(lin) >= {"slope", "slope_err", "r2", "z_min", "z_max"}
    assert fit["regimes"]["exponential_reason"] is None and fit["regimes"]["linear_reason"] is None
    comparison = record["comparison"]
    assert_allclose(comparison["decay_length_model"], fit["lam"] / 2, rtol=1e-12)
    assert_allclose(comparison["R_eq17"], H * math.sqrt(4 * OMEGA / (3 * fit["gamma0"])), rtol=1e-12)
    assert record["theta_deg"] == 28.1


def test_flags_override_the_sidecar_and_lab_frame_fits_eq16(tmp_path, capsys):
    z = depth_grid(gamma0=GAMMA0, lam=LAM, R=R)
    rng = np.random.default_rng(4)
    v, v_err = synthetic_profile(z, gamma0=GAMMA0, lam=LAM, R=R, omega=0.004, H=40.0, rng=rng)
    csv = _write_profiles(tmp_path / "p.csv")  # sidecar says omega=0.002, H=30
    text = csv.read_text().splitlines()
    header = text[0].split(",")
    i_v, i_e = header.index("velocity"), header.index("velocity_err")
    body = []
    for k, line in enumerate(text[1:]):
        cells = line.split(",")
        cells[i_v], cells[i_e] = repr(float(v[k])), repr(float(v_err[k]))
        body.append(",".join(cells))
    csv.write_text("\n".join([text[0], *body]) + "\n")
    out = tmp_path / "fit.json"
    status, _, stderr = _run(["fit", str(csv), "--frame", "lab", "--omega", "0.004", "--H", "40", "-o", str(out)], capsys)
    assert status == 0, stderr
    record = json.loads(out.read_text())
    assert record["equation"] == "Eq. 16" and record["omega_source"] == "given" and record["H"] == 40.0
    assert abs(record["fit"]["gamma0"] - GAMMA0) <= 4 * record["fit"]["gamma0_err"]


def test_full_form_flag(tmp_path, capsys):
    csv = _write_profiles(tmp_path / "p.csv", sidecar=False)
    out = tmp_path / "fit.json"
    status, _, stderr = _run(["fit", str(csv), "--form", "full", "-o", str(out)], capsys)
    assert status == 0, stderr
    record = json.loads(out.read_text())
    assert record["form"] == "full" and record["equation"] == "Eq. 11 (full form)"
    assert record["omega"] is None and record["comparison"]["R_eq17"] is None


def test_degenerate_profile_is_written_with_reasons(tmp_path, capsys):
    z = np.arange(-20.0, 0.0, 0.5) + 0.25
    rng = np.random.default_rng(2)
    noise = 1e-4 * rng.standard_normal(z.size)
    lines = ["z,velocity,velocity_err,velocity_rel,velocity_rel_err"]
    lines += [f"{a!r},{b!r},1e-4,{b!r},1e-4" for a, b in zip(z.tolist(), noise.tolist(), strict=True)]
    csv = tmp_path / "noise.csv"
    csv.write_text("\n".join(lines) + "\n")
    out = tmp_path / "fit.json"
    status, stdout, _ = _run(["fit", str(csv), "-o", str(out)], capsys)
    assert status == 0
    record = json.loads(out.read_text())
    fit = record["fit"]
    assert fit["gamma0"] is None and fit["converged"] is False and fit["degenerate"] is True
    assert fit["regimes"]["exponential"] is None and fit["regimes"]["exponential_reason"].startswith("no exponential regime")
    assert fit["regimes"]["linear"] is None and fit["regimes"]["linear_reason"].startswith("no flowing layer")
    assert record["status"] == "degenerate"
    assert "degenerate" in stdout


def _break(path, column, line, value):
    rows = path.read_text().splitlines()
    header = rows[0].split(",")
    cells = rows[line - 1].split(",")
    cells[header.index(column)] = value
    rows[line - 1] = ",".join(cells)
    path.write_text("\n".join(rows) + "\n")


def _lift_above_surface(path, keep):
    """Move all but `keep` rows of a profile above the free surface (z > 0)."""
    rows = path.read_text().splitlines()
    header = rows[0].split(",")
    for line in range(keep + 1, len(rows)):
        cells = rows[line].split(",")
        cells[header.index("z")] = "0.5"
        rows[line] = ",".join(cells)
    path.write_text("\n".join(rows) + "\n")


def test_rows_above_the_surface_are_left_out(tmp_path, capsys):
    csv = _write_profiles(tmp_path / "p.csv")
    full = tmp_path / "full.json"
    assert _run(["fit", str(csv), "-o", str(full)], capsys)[0] == 0
    rows = csv.read_text().splitlines()
    header = rows[0].split(",")
    above = []
    for k in range(3):  # saltating grains: zero velocity error is allowed up there
        cells = ["0"] * len(header)
        cells[header.index("z")] = repr(0.5 * (k + 1))
        above.append(",".join(cells))
    csv.write_text("\n".join([rows[0], *above, *rows[1:]]) + "\n")
    lifted = tmp_path / "lifted.json"
    assert _run(["fit", str(csv), "-o", str(lifted)], capsys)[0] == 0
    a, b = json.loads(full.read_text()), json.loads(lifted.read_text())
    assert b["rows"]["above_surface"] == 3 and a["rows"]["above_surface"] == 0
    assert b["fit"]["gamma0"] == a["fit"]["gamma0"] and b["fit"]["R"] == a["fit"]["R"]


@pytest.mark.parametrize(
    ("damage", "pattern"),
    [
        (lambda p: _write_profiles(p, columns=[c for c in PROFILE_COLUMNS if c != "velocity_rel_err"]), r"missing column 'velocity_rel_err'"),
        (lambda p: _break(p, "velocity_rel", 5, "abc"), r"column 'velocity_rel' has a non-numeric value 'abc' on line 5"),
        (lambda p: _break(p, "velocity_rel", 7, "nan"), r"column 'velocity_rel' has 'nan' on line 7"),
        (lambda p: _break(p, "z", 3, ""), r"column 'z' has a non-numeric value '\(empty\)' on line 3"),
        (lambda p: _break(p, "velocity_rel_err", 4, "0"), r"column 'velocity_rel_err' has 0\.0 on line 4"),
        (lambda p: _write_profiles(p, rows=0), r"a header and no data rows"),
        (lambda p: p.write_text(""), r"empty file"),
        (lambda p: p.with_suffix(".json").write_text("{not json"), r"p\.json: not readable as JSON"),
        (lambda p: p.with_suffix(".json").write_text('{"omega": "fast"}'), r"key 'omega' must be a finite number"),
    ],
)
def test_malformed_input_is_one_line_and_writes_nothing(tmp_path, capsys, damage, pattern):
    csv = _write_profiles(tmp_path / "p.csv")
    damage(csv)
    out = tmp_path / "fit.json"
    status, stdout, stderr = _run(["fit", str(csv), "-o", str(out)], capsys)
    assert status == 2
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "p." in lines[0]
    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists()
    assert list(tmp_path.glob(".fit.json*")) == []


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["fit", "{csv}", "-o", "{out}", "--bogus"], r"unrecognized arguments: --bogus"),
        (["fit", "{csv}"], r"the following arguments are required: -o"),
        (["fit", "{csv}", "--omega", "fast", "-o", "{out}"], r"argument --omega: 'fast': allowed: a finite number > 0"),
        (["fit", "{csv}", "--frame", "drum", "-o", "{out}"], r"argument --frame: invalid choice: 'drum'"),
        (["fit", "{csv}", "--omega", "-0.1", "--frame", "lab", "-o", "{out}"], r"argument --omega: '-0.1': allowed"),
        (["fit", "{csv}", "--noise-floor", "nan", "-o", "{out}"], r"argument --noise-floor: 'nan': allowed: a finite velocity >= 0"),
        (["fit", "{csv}", "--noise-floor", "inf", "-o", "{out}"], r"argument --noise-floor: 'inf': allowed"),
        (["fit", "{csv}", "--noise-floor=-1e-4", "-o", "{out}"], r"argument --noise-floor: '-1e-4': allowed"),
        (["fit", "{csv}", "--wall-margin", "-1", "-o", "{out}"], r"argument --wall-margin: '-1': allowed: a finite depth >= 0"),
        (["fit", "{missing}", "-o", "{out}"], r"missing\.csv: no such file"),
        (["paper-figure", "-o", "{out}", "--omega", "0.9"], r"omega=0\.9 is too large"),
        (["frobnicate"], r"invalid choice: 'frobnicate'"),
    ],
)
def test_bad_command_lines(tmp_path, capsys, argv, pattern):
    csv = _write_profiles(tmp_path / "p.csv")
    out = tmp_path / "out.json"
    argv = [a.format(csv=csv, out=out, missing=tmp_path / "missing.csv") for a in argv]
    status, stdout, stderr = _run(argv, capsys)
    assert status == 2 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1
    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists()


def test_lab_frame_without_drum_parameters(tmp_path, capsys):
    csv = _write_profiles(tmp_path / "p.csv", sidecar=False)
    status, _, stderr = _run(["fit", str(csv), "--frame", "lab", "-o", str(tmp_path / "f.json")], capsys)
    assert status == 2 and "the lab frame (Eq. 16) needs omega and H" in stderr


def test_paper_figure(tmp_path, capsys):
    out = tmp_path / "fig2.png"
    status, stdout, stderr = _run(["paper-figure", "-o", str(out), "--omega", "0.001", "0.002"], capsys)
    assert status == 0, stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = [line.split() for line in stdout.splitlines() if line.strip() and line.split()[0][0].isdigit()]
    assert len(rows) == 2
    omega, R_used, theta, _ = (float(x) for x in rows[1])
    # Eq. 17 and Eq. 14 with the published values, by hand
    assert_allclose(R_used, 75 * math.sqrt(4 * 0.002 / (3 * 0.63)), rtol=1e-4)
    assert_allclose(theta, math.radians(27.5) + 32.6 * 0.002, rtol=1e-5)
    assert omega == 0.002


def test_python_dash_m_model(tmp_path):
    csv = _write_profiles(tmp_path / "p.csv")
    out = tmp_path / "fit.json"
    ok = subprocess.run([sys.executable, "-m", "model", "fit", str(csv), "-o", str(out)], capture_output=True, text=True, check=False)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run([sys.executable, "-m", "model", "fit", str(csv), "--nope"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert json.loads(out.read_text())["fit"]["converged"] is True
    assert velocity_profile(0.0, gamma0=1.0, lam=1.0, R=1.0) == 1.5  # the package imports without side effects


def test_noise_floor_stops_the_fit_where_the_creep_reaches_it(tmp_path, capsys):
    # A profile whose deep rows rise again above the floor (grains slipping at
    # the drum wall): the fit must stop at the first row that reaches the floor.
    csv = _write_profiles(tmp_path / "p.csv", sidecar=False)
    rows = csv.read_text().splitlines()
    header = rows[0].split(",")
    zs = [float(r.split(",")[header.index("z")]) for r in rows[1:]]
    deep = [f"{z!r},-0.3,1e-4,0.6,0.01,0.01,400,{5e-3!r},1e-4,0" for z in (min(zs) - 3.0, min(zs) - 2.0, min(zs) - 1.0)]
    floor_row = f"{min(zs) - 0.5!r},-0.3,1e-4,0.6,0.01,0.01,400,1e-5,1e-4,0"
    csv.write_text("\n".join([rows[0], *deep, floor_row, *rows[1:]]) + "\n")
    sidecar = csv.with_suffix(".json")
    sidecar.write_text(json.dumps({"noise_floor": 1e-5}))
    out = tmp_path / "fit.json"
    assert _run(["fit", str(csv), "--wall-margin", "0", "-o", str(out)], capsys)[0] == 0
    record = json.loads(out.read_text())
    assert record["noise_floor"] == 1e-5 and record["noise_floor_source"] == "sidecar"
    assert record["z_range"][0] > min(zs) - 0.5
    assert record["rows"]["below_noise_floor"] >= 4
    off = tmp_path / "off.json"
    assert _run(["fit", str(csv), "--wall-margin", "0", "--noise-floor", "0", "-o", str(off)], capsys)[0] == 0
    assert json.loads(off.read_text())["rows"]["below_noise_floor"] == 0


@pytest.mark.parametrize("damage", [lambda p: _lift_above_surface(p, keep=3), lambda p: _write_profiles(p, rows=4)])
def test_a_profile_too_short_to_fit_writes_a_failed_record_and_exits_1(tmp_path, capsys, damage):
    """It reads, so it is not malformed: the record says why it failed, as the workflow's would."""
    csv = _write_profiles(tmp_path / "p.csv")
    damage(csv)
    out = tmp_path / "fit.json"
    status, stdout, _ = _run(["fit", str(csv), "-o", str(out)], capsys)
    record = json.loads(out.read_text())
    assert status == 1 and "failed" in stdout
    assert record["status"] == "failed" and record["fit"] is None
    assert re.search(r"\d row\(s\) to fit, a fit needs 6", record["reason"]), record["reason"]


@pytest.mark.parametrize("command", ["fit", "paper-figure"])
def test_an_unwritable_output_is_one_line_and_nothing_written(tmp_path, capsys, command):
    # The tests run as root, whom chmod does not stop: a path under a regular file, or in /proc, does.
    inputs = tmp_path / "in"
    inputs.mkdir()
    csv = _write_profiles(inputs / "p.csv")
    (tmp_path / "a-file").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    for out in (tmp_path / "a-file" / "fit.json", tmp_path / "a-file" / "sub" / "fit.json",
                Path("/proc/drumflow-no-such/fit.json")):
        argv = ["fit", str(csv), "-o", str(out)] if command == "fit" else ["paper-figure", "-o", str(out)]
        status, stdout, stderr = _run(argv, capsys)
        assert status == 2 and stdout == ""
        assert stderr.startswith(f"error: {out}: cannot write (") and stderr.count("\n") == 1, stderr
        assert sorted(tmp_path.rglob("*")) == before


def test_fit_on_a_full_disk_is_one_line_and_leaves_no_partial_file(tmp_path, capsys, small_tmpfs):
    csv = _write_profiles(tmp_path / "p.csv")
    disk = small_tmpfs(64 * 1024)
    (disk / "filler").write_bytes(b"\0" * 64 * 1024)
    out = disk / "fits" / "fit.json"
    done = subprocess.run([sys.executable, "-m", "model", "fit", str(csv), "-o", str(out)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"error: {out}: cannot write (No space left on device)\n"
    assert sorted(p.name for p in disk.iterdir()) == ["filler"]
