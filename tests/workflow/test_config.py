"""The workflow's configs: every one dry-runs, and a bad one stops before any job with the field named."""

import copy

import pytest
import yaml

from tests.workflow.workflow_helpers import CONFIG_DIR, run_snakemake, write_config


BENCHMARK_CONFIGS = sorted((CONFIG_DIR.parent / "benchmarks").glob("*.yaml"))
"""Campaigns that the benchmarks run (benchmarks/scenes/ holds scenes, not configs)."""


@pytest.mark.parametrize("config", sorted(CONFIG_DIR.glob("*.yaml")) + BENCHMARK_CONFIGS, ids=lambda p: p.name)
def test_every_config_dry_runs(config, tmp_path):
    result = run_snakemake(tmp_path, "-n", "--cores", "2", "--configfile", str(config))
    assert result.returncode == 0, result.stdout[-4000:]
    campaign = yaml.safe_load(config.read_text())["campaign"]["name"]
    for rule in ("render_deck", "run_liggghts", "coarse_grain_profiles", "fit_profile", "judge_campaign", "plot_campaign"):
        assert f"rule {rule}:" in result.stdout
    assert f"results/judge_campaign/{campaign}/campaign.json" in result.stdout
    assert not (tmp_path / "results").exists()


def _smoke_campaign(**changes):
    campaign = copy.deepcopy(yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())["campaign"])
    campaign.update(changes)
    return campaign


BAD_CONFIGS = {
    "schema: a wrong enum": ({"fit": {"form": "exact"}}, ["fit", "form", "exact"]),
    "schema: a negative kernel width": ({"coarse_grain": {"kernel_width": -0.5}}, ["coarse_grain", "kernel_width"]),
    "schema: an unknown block": ({"reprot": {"x": 1}}, ["reprot"]),
    "schema: a sweep that is not a list": (
        {"campaign": _smoke_campaign(groups=[{"scene": "smoke", "sweep": {"drum.omega": 0.02}}])},
        ["drum.omega", "array"],
    ),
    "scene: a negative rotation rate": (
        {"campaign": _smoke_campaign(groups=[{"scene": "smoke", "sweep": {"drum.omega": [0.02, -0.01]}}])},
        ["drum.omega=-0.01", "smoke_smoke_omega-0.01"],
    ),
    "scene: an unknown field": (
        {"campaign": _smoke_campaign(groups=[{"scene": "smoke", "set": {"drum.omgea": 0.02}}])},
        ["drum.omgea", "unknown key"],
    ),
    "scene: an unknown top-level field": (
        {"campaign": _smoke_campaign(groups=[{"scene": "smoke", "sweep": {"sede": [1, 2]}}])},
        ["sede", "unknown key"],
    ),
    "scene: an unknown scene": (
        {"campaign": _smoke_campaign(groups=[{"scene": "smokey"}])},
        ["smokey", "no built-in scene"],
    ),
}


@pytest.mark.parametrize("name", list(BAD_CONFIGS))
def test_bad_config_stops_before_any_job_naming_the_field(name, tmp_path):
    changes, expected = BAD_CONFIGS[name]
    config = write_config(tmp_path / "bad.yaml", **changes)
    result = run_snakemake(tmp_path, "--cores", "1", "--configfile", str(config))
    assert result.returncode != 0
    for text in expected:
        assert text in result.stdout, result.stdout[-3000:]
    assert "localrule" not in result.stdout and "rule render_deck:" not in result.stdout
    assert not (tmp_path / "results").exists()
