"""Glue: the campaign fits and the verdicts on the model's claims (drumflow.campaign)."""

import sys

from drumflow.campaign import fit_across_cases, judge_claims, load_case_fits
from drumflow_base.io import write_json

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
records = load_case_fits(snakemake.input.fits, snakemake.params.cases)
result = fit_across_cases(records, form=snakemake.params.form)
result["verdicts"] = judge_claims(result)
write_json(snakemake.output.campaign, result)
print({part: result[part]["status"] for part in ("shared", "flow_angle", "thickness_scaling")}, file=sys.stderr)
