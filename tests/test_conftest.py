"""tests/conftest.py: a skip stays a skip on a laptop, and is a failure under DRUMFLOW_STRICT=1 (CI)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CONFTEST = Path(__file__).with_name("conftest.py")

TESTS = '''
import pytest

@pytest.fixture
def cluster():
    pytest.skip("cannot start SLURM here: slurmd would not start")

@pytest.mark.dem
def test_needs_liggghts():
    pass

def test_needs_a_cluster(cluster):
    pass

@pytest.mark.xfail(strict=True, reason="known")
def test_known_failure():
    assert False

def test_plain():
    pass
'''


def _run(tmp_path: Path, strict: str | None) -> subprocess.CompletedProcess:
    shutil.copy(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "test_needs.py").write_text(TESTS)
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    dem: real LIGGGHTS\n")
    env = {key: value for key, value in os.environ.items() if key != "DRUMFLOW_STRICT"}
    env["PATH"] = str(tmp_path / "no-liggghts-here")  # so that liggghts is missing
    if strict is not None:
        env["DRUMFLOW_STRICT"] = strict
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rA", "-c", "pytest.ini",
                           "test_needs.py"], cwd=tmp_path, env=env, capture_output=True, text=True, check=False)


@pytest.mark.parametrize("strict", [None, "0", ""])
def test_a_laptop_skips_saying_why(tmp_path, strict):
    result = _run(tmp_path, strict)
    assert result.returncode == 0, result.stdout
    assert "1 passed, 2 skipped, 1 xfailed" in result.stdout
    assert "liggghts is not on PATH" in result.stdout and "slurmd would not start" in result.stdout


def test_strict_mode_fails_every_skip_and_says_why(tmp_path):
    result = _run(tmp_path, "1")
    assert result.returncode == 1, result.stdout
    assert "1 passed, 1 xfailed, 2 errors" in result.stdout
    assert "DRUMFLOW_STRICT=1 turns this skip into a failure: liggghts is not on PATH" in result.stdout
    assert "DRUMFLOW_STRICT=1 turns this skip into a failure: cannot start SLURM here" in result.stdout


def test_ci_runs_make_test_in_strict_mode():
    script = (Path(__file__).parents[1] / ".ci" / "run").read_text()
    commands = [line.strip() for line in script.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    assert "export DRUMFLOW_STRICT=1" in commands
    assert commands[-1] == "make test"
