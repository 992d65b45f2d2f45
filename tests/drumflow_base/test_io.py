"""drumflow_base.io: atomic output, a file appears whole or not at all."""

import math
import os
import stat

import pytest

from drumflow_base.io import atomic_open, write_json


def test_a_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "out" / "result.csv"
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write("half a table")
        raise RuntimeError("killed")
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_an_old_file_survives_a_failed_rewrite(tmp_path):
    target = tmp_path / "result.json"
    write_json(target, {"a": 1})
    with pytest.raises(ValueError, match="Out of range float"):
        write_json(target, {"a": math.nan})  # NaN is never written as a result
    assert target.read_text() == '{\n  "a": 1\n}\n'


def test_files_get_the_mode_open_would_give(tmp_path):
    umask = os.umask(0o022)
    try:
        write_json(tmp_path / "r.json", [])
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "r.json").stat().st_mode) == 0o644
