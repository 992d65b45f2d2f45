"""The benchmark scripts that stay run in make test: each in its --smoke or cheapest mode, from a fresh process."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_paper_domain_sizes_the_campaign_within_its_budget():
    done = _run("benchmarks/paper_domain.py", "--size", "--rate", "1.5e6")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert any(line.startswith("paperdomain_h75_omega0.016") for line in lines)
    assert lines[-1].startswith("total: ") and "budget 4 core-hours" in lines[-1]


def test_paper_domain_refuses_a_bad_rate_in_one_line():
    done = _run("benchmarks/paper_domain.py", "--size", "--rate", "-1")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["paper_domain.py: --rate=-1.0: allowed: a finite number > 0"]


def test_paper_domain_collect_refuses_a_folder_without_results(tmp_path):
    done = _run("benchmarks/paper_domain.py", "--collect", str(tmp_path), "-o", str(tmp_path / "out"))
    assert done.returncode == 2 and "no results/ folder" in done.stderr
    assert not (tmp_path / "out").exists()


def test_dem_throughput_names_an_unknown_variant():
    done = _run("benchmarks/dem_throughput.py", "--variants", "skin 9 d")
    assert done.returncode != 0
    assert "unknown skin 9 d" in done.stderr


def test_verdict_rates_smoke_judges_one_campaign_of_each_truth_and_writes_nothing(tmp_path):
    out = tmp_path / "rates.csv"
    done = _run("benchmarks/verdict_rates.py", "--smoke", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "nothing written (--smoke)" in done.stdout and not out.exists()
    assert "paper_domain" in done.stdout and "Gaussian creep" in done.stdout
