"""python -m drumflow.report check: bad input is one line and exit 2, before or when Chromium starts.

The full click-through of a real report runs in tests/workflow/test_smoke.py;
here a tiny page checks that Selenium drives Debian's chromium and
chromium-driver (skipped without them, a failure under DRUMFLOW_STRICT=1).
"""

import shutil
import struct

import pytest

from drumflow.report.browser_check import headless_chromium, main

HAVE_CHROMIUM = bool(shutil.which("chromium") and shutil.which("chromedriver"))


def _report(tmp_path):
    report = tmp_path / "report.html"
    report.write_text("<html><body>not a Snakemake report</body></html>")
    return report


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


def test_an_unwritable_screenshot_folder_is_one_line_before_chromium_starts(tmp_path, capsys):
    report = _report(tmp_path)
    (tmp_path / "a-file").write_text("x")
    shots = tmp_path / "a-file" / "shots"
    # A chromium that cannot start proves the check came first.
    assert main(["check", str(report), "--case", "c", "--screenshots", str(shots), "--chromium", "/bin/false"]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {shots / 'report-landing.png'}: cannot write ({tmp_path / 'a-file'} is not a folder)\n"


@pytest.mark.parametrize(("flag", "value", "message"), [
    ("--chromium", "no-such-chromium", "no-such-chromium is not on PATH (Debian: apt-get install chromium)"),
    ("--chromedriver", "no-such-driver", "no-such-driver is not on PATH (Debian: apt-get install chromium-driver)"),
])
def test_a_missing_browser_or_driver_is_named(tmp_path, capsys, flag, value, message):
    report = _report(tmp_path)
    assert main(["check", str(report), "--case", "c", "--screenshots", str(tmp_path / "shots"), flag, value]) == 2
    assert capsys.readouterr().err == f"error: {message}\n"
    assert not (tmp_path / "shots").exists()


@pytest.mark.skipif(not shutil.which("chromedriver"), reason="chromedriver is not installed (make chromium)")
@pytest.mark.parametrize("script", ["#!/bin/sh\nexit 1\n", "#!/bin/sh\nkill -9 $$\n"])
def test_chromium_dying_at_start_up_is_one_line_and_exit_2(tmp_path, capsys, script):
    dying = tmp_path / "chromium"
    dying.write_text(script)
    dying.chmod(0o755)
    report = _report(tmp_path)
    shots = tmp_path / "shots"
    assert main(["check", str(report), "--case", "c", "--screenshots", str(shots), "--chromium", str(dying)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: Chromium ({dying}) did not start: ") and err.count("\n") == 1, err
    assert not shots.exists()


@pytest.mark.skipif(not HAVE_CHROMIUM, reason="chromium and chromedriver are not installed (make chromium)")
def test_selenium_drives_debians_chromium_headless(tmp_path):
    page = tmp_path / "page.html"
    page.write_text("<html><body><p id='p'>drumflow</p></body></html>")
    with headless_chromium() as driver:
        driver.get(page.as_uri())
        assert driver.execute_script("return document.getElementById('p').textContent") == "drumflow"
        png = driver.get_screenshot_as_png()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", png[16:24]) == (1400, 1000)  # the window the check asks for
