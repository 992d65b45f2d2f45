"""Glue: render one case's LIGGGHTS deck (dem_cases.deck.render_deck)."""

import sys
from pathlib import Path

from dem_cases.deck import render_deck
from drumflow.campaign import case_scene

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
scene = case_scene(snakemake.input.scene, snakemake.params.overrides, name=snakemake.wildcards.case)
render_deck(scene, Path(snakemake.output.scene).parent, dump_format=snakemake.params.dump_format)
print(f"rendered {snakemake.wildcards.case} from {snakemake.input.scene}", file=sys.stderr)
