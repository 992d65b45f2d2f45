"""Glue: depth profiles and stress of one run from its atom and contact dumps (postproc.stress.coarse_grain_run_stress)."""

import sys
from pathlib import Path

from postproc.profiles import ProfileSettings
from postproc.stress import coarse_grain_run_stress, write_stress_profile

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
dumps = Path(snakemake.input.diagnostics).parent / "dumps"  # not a declared output: see run_liggghts
profile, stress = coarse_grain_run_stress(snakemake.input.scene, dumps, ProfileSettings(**snakemake.params.settings))
write_stress_profile(profile, stress, snakemake.output.profiles)
balance = stress.metadata["momentum_balance"]
print(f"{dumps}: theta {profile.theta_deg:.2f} deg, {stress.metadata['frames_used']} contact frames,"
      f" {stress.metadata['contacts_per_frame']:.0f} contacts a frame; momentum balance {balance}", file=sys.stderr)
