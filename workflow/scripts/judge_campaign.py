"""Glue: the case table, then the verdicts on the model's claims (drumflow.campaign.judge, as python -m drumflow judge)."""

import os
import sys

from drumflow.campaign.judge import assemble_case_table, judge_campaign_file, write_case_table
from drumflow.campaign.verdicts import Settings

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
i, out = snakemake.input, os.path.dirname(snakemake.output.cases)
rows = assemble_case_table(snakemake.params.cases, profiles=i.profiles, diagnostics=i.diagnostics, variants=i.variants,
                           outdir=out)
write_case_table(snakemake.output.cases, rows)
result = judge_campaign_file(snakemake.output.cases, out, wall_margin=snakemake.params.wall_margin,
                             settings=Settings.from_config(snakemake.params.verdicts))
print({v["claim_id"]: v["verdict"] for v in result["verdicts"]}, file=sys.stderr)
