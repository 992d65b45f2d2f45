"""Glue: the drum's last frame, grains coloured by speed (python -m postproc snapshot)."""

import sys
from contextlib import redirect_stdout
from pathlib import Path

from postproc.cli import main

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
dumps = Path(snakemake.input.diagnostics).parent / "dumps"  # not a declared output: see run_liggghts
with redirect_stdout(sys.stderr):
    main(["snapshot", str(dumps), "-o", snakemake.output.picture, "--scene", snakemake.input.scene,
          "--strip-half-width", str(snakemake.params.strip_half_width)])
