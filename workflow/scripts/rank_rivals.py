"""Glue: the case table of the cases with stress, then the rivals ranked and drawn (drumflow.campaign.rivals, drumflow.report.rival_figures)."""

import os
import sys

from drumflow.campaign.judge import write_case_table
from drumflow.campaign.rivals import rank_campaign_file
from drumflow.report import rival_figures

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
out = snakemake.output
outdir = os.path.dirname(out.comparison)
rows = [{**case, "profiles": os.path.relpath(path, outdir)}
        for case, path in zip(snakemake.params.cases, snakemake.input.profiles, strict=True)]
write_case_table(out.cases, rows)
rankings = rank_campaign_file(out.cases, outdir, wall_margin=snakemake.params.wall_margin)
rival_figures.comparison_table(rankings, out.table)
rival_figures.plot_rival_profiles(rankings, out.profiles)
rival_figures.plot_mu_of_I(rankings, out.mu_of_I)
rival_figures.plot_wall_share(rankings, out.wall_share)
for ranking in rankings:
    scores = ranking.reason or {s.model: round(s.aic, 1) for s in ranking.comparison["scores"]}
    print(f"{ranking.case}: {scores}", file=sys.stderr)
