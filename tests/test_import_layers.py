"""The import-linter contracts of pyproject.toml: each layer imports only from the layers below it."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("drumflow", "drumflow_base", "dem_cases", "postproc", "model")
LINT = Path(sys.executable).with_name("lint-imports")
LAYERS = "drumflow.report > drumflow.campaign > dem_cases, postproc, model > drumflow_base"
DEM_CASES_ALONE = "dem_cases imports neither postproc nor model, but dem_cases.domain imports model.equations"


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run([str(LINT), "--no-cache"], cwd=root, env=env, capture_output=True, text=True, check=False)


def test_the_layers_are_kept():
    result = _lint(REPO)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "5 kept, 0 broken" in result.stdout


@pytest.mark.parametrize(("module", "line", "broken"), [
    ("model/paper.py", "import drumflow.campaign", LAYERS),  # physics importing the campaign
    ("drumflow_base/io.py", "import model", LAYERS),  # the ground importing physics
    ("drumflow/campaign/cost.py", "import drumflow.report.html", LAYERS),  # campaign importing the report
    ("model/paper.py", "import postproc", "model imports neither dem_cases nor postproc"),
    ("dem_cases/logs.py", "import model", DEM_CASES_ALONE),
    ("dem_cases/regimes.py", "import model.equations", DEM_CASES_ALONE),  # only dem_cases.domain may
    ("dem_cases/domain.py", "import model.velocity_fit", DEM_CASES_ALONE),  # and only model.equations
    ("dem_cases/domain.py", "import postproc", DEM_CASES_ALONE),
    ("dem_cases/physics.py", "import dem_cases.spec", "dem_cases.physics takes numbers and imports no scene"),
])
def test_an_arrow_running_back_up_is_caught(tmp_path, module, line, broken):
    for name in PACKAGES:
        shutil.copytree(REPO / name, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / module
    target.write_text(target.read_text() + f"\n{line}  # noqa: E402\n")
    result = _lint(tmp_path)
    assert result.returncode != 0
    name = r"\s+".join(re.escape(word) for word in broken.split())  # the report wraps long names
    assert re.search(name + r"\s*BROKEN", result.stdout), result.stdout
