"""postproc.dumps: the three paths give the same frames, bad dumps fail naming file and frame, and a real
LIGGGHTS run of the smoke drum (marked dem) reads alike by every path and gives profiles."""

import json
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from postproc.dumps import (
    DRUMFLOW_COLUMNS,
    expand_dump_paths,
    read_dumps,
    scan_dump,
    scan_dumps,
    write_binary_dump,
    write_text_dump,
)
from postproc.errors import DumpFormatError
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain
from tests.fuzzing import EXAMPLES, FUZZ, assert_refused, damaged_bytes, retyped_fields, run_in_process

RNG_SEED = 7


def _frame(n=50, seed=RNG_SEED, shift=(-0.05, -0.04, -0.001)):
    rng = np.random.default_rng(seed)
    ids = np.arange(1, n + 1)
    pos = rng.uniform(-0.03, 0.03, (n, 3))
    pos[:, 2] = rng.uniform(0.0015, 0.0055, n)
    vel = rng.normal(0.0, 0.1, (n, 3))
    rad = np.full(n, 0.0015)
    lo = np.array(shift)
    hi = np.array([0.05, 0.04, 0.008])
    return ids, pos, vel, rad, lo, hi


def _write_run(directory, n_frames=3, kind="text", n=50, columns=DRUMFLOW_COLUMNS, shuffle=False, **kw):
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in range(n_frames):
        ids, pos, vel, rad, lo, hi = _frame(n, seed=RNG_SEED + k)
        if shuffle:
            order = np.random.default_rng(k).permutation(n)
            ids, pos, vel, rad = ids[order], pos[order], vel[order], rad[order]
        step = 1000 * (k + 1)
        suffix = ".lammpsdump" if kind == "text" else ".bin"
        path = directory / f"drum.{step}{suffix}"
        writer = write_text_dump if kind == "text" else write_binary_dump
        writer(path, step, ids, pos, vel, rad, lo, hi, columns=columns, **kw)
        paths.append(path)
    return paths


# -- the readers agree ---------------------------------------------------------


@pytest.mark.parametrize("reader", ["mdanalysis", "pandas"])
def test_text_readers_match_binary_on_synthetic_frames(synthetic_run, reader):
    text = list(read_dumps([synthetic_run["text"] / "dumps"], reader=reader))
    binary = list(read_dumps([synthetic_run["binary"] / "dumps"], reader="binary"))
    assert [f.step for f in text] == [f.step for f in binary]
    for a, b in zip(text[:5], binary[:5]):
        assert_array_equal(a.ids, b.ids)
        # Text dumps carry 6 significant digits (a relative rounding of at most
        # 5e-6); MDAnalysis adds float32 rounding and the box shift, undone here.
        assert_allclose(a.positions_si, b.positions_si, rtol=5.1e-6, atol=1e-8)
        assert_allclose(a.velocities_si, b.velocities_si, rtol=5.1e-6, atol=1e-9)
        assert_allclose(a.radii_si, b.radii_si, rtol=1e-6)
        assert a.positions_si.dtype == np.float64


@pytest.mark.parametrize("reader", ["mdanalysis", "pandas", "binary"])
def test_real_liggghts_dumps_read_alike(smoke_dir, reader):
    """Frames written by LIGGGHTS 3.8 itself, as text and in its binary layout."""
    pattern = "*.bin" if reader == "binary" else "*.lammpsdump"
    frames = list(read_dumps(sorted(smoke_dir.glob(pattern)), reader=reader))
    reference = list(read_dumps(sorted(smoke_dir.glob("*.bin")), reader="binary"))
    assert [f.step for f in frames] == [131070, 133640]
    for a, b in zip(frames, reference):
        assert a.n_atoms == 346
        assert_array_equal(a.ids, np.arange(1, 347))
        assert_allclose(a.positions_si, b.positions_si, rtol=0, atol=1e-7)
        assert_allclose(a.velocities_si, b.velocities_si, rtol=1e-5, atol=1e-8)
        assert_allclose(a.radii_si, 0.0015)
    # The grains sit inside the drum of radius 30 mm: no box shift is left over.
    r = np.hypot(frames[0].positions_si[:, 0], frames[0].positions_si[:, 1])
    assert r.max() < 0.030 and r.max() > 0.0284


def test_real_binary_header_is_the_old_layout(smoke_dir):
    (header,) = scan_dump(smoke_dir / "drum.0000131070.bin")
    assert header.kind == "binary"
    assert header.natoms == 346
    assert header.boundary == "ff ff ff"
    assert header.columns == DRUMFLOW_COLUMNS
    assert len(header.chunks) == 1
    assert_allclose(header.box_lo_si, (-0.0315, -0.0315, -0.0015))


@pytest.mark.parametrize("reader", ["mdanalysis", "pandas", "binary"])
def test_atoms_come_back_sorted_by_id(tmp_path, reader):
    kind = "binary" if reader == "binary" else "text"
    paths = _write_run(tmp_path, kind=kind, shuffle=True)
    ids, pos, *_ = _frame(seed=RNG_SEED)
    frame = next(read_dumps(paths, reader=reader))
    assert_array_equal(frame.ids, ids)
    assert_allclose(frame.positions_si, pos, rtol=5.1e-6, atol=1e-8)


def test_multi_frame_file_equals_per_frame_files(tmp_path):
    single = tmp_path / "all.lammpsdump"
    for k in range(3):
        ids, pos, vel, rad, lo, hi = _frame(seed=RNG_SEED + k)
        write_text_dump(single, 1000 * (k + 1), ids, pos, vel, rad, lo, hi, append=k > 0)
    split = _write_run(tmp_path / "split")
    for reader in ("mdanalysis", "pandas"):
        a = list(read_dumps([single], reader=reader))
        b = list(read_dumps(split, reader=reader))
        assert [f.step for f in a] == [1000, 2000, 3000]
        for fa, fb in zip(a, b):
            assert_array_equal(fa.positions_si, fb.positions_si)


def test_files_are_ordered_by_step_not_name(tmp_path):
    paths = _write_run(tmp_path, n_frames=3)
    # Renaming so that the names sort wrongly as strings.
    renamed = []
    for p, name in zip(paths, ["drum.9.lammpsdump", "drum.10.lammpsdump", "drum.100.lammpsdump"]):
        renamed.append(p.rename(tmp_path / name))
    headers = scan_dumps(sorted(renamed))  # lexicographic: 10, 100, 9
    assert [h.step for h in headers] == [1000, 2000, 3000]


@pytest.mark.parametrize("nchunk", [1, 3])
def test_new_binary_layout_and_chunks(tmp_path, nchunk):
    columns = ("id", "x", "y", "z", "vx", "vy", "vz", "diameter", "type")
    old = _write_run(tmp_path / "old", kind="binary", nchunk=nchunk)
    new = _write_run(tmp_path / "new", kind="binary", columns=columns, new_layout=True, nchunk=nchunk)
    (h,) = scan_dump(new[0])
    assert h.columns == columns  # read from the file, not assumed
    for fa, fb in zip(read_dumps(old, reader="binary"), read_dumps(new, reader="binary")):
        assert_array_equal(fa.positions_si, fb.positions_si)
        assert_array_equal(fa.radii_si, fb.radii_si)


def test_directory_prefers_binary_unless_text_reader(synthetic_run, tmp_path):
    both = tmp_path / "both"
    both.mkdir()
    for kind in ("text", "binary"):
        for p in sorted((synthetic_run[kind] / "dumps").iterdir())[:2]:
            shutil.copy(p, both / p.name)
    assert {p.suffix for p in expand_dump_paths([both])} == {".bin"}
    assert {p.suffix for p in expand_dump_paths([both], prefer="text")} == {".lammpsdump"}


# -- bad dumps -------------------------------------------------------------------


def _truncate_mid_line(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 25])


def _drop_last_lines(path):
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:-3]))


def _corrupt_token(path):
    text = path.read_text().splitlines(keepends=True)
    fields = text[20].split()
    fields[3] = "0.0x12"
    text[20] = " ".join(fields) + "\n"
    path.write_text("".join(text))


def _non_finite(path):
    text = path.read_text().splitlines(keepends=True)
    fields = text[15].split()
    fields[5] = "nan"
    text[15] = " ".join(fields) + "\n"
    path.write_text("".join(text))


def _garbage(path):
    path.write_bytes(b"\x00\x01this is not a dump\n")


def _empty(path):
    path.write_text("")


@pytest.mark.parametrize("reader", ["mdanalysis", "pandas"])
@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (_truncate_mid_line, "truncated"),
        (_drop_last_lines, "truncated, 47 of 50 atom lines"),
        (_corrupt_token, "corrupt atom data|MDAnalysis cannot read this dump .could not convert"),
        (_non_finite, "non-finite"),
        (_garbage, "not a LAMMPS text dump"),
        (_empty, "empty dump file"),
    ],
)
def test_bad_text_dump_names_file_and_frame(tmp_path, reader, damage, message):
    paths = _write_run(tmp_path)
    damage(paths[1])
    with pytest.raises(DumpFormatError, match=message) as info:
        list(read_dumps(paths, reader=reader))
    assert str(paths[1]) in str(info.value)
    if damage not in (_garbage, _empty):
        assert "frame 0 (step 2000)" in str(info.value)


def test_changing_atom_count(tmp_path):
    paths = _write_run(tmp_path)
    ids, pos, vel, rad, lo, hi = _frame(n=49)
    write_text_dump(paths[2], 3000, ids, pos, vel, rad, lo, hi)
    with pytest.raises(DumpFormatError, match=r"frame 0 \(step 3000\): the atom count changed from 50"):
        scan_dumps(paths)


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        (("id", "type", "x", "y", "z", "radius"), "no velocities"),
        (("id", "type", "x", "y", "z", "vx", "vy", "vz"), "no 'radius' or 'diameter'"),
        (("type", "x", "y", "z", "vx", "vy", "vz", "radius"), "no 'id'"),
    ],
)
@pytest.mark.parametrize("kind", ["text", "binary"])
def test_missing_columns(tmp_path, columns, message, kind):
    paths = _write_run(tmp_path, kind=kind, columns=columns)
    with pytest.raises(DumpFormatError, match=message) as info:
        list(read_dumps(paths, columns=columns))
    assert "frame 0 (step 1000)" in str(info.value)


@pytest.mark.parametrize("cut", [10, 60, 1000])
def test_truncated_binary_dump(tmp_path, cut):
    paths = _write_run(tmp_path, kind="binary")
    data = paths[2].read_bytes()
    paths[2].write_bytes(data[: len(data) - cut])
    with pytest.raises(DumpFormatError, match="truncated") as info:
        list(read_dumps(paths))
    assert str(paths[2]) in str(info.value)


def test_binary_column_count_mismatch(tmp_path):
    paths = _write_run(tmp_path, kind="binary")
    with pytest.raises(DumpFormatError, match="9 columns but 8 column names"):
        scan_dumps(paths, columns=DRUMFLOW_COLUMNS[:-1])


def test_corrupt_binary_header(tmp_path):
    paths = _write_run(tmp_path, kind="binary")
    data = bytearray(paths[0].read_bytes())
    data[16:20] = struct.pack("<i", 7)  # the triclinic flag
    paths[0].write_bytes(bytes(data))
    with pytest.raises(DumpFormatError, match=r"frame 0 \(step 1000\).*corrupt"):
        scan_dumps(paths)


def test_duplicate_steps(tmp_path):
    paths = _write_run(tmp_path)
    shutil.copy(paths[0], tmp_path / "copy.lammpsdump")
    with pytest.raises(DumpFormatError, match="time step 1000 appears twice"):
        scan_dumps([*paths, tmp_path / "copy.lammpsdump"])


def test_missing_path_and_empty_directory(tmp_path):
    with pytest.raises(DumpFormatError, match="no such dump file"):
        expand_dump_paths([tmp_path / "nope.lammpsdump"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(DumpFormatError, match="holds no dump files"):
        expand_dump_paths([tmp_path / "empty"])


def test_mdanalysis_refuses_units_items_clearly(tmp_path):
    paths = _write_run(tmp_path, n_frames=1)
    text = paths[0].read_text()
    paths[0].write_text("ITEM: UNITS\nsi\nITEM: TIME\n0.02\n" + text)
    with pytest.raises(DumpFormatError, match="use reader 'pandas'"):
        list(read_dumps(paths, reader="mdanalysis"))
    (frame,) = read_dumps(paths, reader="pandas")
    assert frame.step == 1000


def test_reader_kind_mismatch(tmp_path):
    paths = _write_run(tmp_path, kind="binary")
    with pytest.raises(DumpFormatError, match="needs text dumps"):
        list(read_dumps(paths, reader="mdanalysis"))
    with pytest.raises(ValueError, match="reader='fast'"):
        list(read_dumps(paths, reader="fast"))


# -- fuzzing: damaged dumps are read or refused with a DumpFormatError, never anything else ----------


def _valid_dump(kind: str) -> bytes:
    """Three frames of 12 atoms in one file: text, LIGGGHTS' binary layout, or the newer one in 2 chunks."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "d"
        for k in range(3):
            ids, pos, vel, rad, lo, hi = _frame(12, seed=RNG_SEED + k)
            if kind == "text":
                write_text_dump(path, 1000 * (k + 1), ids, pos, vel, rad, lo, hi, append=k > 0)
            else:
                write_binary_dump(path, 1000 * (k + 1), ids, pos, vel, rad, lo, hi, append=k > 0,
                                  new_layout=kind == "binary-new", nchunk=2 if kind == "binary-new" else 1)
        return path.read_bytes()


FUZZ_DUMPS = {kind: _valid_dump(kind) for kind in ("text", "binary", "binary-new")}
FUZZ_READERS = {"text": ("pandas", "mdanalysis"), "binary": ("binary",), "binary-new": ("binary",)}


def _read_or_refuse(data: bytes, kind: str) -> None:
    """Scan and read `data` with every reader of its kind: frames that pass every documented check, or a DumpFormatError."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / ("drum.lammpsdump" if kind == "text" else "drum.bin")
        path.write_bytes(data)
        for reader in FUZZ_READERS[kind]:
            try:
                headers = scan_dumps([path])
                frames = list(read_dumps([path], reader=reader, headers=headers))
            except DumpFormatError as exc:
                assert "\n" not in str(exc), str(exc)
                continue
            assert len(frames) == len(headers) and len({f.n_atoms for f in frames}) == 1
            for frame in frames:
                assert np.all(np.isfinite(frame.positions_si)) and np.all(np.isfinite(frame.velocities_si))
                assert np.all(frame.radii_si > 0) and np.all(np.diff(frame.ids) > 0)


@pytest.mark.parametrize("kind", list(FUZZ_DUMPS))
@FUZZ
@given(data=st.data())
def test_fuzz_damaged_bytes_are_read_or_refused(kind, data):
    _read_or_refuse(data.draw(damaged_bytes(FUZZ_DUMPS[kind], hot=200)), kind)


@FUZZ
@given(damaged=retyped_fields(FUZZ_DUMPS["text"], hot=200))
def test_fuzz_retyped_text_fields_are_read_or_refused(damaged):
    _read_or_refuse(damaged, "text")


@pytest.mark.parametrize("kind", ["text", "binary"])
@settings(FUZZ, max_examples=max(1, EXAMPLES // 2))
@given(data=st.data())
def test_fuzz_python_dash_m_postproc_refuses_damaged_real_dumps_in_one_line(smoke_dir, kind, data):
    """The command line on LIGGGHTS' own two frames, one damaged: exit 2, one line, no profile written.

    Two frames are too few for a steady window, so an undamaged reading ends
    in a SteadyStateError after every frame went through the readers and the
    per-frame analysis.
    """
    import tempfile

    from postproc.cli import cli

    suffix = ".lammpsdump" if kind == "text" else ".bin"
    first, second = sorted(smoke_dir.glob(f"*{suffix}"))
    victim = data.draw(st.sampled_from((first, second)))
    damage = damaged_bytes(victim.read_bytes(), hot=300) if kind == "binary" else (
        damaged_bytes(victim.read_bytes(), hot=300) | retyped_fields(victim.read_bytes(), hot=300))
    damaged = data.draw(damage)
    with tempfile.TemporaryDirectory() as folder:
        dumps = Path(folder) / "dumps"
        dumps.mkdir()
        for path in (first, second):
            (dumps / path.name).write_bytes(damaged if path == victim else path.read_bytes())
        out = Path(folder) / "out" / "profiles.csv"
        status, stdout, stderr = run_in_process(
            cli, ["profiles", str(dumps), "-o", str(out), "--scene", str(smoke_dir / "scene.json")])
        assert_refused(status, stdout, stderr, outputs=(out, out.with_suffix(".json")), folder=out.parent)


# --- a real LIGGGHTS run ------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.dem
def test_smoke_drum_dumps_read_alike_and_give_profiles(tmp_path):
    run = tmp_path / "smoke"
    subprocess.run([sys.executable, "-m", "dem_cases", "render", str(ROOT / "dem_cases/scenes/smoke.yaml"), "-o", str(run)],
                   check=True, capture_output=True, cwd=ROOT)
    derived = json.loads((run / "scene.json").read_text())["derived"]
    rotate = run / "rotate.lmp"
    lines = rotate.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("run "))
    lines[at:at] = [f"dump frames_bin all custom {derived['dump_every_steps']} dumps/drum.*.bin {' '.join(derived['dump_columns'])}",
                    "dump_modify frames_bin sort id pad 10"]
    rotate.write_text("\n".join(lines) + "\n")
    subprocess.run([sys.executable, "-m", "dem_cases", "run", str(run)], check=True, capture_output=True, cwd=ROOT, timeout=300)

    geometry = DrumGeometry.from_scene(run)
    binary = list(read_dumps(expand_dump_paths([run / "dumps"], prefer="binary"), reader="binary", columns=geometry.dump_columns))
    for reader in ("mdanalysis", "pandas"):
        text = list(read_dumps(expand_dump_paths([run / "dumps"], prefer="text"), reader=reader))
        assert [f.step for f in text] == [f.step for f in binary]
        for a, b in zip(text, binary):
            assert_allclose(a.positions_si, b.positions_si, rtol=5.1e-6, atol=1e-8)
            assert_allclose(a.velocities_si, b.velocities_si, rtol=5.1e-6, atol=1e-9)
    assert binary[0].n_atoms == derived["particle_count"]

    profile = coarse_grain(binary, geometry, ProfileSettings(start_frame=len(binary) // 2))
    md = profile.metadata
    assert 30.0 < md["theta_deg"] < 50.0
    assert md["rotation_sense"] == "counter-clockwise"  # the scene turns the drum counter-clockwise
    assert 0.85 * md["omega"] < md["bed_omega"] < 1.01 * md["omega"]
    flowing = profile.velocity_rel[(profile.z > -1.5) & (profile.z < 0)]
    assert np.all(flowing > 0.3)  # downhill at the surface
    assert md["noise_floor"] < 0.05 * np.max(profile.velocity_rel)
