"""Glue: CPU seconds per rule from the benchmark files (drumflow.campaign.cost_table)."""

import sys

from drumflow.campaign import cost_table
from drumflow.report.campaign_figures import cost_table_html

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
files = {rule: dict(zip(snakemake.params.cases, snakemake.input[rule], strict=True))
         for rule in snakemake.input.keys() if rule != "judge_campaign"}
files["judge_campaign"] = {snakemake.wildcards.campaign: snakemake.input.judge_campaign}
cost_table_html(cost_table(files), snakemake.output.cost)
