"""Glue: the campaign figures and parameter table of the report (drumflow.report)."""

import sys

from drumflow import report

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
report.plot_flow_angle(snakemake.input.campaign, snakemake.output.theta)
report.plot_thickness(snakemake.input.campaign, snakemake.output.thickness)
report.parameter_table(snakemake.input.campaign, snakemake.output.parameters)
