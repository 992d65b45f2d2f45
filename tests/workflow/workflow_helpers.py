"""Helpers for the workflow tests: Snakemake in a folder of its own, with a given config."""

import re
import subprocess
from pathlib import Path

import pytest
import yaml

from drumflow import kill_anywhere
from drumflow.kill_anywhere import CONFIG_DIR, REPO, SNAKEMAKE, snakemake_command

__all__ = ["CONFIG_DIR", "REPO", "SNAKEMAKE", "planned_jobs", "run_snakemake", "snakemake_command", "write_config"]


def run_snakemake(workdir: Path, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """:func:`drumflow.kill_anywhere.run_snakemake`, its time-out a test failure with the end of the output."""
    try:
        return kill_anywhere.run_snakemake(workdir, *args, timeout=timeout)
    except RuntimeError as exc:
        pytest.fail(str(exc))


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
