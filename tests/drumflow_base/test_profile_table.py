"""drumflow_base.profile_table: the one strict reader of a profile CSV and its sidecar."""

import doctest
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

import drumflow_base.profile_table
from drumflow_base.profile_table import PROFILE_COLUMNS, ProfileFormatError, read_profile_table
from tests.fuzzing import EXAMPLES, FUZZ, ODD_TOKENS, assert_refused, damaged_bytes, retyped_fields, retyped_value, run_in_process

HEADER = ",".join(PROFILE_COLUMNS)


def _write(path, lines, sidecar=None):
    path.write_text("\n".join([HEADER, *lines]) + "\n")
    if sidecar is not None:
        path.with_suffix(".json").write_text(sidecar if isinstance(sidecar, str) else json.dumps(sidecar))
    return path


ROW = "-0.25,0.5,0.01,0.6,0.01,0.001,100,0.45,0.01"


def test_reads_the_columns_as_floats_with_the_sidecar(tmp_path):
    path = _write(tmp_path / "p.csv", [ROW, ROW.replace("-0.25", "-0.75")], {"omega": 0.02, "steady": True})
    table = read_profile_table(path)
    assert_array_equal(table["z"], [-0.25, -0.75])
    assert table.n_rows == 2 and table.sidecar_number("omega") == 0.02 and table.sidecar["steady"] is True
    assert table.sidecar_number("absent") is None and table.sidecar_path == tmp_path / "p.json"


@pytest.mark.parametrize(("lines", "sidecar", "pattern"), [
    ([], None, r"p\.csv: a header and no data rows"),
    ([ROW.replace("0.45", "abc")], None, r"column 'velocity_rel' has a non-numeric value 'abc' on line 2"),
    ([ROW, ROW.replace("0.45", "inf")], None, r"column 'velocity_rel' has 'inf' on line 3"),
    ([ROW + ",7"], None, r"line 2 has 10 fields, the header 9"),
    ([ROW], "[1, 2]", r"p\.json: expected a JSON object, got list"),
    ([ROW], "{nope", r"p\.json: not readable as JSON"),
    ([ROW], '{"theta_deg": Infinity}', r"p\.json: not strict JSON \(Infinity is not a JSON number\)"),
    ([ROW], '{"omega": NaN}', r"p\.json: not strict JSON \(NaN is not a JSON number\)"),
])
def test_a_malformed_file_is_named_with_its_line(tmp_path, lines, sidecar, pattern):
    path = _write(tmp_path / "p.csv", lines, sidecar)
    with pytest.raises(ProfileFormatError, match=pattern):
        read_profile_table(path)


def test_missing_things_are_named(tmp_path):
    with pytest.raises(ProfileFormatError, match=r"nothing\.csv: no such file"):
        read_profile_table(tmp_path / "nothing.csv")
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ProfileFormatError, match="empty file"):
        read_profile_table(tmp_path / "empty.csv")
    path = _write(tmp_path / "p.csv", [ROW])
    with pytest.raises(ProfileFormatError, match=r"missing column 'stress'"):
        read_profile_table(path, ["z", "stress"])
    with pytest.raises(ProfileFormatError, match=r"p\.json: no such sidecar"):
        read_profile_table(path, require_sidecar=True)
    _write(path, [ROW], {"omega": "fast"})
    with pytest.raises(ProfileFormatError, match=r"key 'omega' must be a finite number, got 'fast'"):
        read_profile_table(path).sidecar_number("omega")


def test_a_column_name_with_a_line_break_in_it_keeps_the_message_on_one_line(tmp_path):
    """Found by fuzzing: a vertical tab in a header name was quoted raw, and str.splitlines broke the line there."""
    path = tmp_path / "p.csv"
    path.write_text(HEADER.replace("velocity_rel,", "velocity\x0brel,") + "\n" + ROW + "\n")
    with pytest.raises(ProfileFormatError, match="missing column 'velocity_rel'") as info:
        read_profile_table(path)
    assert len(str(info.value).splitlines()) == 1 and "'velocity\\x0brel'" in str(info.value)


def test_docstring_example():
    assert doctest.testmod(drumflow_base.profile_table).failed == 0


# -- fuzzing: a damaged profile or sidecar is read or refused with a ProfileFormatError, never anything else --


def _valid_profile() -> tuple[bytes, dict]:
    """A profile CSV of Eq. 11 (gamma0 = 0.5, lam = 2, R = 4; H = 20 d) and its sidecar, as postproc writes them."""
    import numpy as np

    from model import velocity_profile

    z = np.arange(-19.75, 0.5, 0.5)
    v = velocity_profile(np.minimum(z, 0.0), gamma0=0.5, lam=2.0, R=4.0)
    err = 0.02 * v + 1e-4
    rows = [",".join(f"{x:.10g}" for x in (zz, vv, ee, 0.6, 0.01, 1e-3, 100, vv, ee)) for zz, vv, ee in zip(z, v, err)]
    text = "\n".join([HEADER, *rows]) + "\n"
    sidecar = {"drum_radius": 20.0, "omega": 0.02, "theta_deg": 35.0, "theta_err_deg": 0.2, "bed_omega": 0.02,
               "noise_floor": 1e-4, "steady": True, "steady_reason": None, "window": {"n_blocks": 8}}
    return text.encode(), sidecar


FUZZ_CSV, FUZZ_SIDECAR = _valid_profile()


def _damaged_profile(data):
    """The valid profile with its CSV damaged, its sidecar damaged, or one sidecar value re-typed."""
    part = data.draw(st.sampled_from(("csv bytes", "csv fields", "csv header", "sidecar bytes", "sidecar value")))
    csv_bytes, sidecar = FUZZ_CSV, json.dumps(FUZZ_SIDECAR).encode()
    if part == "csv header":
        names = HEADER.split(",")
        names[data.draw(st.integers(0, len(names) - 1))] = data.draw(st.sampled_from(ODD_TOKENS))
        csv_bytes = ",".join(names).encode("utf-8", "surrogatepass") + FUZZ_CSV[len(HEADER):]
    elif part == "csv bytes":
        csv_bytes = data.draw(damaged_bytes(FUZZ_CSV, hot=len(HEADER) + 120))
    elif part == "csv fields":
        csv_bytes = data.draw(retyped_fields(FUZZ_CSV, hot=len(HEADER) + 120))
    elif part == "sidecar bytes":
        sidecar = data.draw(damaged_bytes(sidecar))
    else:
        sidecar = json.dumps(data.draw(retyped_value(FUZZ_SIDECAR))).encode()
    return csv_bytes, sidecar


def _write_bytes(folder, csv_bytes, sidecar_bytes):
    path = folder / "profiles.csv"
    path.write_bytes(csv_bytes)
    path.with_suffix(".json").write_bytes(sidecar_bytes)
    return path


@FUZZ
@given(data=st.data())
def test_fuzz_a_damaged_profile_is_read_or_refused(data):
    import math
    import tempfile
    from pathlib import Path

    csv_bytes, sidecar_bytes = _damaged_profile(data)
    with tempfile.TemporaryDirectory() as folder:
        path = _write_bytes(Path(folder), csv_bytes, sidecar_bytes)
        try:
            table = read_profile_table(path, require_sidecar=True)
            numbers = {key: table.sidecar_number(key) for key in ("omega", "drum_radius", "noise_floor", "theta_deg")}
        except ProfileFormatError as exc:
            assert len(str(exc).splitlines()) == 1, repr(str(exc))
            return
    assert all(all(math.isfinite(x) for x in column) for column in table.columns.values())
    assert all(value is None or math.isfinite(value) for value in numbers.values())


@settings(FUZZ, max_examples=max(1, EXAMPLES // 2))
@given(data=st.data())
def test_fuzz_python_dash_m_model_fit_writes_a_record_or_refuses_in_one_line(data):
    """Exit 0 or 1 with a whole fit record, or exit 2 with one line and nothing written."""
    import tempfile
    from pathlib import Path

    from drumflow_base.cli import run_cli
    from model.cli import main
    from model.profile_fit import RECORD_KEYS

    csv_bytes, sidecar_bytes = _damaged_profile(data)
    with tempfile.TemporaryDirectory() as folder:
        path = _write_bytes(Path(folder), csv_bytes, sidecar_bytes)
        out = Path(folder) / "out" / "fit.json"
        status, stdout, stderr = run_in_process(lambda argv: run_cli(main, argv), ["fit", str(path), "-o", str(out)])
        if status in (0, 1):
            assert stderr == "", stderr[-2000:]
            assert tuple(json.loads(out.read_text())) == RECORD_KEYS
        else:
            assert_refused(status, stdout, stderr, outputs=(out,), folder=out.parent)


def test_the_writer_leaves_a_csv_only_with_its_sidecar(tmp_path):
    from drumflow_base.profile_table import write_profile_table

    csv, side = write_profile_table(tmp_path / "p.csv", HEADER + "\n" + ROW + "\n", '{"omega": 0.02}\n')
    assert read_profile_table(csv).sidecar_number("omega") == 0.02 and side == tmp_path / "p.json"
    (tmp_path / "q.csv").mkdir()  # the CSV cannot be written: the sidecar goes too
    with pytest.raises(OSError):
        write_profile_table(tmp_path / "q.csv", "z\n", "{}\n")
    assert not (tmp_path / "q.json").exists()
    with pytest.raises(ProfileFormatError, match=r"must not end in \.json"):
        write_profile_table(tmp_path / "p.json", "", "")
