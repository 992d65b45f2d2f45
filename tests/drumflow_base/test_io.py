"""Atomic output and the shared command-line contract."""

import math
import os
import stat

import pytest

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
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


def test_project_errors_become_one_line_and_exit_2(capsys):
    def main(argv):
        raise DrumflowError("scene.yaml: drum.radius=-1: must be > 0")

    assert run_cli(main, []) == 2
    assert capsys.readouterr().err == "error: scene.yaml: drum.radius=-1: must be > 0\n"


def test_usage_errors_are_one_line(capsys):
    parser = ArgumentParser(prog="tool")
    parser.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["--n", "x"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid int value: 'x'" in err and "see --help" in err
