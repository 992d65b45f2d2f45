"""Glue: CPU seconds per rule from the benchmark files and the runs' diagnostics.json (drumflow.campaign.cost_table)."""

import sys

from drumflow.campaign import cost_table
from drumflow.report.campaign_figures import cost_table_html

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
files = {rule: dict(zip(cases, snakemake.input[rule], strict=True)) for rule, cases in snakemake.params.cases.items()}
for rule in ("judge_campaign", "rank_rivals"):  # one job per campaign; rank_rivals only with contact stress
    paths = snakemake.input[rule]
    paths = [paths] if isinstance(paths, str) else list(paths)
    if paths:
        files[rule] = {snakemake.wildcards.campaign: paths[0]}
runs = dict(zip(snakemake.params.cases["run_liggghts"], snakemake.input.diagnostics, strict=True))
cost_table_html(cost_table(files, runs), snakemake.output.cost)
