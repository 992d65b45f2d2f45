"""python -m drumflow.report: bad input is one line and exit 2, before any browser starts."""

import pytest

from drumflow.report.browser_check import main


def test_a_missing_report_is_named(tmp_path, capsys):
    missing = tmp_path / "nothing.html"
    assert main(["check", str(missing), "--case", "c", "--screenshots", str(tmp_path / "shots")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{missing}: no such report" in err
    assert not (tmp_path / "shots").exists()


def test_a_missing_flag_is_one_line(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["check", "report.html"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--case" in err and "usage" not in err
