"""Quality gates: snakemake --lint finds nothing but the request for conda or containers, and snakefmt agrees."""

import re
import subprocess
import sys
from pathlib import Path

from tests.workflow.workflow_helpers import REPO, SNAKEMAKE

ALLOWED = "Specify a conda environment or container for each rule."


def test_snakemake_lint_finds_only_the_conda_request():
    result = subprocess.run([SNAKEMAKE, "--lint"],
                            capture_output=True, text=True, cwd=REPO, timeout=120)
    text = result.stdout + result.stderr
    findings = re.findall(r"^\s+\* (.+?):?$", text, flags=re.M)
    assert findings, text[-2000:]  # the conda request, once per rule
    assert {f.rstrip(":") for f in findings} == {ALLOWED}, text[-4000:]


def test_snakefmt_check_passes():
    snakefmt = str(Path(sys.executable).with_name("snakefmt"))
    result = subprocess.run([snakefmt, "--check", "Snakefile", "workflow/"], capture_output=True, text=True, cwd=REPO,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
