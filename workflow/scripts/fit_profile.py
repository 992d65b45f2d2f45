"""Glue: fit Eq. 11 to one case's bed-frame velocity (drumflow.campaign.fit_case)."""

import sys

from drumflow.campaign import fit_case
from drumflow_base.io import write_json

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
p = snakemake.params
record = fit_case(snakemake.input.profiles, omega=p.omega, wall_margin=p.wall_margin, form=p.form,
                  restitution=p.restitution, series=p.series)
write_json(snakemake.output.fit, record)
print(f"{snakemake.wildcards.case}: {record['status']} {record['reason'] or ''}", file=sys.stderr)
