"""drumflow.campaign.cost: CPU seconds per job, the runner's for the LIGGGHTS runs, Snakemake's for the rest."""

import doctest
import json

import pytest

import drumflow.campaign.cost
from drumflow.campaign.cost import COST_COLUMNS, cost_table
from drumflow.campaign.errors import CampaignError

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def _benchmarks(tmp_path, rule: str) -> dict:
    """Two jobs of `rule`: 10 and 20 wall seconds, Snakemake's cpu_time twice that."""
    paths = {}
    for case, seconds in (("a", 10.0), ("b", 20.0)):
        path = tmp_path / f"{rule}_{case}.tsv"
        path.write_text(HEADER + f"{seconds}\t0:00:10\t100.5\t200\t90\t95\t0\t1\t180\t{2 * seconds}\n")
        paths[case] = path
    return paths


def test_cost_table_reads_snakemake_benchmarks(tmp_path):
    table = cost_table({"run_liggghts": _benchmarks(tmp_path, "run_liggghts")})
    assert list(table.columns) == COST_COLUMNS
    assert table["cpu_s"].tolist() == [20.0, 40.0]  # no run record given: Snakemake's
    assert table["snakemake_cpu_s"].tolist() == [20.0, 40.0]
    assert table["wall_s"].sum() == 30.0


def test_the_runs_cost_the_runners_cpu_seconds_and_keep_snakemakes_beside(tmp_path):
    # Run a: 20 s by Snakemake's samples, 23.5 s by the runner; run b: 40 against 47.25. The fit jobs of the
    # same cases have no run record: Snakemake's 20 and 40.
    diagnostics = {}
    for case, cpu in (("a", 23.5), ("b", 47.25)):
        diagnostics[case] = tmp_path / f"{case}.json"
        diagnostics[case].write_text(json.dumps({"cpu_time_s": cpu, "steps_done": 900}))
    table = cost_table({"run_liggghts": _benchmarks(tmp_path, "run_liggghts"),
                        "fit_profile": _benchmarks(tmp_path, "fit_profile")}, diagnostics)
    runs = table[table["rule"] == "run_liggghts"]
    assert runs["cpu_s"].tolist() == [23.5, 47.25]
    assert runs["snakemake_cpu_s"].tolist() == [20.0, 40.0]
    fits = table[table["rule"] == "fit_profile"]
    assert fits["cpu_s"].tolist() == fits["snakemake_cpu_s"].tolist() == [20.0, 40.0]
    assert table["cpu_s"].sum() == 23.5 + 47.25 + 20.0 + 40.0


def test_a_run_record_without_cpu_seconds_falls_back_and_a_bad_one_is_one_error(tmp_path):
    record = tmp_path / "a.json"
    record.write_text('{"cpu_time_s": null}')
    benchmarks = {"run_liggghts": _benchmarks(tmp_path, "run_liggghts")}
    assert cost_table(benchmarks, {"a": record})["cpu_s"].tolist() == [20.0, 40.0]
    record.write_text("{not json")
    with pytest.raises(CampaignError, match=r"a.json: not JSON"):
        cost_table(benchmarks, {"a": record})


def test_docstring_examples():
    result = doctest.testmod(drumflow.campaign.cost)
    assert result.failed == 0 and result.attempted > 0
