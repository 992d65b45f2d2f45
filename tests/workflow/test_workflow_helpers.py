"""tests.workflow.workflow_helpers: the parts that need no Snakemake run."""

from tests.workflow.workflow_helpers import planned_jobs

DRY_RUN = """Building DAG of jobs...
Job stats:
job            count
-----------  -------
all                1
run_liggghts       1
total              2

rule run_liggghts:
    input: results/render_deck/c1/scene.json, results/fill_drum/c1/fill.json
    output: results/run_liggghts/c1/diagnostics.json
    log: logs/run_liggghts/c1.log
    jobid: 1
    reason: Missing output files: results/run_liggghts/c1/diagnostics.json
    wildcards: case=c1
    threads: 2
    resources: tmpdir=<TBD>, mem_mb=1000

localrule all:
    input: results/run_liggghts/c1/diagnostics.json
    jobid: 0
    resources: tmpdir=<TBD>
Job stats:
"""


def test_planned_jobs_reads_each_job_of_a_dry_run_with_its_inputs_and_wildcards():
    assert planned_jobs(DRY_RUN) == [
        {"rule": "run_liggghts", "input": ["results/render_deck/c1/scene.json", "results/fill_drum/c1/fill.json"],
         "wildcards": "case=c1"},
        {"rule": "all", "input": ["results/run_liggghts/c1/diagnostics.json"], "wildcards": ""},
    ]


def test_a_log_without_jobs_plans_none():
    assert planned_jobs("Building DAG of jobs...\nNothing to be done (all requested files are present and up to date).\n") == []
