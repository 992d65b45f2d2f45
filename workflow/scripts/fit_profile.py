"""Glue: fit Eq. 11 to one case's bed-frame velocity (model.fit_profile_file, as python -m model fit)."""

import sys

from drumflow_base.io import write_json
from model import fit_profile_file

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
p = snakemake.params
record = fit_profile_file(snakemake.input.profiles, omega=p.omega, form=p.form, wall_margin=p.wall_margin)
write_json(snakemake.output.fit, record)
print(f"{snakemake.wildcards.case}: {record['status']} {record['reason'] or ''}", file=sys.stderr)
