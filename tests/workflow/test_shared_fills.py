"""Shared fills in the workflow, from dry runs: one fill_drum job per group of cases with one fill key, none else.

The demo campaign (config/config.yaml) has one such group, its four H = 20 d
rotation rates at restitution 0.6; every other case differs in its grains or
drum and fills its own. A smoke campaign with two groups and a case alone
must plan two fills, and with ``dem.share_fills: false`` no fill at all.
"""

import pytest
import yaml

from tests.workflow.workflow_helpers import CONFIG_DIR, planned_jobs, run_snakemake, write_config


def dry_run(workdir, config) -> list[dict]:
    result = run_snakemake(workdir, "-n", "--cores", "2", "--configfile", str(config), timeout=120)
    assert result.returncode == 0, result.stdout[-4000:]
    assert not (workdir / "results").exists()
    return planned_jobs(result.stdout)


def fills_of_runs(jobs: list[dict]) -> dict[str, str | None]:
    """Per run_liggghts job, by case, the fill.json it reads, or None."""
    runs = {}
    for job in jobs:
        if job["rule"] == "run_liggghts":
            case = job["wildcards"].removeprefix("case=")
            marker = [path for path in job["input"] if path.endswith("/fill.json")]
            runs[case] = marker[0] if marker else None
    return runs


DEMO_SHARED = ["demo_h20_omega0.01", "demo_h20_omega0.02", "demo_h20_omega0.03", "demo_h20_omega0.04"]


def test_the_demo_fills_its_four_rotation_rates_once(tmp_path):
    jobs = dry_run(tmp_path, CONFIG_DIR / "config.yaml")
    fills = [job for job in jobs if job["rule"] == "fill_drum"]
    assert [job["wildcards"] for job in fills] == ["fill=demo_h20_omega0.01"]
    assert fills[0]["input"] == ["results/render_deck/demo_h20_omega0.01/scene.json"]
    runs = fills_of_runs(jobs)
    assert len(runs) == 9
    assert {case for case, marker in runs.items() if marker} == set(DEMO_SHARED)
    assert {runs[case] for case in DEMO_SHARED} == {"results/fill_drum/demo_h20_omega0.01/fill.json"}
    cost = next(job for job in jobs if job["rule"] == "tabulate_cost")
    assert "results/benchmarks/fill_drum/demo_h20_omega0.01.tsv" in cost["input"]


def test_each_group_fills_once_and_a_case_alone_fills_its_own(tmp_path):
    config = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())
    config["campaign"]["groups"] = [
        {"scene": "smoke", "label": "a", "sweep": {"drum.omega": [0.02, 0.04]}},
        {"scene": "smoke", "label": "b", "set": {"grains.restitution": 0.3}, "sweep": {"drum.omega": [0.02, 0.04]}},
        {"scene": "smoke", "label": "c", "set": {"seed": 7}},
    ]
    path = write_config(tmp_path / "config.yaml", campaign=config["campaign"])
    runs_and_fills = dry_run(tmp_path, path)
    fills = sorted(job["wildcards"] for job in runs_and_fills if job["rule"] == "fill_drum")
    assert fills == ["fill=smoke_a_omega0.02", "fill=smoke_b_omega0.02"]
    runs = fills_of_runs(runs_and_fills)
    assert runs == {
        "smoke_a_omega0.02": "results/fill_drum/smoke_a_omega0.02/fill.json",
        "smoke_a_omega0.04": "results/fill_drum/smoke_a_omega0.02/fill.json",
        "smoke_b_omega0.02": "results/fill_drum/smoke_b_omega0.02/fill.json",
        "smoke_b_omega0.04": "results/fill_drum/smoke_b_omega0.02/fill.json",
        "smoke_c": None,
    }


@pytest.mark.parametrize("config", ["config.yaml", "smoke.yaml"])
def test_no_fill_is_shared_when_sharing_is_off(tmp_path, config):
    path = write_config(tmp_path / "config.yaml", base=config, dem={"share_fills": False})
    jobs = dry_run(tmp_path, path)
    assert not [job for job in jobs if job["rule"] == "fill_drum"]
    runs = fills_of_runs(jobs)
    assert runs and not any(runs.values())


def test_a_branched_case_runs_from_its_parents_diagnostics_and_fills_nothing(tmp_path):
    config = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())
    config["campaign"]["groups"] = [
        {"scene": "smoke", "label": "a", "sweep": {"drum.omega": [0.02, 0.04]}},
        {"scene": "smoke", "label": "b", "branch_from": "smoke_a_omega0.02", "sweep": {"drum.omega": [0.03]}},
    ]
    path = write_config(tmp_path / "config.yaml", campaign=config["campaign"])
    jobs = dry_run(tmp_path, path)
    fills = sorted(job["wildcards"] for job in jobs if job["rule"] == "fill_drum")
    assert fills == ["fill=smoke_a_omega0.02"], "the branched case must not join the fill group"
    runs = {job["wildcards"].removeprefix("case="): job for job in jobs if job["rule"] == "run_liggghts"}
    assert "results/run_liggghts/smoke_a_omega0.02/diagnostics.json" in runs["smoke_b_omega0.03"]["input"]
    assert not any(path.endswith("fill.json") for path in runs["smoke_b_omega0.03"]["input"])
    assert not any("diagnostics.json" in path for path in runs["smoke_a_omega0.04"]["input"])
