"""Glue: the campaign figures and tables of the report, and its front page's verdict table (drumflow.report.campaign_figures)."""

import sys

from drumflow.report import campaign_figures as report

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
report.plot_flow_angle(snakemake.input.campaign, snakemake.output.theta)
report.plot_thickness(snakemake.input.campaign, snakemake.output.thickness)
report.parameter_table(snakemake.input.campaign, snakemake.output.parameters)
report.verdict_table(snakemake.input.campaign, snakemake.output.verdicts)
report.verdict_landing(snakemake.input.verdicts, snakemake.output.landing)
report.reference_table(snakemake.input.campaign, snakemake.output.reference)
