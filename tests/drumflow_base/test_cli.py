"""drumflow_base.cli: the shared command-line contract, one line and exit 2."""

import pytest

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError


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
