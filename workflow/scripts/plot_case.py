"""Glue: the per-case figures and diagnostics table of the report (drumflow.report.case_figures)."""

import sys

from drumflow.report import case_figures as report

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
i, o, case = snakemake.input, snakemake.output, snakemake.wildcards.case
report.plot_velocity_profile(i.profiles, i.fit, o.velocity, case=case)
report.plot_fields(i.profiles, i.fit, o.fields, case=case)
report.plot_diagnostics(i.diagnostics, i.sidecar, i.scene, o.series, case=case)
report.diagnostics_table(i.diagnostics, i.sidecar, i.fit, o.diagnostics, case=case)
