"""Glue: the theory curves of the paper's Fig. 2 (python -m model paper-figure)."""

import sys
from contextlib import redirect_stdout

from model.cli import main

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
with redirect_stdout(sys.stderr):
    main(["paper-figure", "-o", snakemake.output.figure])
