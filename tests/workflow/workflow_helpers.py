"""Helpers for the workflow tests: Snakemake in a folder of its own, with a given config."""

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
CONFIG_DIR = REPO / "config"
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def snakemake_command(workdir: Path, *args: str) -> list[str]:
    """The command line of Snakemake on the repository's workflow, run in `workdir`."""
    return [SNAKEMAKE, "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir), *args]


def run_snakemake(workdir: Path, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run Snakemake to the end (in its own process group, killed whole on a time-out)."""
    with subprocess.Popen(snakemake_command(workdir, *args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, start_new_session=True, cwd=workdir) as process:
        try:
            output, _ = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            output, _ = process.communicate()
            pytest.fail(f"snakemake {' '.join(args)} did not finish within {timeout:.0f} s:\n{output[-4000:]}")
    return subprocess.CompletedProcess(process.args, process.returncode, output, "")


def write_config(path: Path, base: str = "smoke.yaml", **changes) -> Path:
    """A copy of config/`base` with top-level blocks replaced or updated by `changes`."""
    config = yaml.safe_load((CONFIG_DIR / base).read_text())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(config.get(key), dict):
            config[key] = {**config[key], **value}
        else:
            config[key] = value
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def planned_jobs(dry_run_log: str) -> list[dict]:
    """Each job of a dry run's log: its rule, its inputs (the paths of its input line) and its wildcards."""
    jobs = []
    for block in re.split(r"\n(?=\S)", dry_run_log):
        rule = re.match(r"(?:local)?rule (\w+):", block)
        if rule:
            inputs = re.search(r"^\s+input: (.*)$", block, flags=re.MULTILINE)
            wildcards = re.search(r"^\s+wildcards: (.*)$", block, flags=re.MULTILINE)
            jobs.append({"rule": rule[1], "input": inputs[1].split(", ") if inputs else [],
                         "wildcards": wildcards[1] if wildcards else ""})
    return jobs
