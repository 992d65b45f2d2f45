"""drumflow_base.profile_table: the one strict reader of a profile CSV and its sidecar."""

import doctest
import json

import pytest
from numpy.testing import assert_array_equal

import drumflow_base.profile_table
from drumflow_base.profile_table import PROFILE_COLUMNS, ProfileFormatError, read_profile_table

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


def test_docstring_example():
    assert doctest.testmod(drumflow_base.profile_table).failed == 0
