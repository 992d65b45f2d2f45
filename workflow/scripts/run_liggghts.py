"""Glue: run, or resume, one case in LIGGGHTS on the job's threads as MPI ranks.

Progress (percentage done, time left) goes both to the terminal and to the log,
and so does each check of a run that averages until its errors are met.
"""

import sys
from pathlib import Path

from dem_cases.branches import branch_from_case
from dem_cases.deck import stage_run_folder
from dem_cases.fills import branch_from_fill
from dem_cases.runner import run_case
from drumflow.campaign.stopping import ErrorTarget
from drumflow_base.io import Tee

with open(snakemake.log[0], "a") as log:
    run_dir = stage_run_folder(Path(snakemake.input.scene).parent, Path(snakemake.output.diagnostics).parent)
    if snakemake.input.get("fill"):  # a case that shares its fill (dem.share_fills) starts from its restart
        branch_from_fill(Path(snakemake.input.fill).parent, run_dir, progress_stream=Tee(sys.stderr, log))
    if snakemake.input.get("parent"):  # a branched transient: from the flowing bed of a finished case
        branch_from_case(Path(snakemake.input.parent).parent, run_dir, nprocs=snakemake.threads,
                         progress_stream=Tee(sys.stderr, log))
    # A scene with phases.average.until_error stops averaging once the profile the
    # workflow will measure (the config's coarse-graining and fit settings) has the
    # errors asked for. Read from the config, not params: a new kernel must not rerun the DEM.
    check = ErrorTarget.for_run(run_dir, snakemake.config["coarse_grain"], snakemake.config["fit"])
    run_case(run_dir, nprocs=snakemake.threads, progress_stream=Tee(sys.stderr, log), stop_check=check)
