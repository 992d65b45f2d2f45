"""Glue: depth profiles of one run (postproc.profiles.coarse_grain_dumps)."""

import sys
from pathlib import Path

from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
dumps = Path(snakemake.input.diagnostics).parent / "dumps"  # not a declared output: see run_liggghts
geometry = DrumGeometry.from_scene(snakemake.input.scene)
profile = coarse_grain_dumps([dumps], geometry, ProfileSettings(**snakemake.params.settings))
profile.write(snakemake.output.profiles)
print(f"{dumps}: theta {profile.theta_deg:.2f} deg, {profile.metadata['frames_used']} frames", file=sys.stderr)
