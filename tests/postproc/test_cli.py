"""``python -m postproc``: outputs, flags, and the bad-input contract (one line, exit 2, nothing written)."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from postproc.cli import cli
from postproc.profiles import PROFILE_COLUMNS
from postproc.synthetic import SyntheticDrum

SEED = 31337


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A smaller synthetic drum (H = 10 d), 80 frames of text dumps."""
    root = tmp_path_factory.mktemp("small_run")
    drum = SyntheticDrum(drum_radius=10.0, layer_thickness=2.5, nu_step_depth=2.5, creep_lambda=1.6)
    drum.write_dumps(root, 80, seed=SEED, kind="text", transient_frames=2.0)
    return root


def test_profiles_with_scene_writes_csv_and_sidecar(synthetic_run, tmp_path, capsys):
    root = synthetic_run["binary"]
    out = tmp_path / "out" / "profiles.csv"
    assert cli(["profiles", str(root / "dumps"), "-o", str(out), "--scene", str(root / "scene.json")]) == 0
    assert "theta =" in capsys.readouterr().out
    table = pd.read_csv(out)
    assert tuple(table.columns[: len(PROFILE_COLUMNS)]) == PROFILE_COLUMNS
    side = json.loads(out.with_suffix(".json").read_text())
    for key in ("theta_deg", "theta_err_deg", "frames_total", "frames_used", "t_start_s", "strip_half_width",
                "kernel", "kernel_width", "bed_omega", "noise_floor", "omega", "drum_radius"):
        assert key in side, key
    assert side["kernel"] == "heaviside" and side["strip_half_width"] == 3.0
    assert_allclose(side["drum_radius"], 16.0)
    assert_allclose(side["omega"], 0.02 * 1.003)
    # t_start_s is the time step of the first averaged frame times the DEM time step.
    steps = side["time_series"]["step"]
    assert_allclose(side["t_start_s"], steps[side["window"]["start_frame"]] * 2e-5)
    assert len(side["time_series"]["kinetic_energy"]) == side["frames_total"] == 60


def test_profiles_from_flags_match_the_scene(small_run, tmp_path):
    """Dumps made elsewhere: the geometry from flags in SI gives the scene's profiles."""
    a = tmp_path / "scene.csv"
    b = tmp_path / "flags.csv"
    dumps = sorted((small_run / "dumps").glob("*.lammpsdump"))
    common = ["--reader", "pandas", "-q"]
    assert cli(["profiles", str(small_run / "dumps"), "-o", str(a), "--scene", str(small_run), *common]) == 0
    flags = ["--diameter", "0.003", "--center", "0,0", "--axis", "z", "--thickness", "0.009",
             "--gravity", "0,-1,0", "--drum-radius", "0.03", "--timestep", "2e-5"]
    assert cli(["profiles", *map(str, dumps), "-o", str(b), *flags, *common]) == 0
    ta, tb = pd.read_csv(a), pd.read_csv(b)
    assert_allclose(tb.to_numpy(dtype=float)[:, :9], ta.to_numpy(dtype=float)[:, :9], rtol=1e-9, atol=1e-12)
    side = json.loads(b.with_suffix(".json").read_text())
    assert side["omega"] is None  # not given
    assert "velocity_rel_nominal" not in tb.columns


def test_grain_diameter_defaults_to_the_dumps_radii(small_run, tmp_path):
    out = tmp_path / "p.csv"
    assert cli(["profiles", str(small_run / "dumps"), "-o", str(out), "--reader", "pandas", "-q"]) == 0
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["grain_diameter_si"] == pytest.approx(0.003)
    assert "from the dump's radii" in side["geometry_source"]
    assert side["t_start_s"] is None  # no time step given


def test_gaussian_kernel_and_options(small_run, tmp_path):
    out = tmp_path / "g.csv"
    args = ["profiles", str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run), "--kernel", "gaussian",
            "--kernel-width", "0.4", "--spacing", "0.25", "--strip-half-width", "2", "--start-frame", "10",
            "--blocks", "5", "--surface-reference", "mean", "-q"]
    assert cli(args) == 0
    side = json.loads(out.with_suffix(".json").read_text())
    assert (side["kernel"], side["kernel_width"], side["bin_spacing"]) == ("gaussian", 0.4, 0.25)
    assert side["window"]["method"] == "given" and side["window"]["n_blocks"] == 5
    assert_allclose(np.diff(pd.read_csv(out)["z"]), 0.25)


def _expect_error(capsys, args, message, out):
    status = cli(args)
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert message in err, err
    assert not out.exists() and not out.with_suffix(".json").exists()
    assert not any(out.parent.glob(".*part")) if out.parent.exists() else True
    return err


def _copy_dumps(run, tmp_path):
    target = tmp_path / "dumps"
    shutil.copytree(run / "dumps", target)
    return sorted(target.glob("*.lammpsdump"))


def test_truncated_dump(small_run, tmp_path, capsys):
    files = _copy_dumps(small_run, tmp_path)
    data = files[7].read_bytes()
    files[7].write_bytes(data[: len(data) // 2])
    out = tmp_path / "out" / "p.csv"
    err = _expect_error(capsys, ["profiles", str(tmp_path / "dumps"), "-o", str(out), "--scene", str(small_run)], "truncated", out)
    assert files[7].name in err and "frame 0 (step" in err


def test_corrupt_dump_via_mdanalysis(small_run, tmp_path, capsys):
    files = _copy_dumps(small_run, tmp_path)
    lines = files[3].read_text().splitlines(keepends=True)
    fields = lines[40].split()
    fields[2] = "1.2.3"  # the x coordinate
    lines[40] = " ".join(fields) + "\n"
    files[3].write_text("".join(lines))
    out = tmp_path / "p.csv"
    err = _expect_error(capsys, ["profiles", str(tmp_path / "dumps"), "-o", str(out), "--scene", str(small_run)], "frame 0 (step", out)
    assert files[3].name in err


def test_changing_atom_count(small_run, tmp_path, capsys):
    files = _copy_dumps(small_run, tmp_path)
    text = files[5].read_text().splitlines(keepends=True)
    n = int(text[3])
    text[3] = f"{n - 1}\n"
    files[5].write_text("".join(text[:-1]))
    out = tmp_path / "p.csv"
    _expect_error(capsys, ["profiles", str(tmp_path / "dumps"), "-o", str(out), "--scene", str(small_run)], "atom count changed", out)


def test_dump_without_velocities(tmp_path, capsys):
    drum = SyntheticDrum(drum_radius=8.0)
    from postproc.dumps import write_text_dump

    plane = drum.sample_frame(np.random.default_rng(SEED))
    pos, vel, rad = drum.to_lab(plane)
    lo, hi = drum.box_si()
    path = tmp_path / "novel.lammpsdump"
    write_text_dump(path, 10, np.arange(1, len(rad) + 1), pos, vel, rad, lo, hi, columns=("id", "type", "x", "y", "z", "radius"))
    out = tmp_path / "p.csv"
    err = _expect_error(capsys, ["profiles", str(path), "-o", str(out)], "no velocities", out)
    assert "novel.lammpsdump frame 0 (step 10)" in err


def test_empty_strip_and_no_surface(small_run, tmp_path, capsys):
    out = tmp_path / "p.csv"
    _expect_error(capsys, ["profiles", str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run),
                           "--strip-half-width", "1e-6"], "holds no grains", out)
    # A drum whose centre is empty: no surface to find.
    drum = SyntheticDrum(drum_radius=10.0)
    plane = drum.sample_frame(np.random.default_rng(SEED))
    keep = np.abs(plane["X"]) > 7.0
    from postproc.dumps import write_text_dump

    pos, vel, rad = drum.to_lab({k: v[keep] for k, v in plane.items()})
    lo, hi = drum.box_si()
    path = tmp_path / "hollow.lammpsdump"
    write_text_dump(path, 20, np.arange(1, keep.sum() + 1), pos, vel, rad, lo, hi)
    err = _expect_error(capsys, ["profiles", str(path), "-o", str(out), "--drum-radius", "0.03"], "no free surface found", out)
    assert "hollow.lammpsdump frame 0 (step 20)" in err


def test_geometry_conflicts_and_bad_scene(small_run, tmp_path, capsys):
    out = tmp_path / "p.csv"
    _expect_error(capsys, ["profiles", str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run), "--axis", "x"],
                  "either by --scene or by flags", out)
    _expect_error(capsys, ["profiles", str(small_run / "dumps"), "-o", str(out), "--scene", str(tmp_path / "none.json")],
                  "none.json: not found; render the case first", out)
    _expect_error(capsys, ["profiles", str(small_run / "dumps"), "-o", str(out), "--gravity", "0,0,-1"],
                  "along the drum axis", out)
    _expect_error(capsys, ["profiles", str(small_run / "dumps"), "-o", str(tmp_path / "p.json")], "give the CSV path",
                  tmp_path / "p.json.csv")


def test_bad_flag_values_exit_2(small_run, tmp_path, capsys):
    out = tmp_path / "p.csv"
    with pytest.raises(SystemExit) as info:
        cli(["profiles", str(small_run / "dumps"), "-o", str(out), "--kernel-width", "-1"])
    assert info.value.code == 2
    assert "must be > 0" in capsys.readouterr().err
    assert not out.exists()


def test_too_few_frames(small_run, tmp_path, capsys):
    out = tmp_path / "p.csv"
    files = sorted((small_run / "dumps").glob("*.lammpsdump"))[:5]
    _expect_error(capsys, ["profiles", *map(str, files), "-o", str(out), "--scene", str(small_run)], "only 5 frames", out)


def test_snapshot_png(small_run, tmp_path):
    out = tmp_path / "snap.png"
    assert cli(["snapshot", str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run), "--frame", "20"]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_module_entry_point(small_run, tmp_path):
    out = tmp_path / "p.csv"
    done = subprocess.run([sys.executable, "-m", "postproc", "profiles", str(small_run / "dumps"), "-o", str(out),
                           "--scene", str(small_run), "--strip-half-width", "-3"], capture_output=True, text=True)
    assert done.returncode == 2 and not out.exists()
    done = subprocess.run([sys.executable, "-m", "postproc", "profiles", str(tmp_path / "missing"), "-o", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip().startswith("error: ") and "no such dump file" in done.stderr
    assert "Traceback" not in done.stderr


def _pages(size: int) -> int:
    return -(-size // 4096)


@pytest.mark.parametrize("command", ["profiles", "snapshot"])
def test_an_unwritable_output_is_one_line_and_nothing_written(small_run, tmp_path, capsys, command):
    # The tests run as root, whom chmod does not stop: a path under a regular file, or in /proc, does.
    (tmp_path / "a-file").write_text("x")
    name = "p.csv" if command == "profiles" else "s.png"
    for out in (tmp_path / "a-file" / name, tmp_path / "a-file" / "sub" / name, Path("/proc/drumflow-no-such") / name):
        assert cli([command, str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run)]) == 2
        err = capsys.readouterr().err
        named = {out, out.with_suffix(".json")}  # profiles writes the sidecar first
        assert err.split(": cannot write (")[0] in {f"error: {path}" for path in named} and err.count("\n") == 1, err
        assert sorted(p.name for p in tmp_path.rglob("*")) == ["a-file"]


def test_an_unwritable_output_is_one_line_from_the_module_too(small_run, tmp_path):
    out = Path("/proc/drumflow-no-such/p.csv")  # passes the early check: fails only when written
    done = subprocess.run([sys.executable, "-m", "postproc", "profiles", str(small_run / "dumps"), "-o", str(out),
                           "--scene", str(small_run), "-q"], capture_output=True, text=True, check=False)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "cannot write" in done.stderr, done.stderr


def test_profiles_on_a_full_disk_are_one_line_and_leave_no_partial_file(small_run, tmp_path, capsys, small_tmpfs):
    args = [str(small_run / "dumps"), "--scene", str(small_run), "-q"]
    assert cli(["profiles", *args, "-o", str(tmp_path / "p.csv")]) == 0
    sidecar_pages = _pages((tmp_path / "p.json").stat().st_size)
    disk = small_tmpfs(64 * 1024)
    # Room for nothing, then room for the sidecar but not the CSV (written second, so the sidecar goes again).
    for free_pages in (0, sidecar_pages):
        for old in disk.iterdir():
            old.unlink()
        (disk / "filler").write_bytes(b"\0" * 4096 * (16 - free_pages))
        out = disk / "p.csv"
        assert cli(["profiles", *args, "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert err in (f"error: {out}: cannot write (No space left on device)\n",
                       f"error: {out.with_suffix('.json')}: cannot write (No space left on device)\n"), err
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]


def test_a_snapshot_on_a_full_disk_is_one_line_and_leaves_no_partial_file(small_run, capsys, small_tmpfs):
    disk = small_tmpfs(64 * 1024)  # the picture is some 230 kB
    out = disk / "pictures" / "s.png"
    assert cli(["snapshot", str(small_run / "dumps"), "-o", str(out), "--scene", str(small_run)]) == 2
    assert capsys.readouterr().err == f"error: {out}: cannot write (No space left on device)\n"
    assert list(disk.iterdir()) == []
