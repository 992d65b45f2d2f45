"""Glue: the drum's last frame, grains coloured by speed (drumflow.report.draw_drum)."""

import sys
from pathlib import Path

from drumflow.report import draw_drum

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
dumps = Path(snakemake.input.diagnostics).parent / "dumps"  # not a declared output: see run_liggghts
draw_drum(dumps, snakemake.input.scene, snakemake.output.picture, case=snakemake.wildcards.case)
