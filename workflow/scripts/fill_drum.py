"""Glue: run the fill that several cases share, once, on the job's threads as MPI ranks (dem_cases.fills.run_fill).

The rendered deck of the group's first case is copied into the fill's folder
and only its fill runs; progress goes both to the terminal and to the log.
"""

import sys
from pathlib import Path

from dem_cases.deck import stage_run_folder
from dem_cases.fills import run_fill
from drumflow_base.io import Tee

with open(snakemake.log[0], "a") as log:
    fill_dir = stage_run_folder(Path(snakemake.input.scene).parent, Path(snakemake.output.fill).parent)
    run_fill(fill_dir, nprocs=snakemake.threads, progress_stream=Tee(sys.stderr, log))
