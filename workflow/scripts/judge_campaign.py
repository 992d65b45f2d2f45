"""Glue: the case table, then the verdicts on the model's claims (drumflow.campaign.judge, as python -m drumflow judge)."""

import os
import sys

import pandas as pd

from drumflow.campaign.judge import judge_campaign_file, write_case_table
from drumflow.campaign.verdicts import Settings

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
out = os.path.dirname(snakemake.output.cases)
rows = []
for case, profiles, run in zip(snakemake.params.cases, snakemake.input.profiles, snakemake.input.runs, strict=True):
    cpu = pd.read_csv(run, sep="\t")["cpu_time"].iloc[-1]
    variants = [os.path.relpath(v, out) for v in snakemake.input.variants
                if os.path.basename(os.path.dirname(os.path.dirname(v))) == case["case"]]
    rows.append({**case, "profiles": os.path.relpath(profiles, out), "cpu_s": float(cpu), "variants": variants or None})
write_case_table(snakemake.output.cases, rows)
result = judge_campaign_file(snakemake.output.cases, out, wall_margin=snakemake.params.wall_margin,
                             settings=Settings.from_config(snakemake.params.verdicts))
print({v["claim_id"]: v["verdict"] for v in result["verdicts"]}, file=sys.stderr)
