"""Glue: depth profiles and stress of one run from its atom and contact dumps (postproc.stress.coarse_grain_stress)."""

import sys
from pathlib import Path

from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings
from postproc.stress import (
    coarse_grain_stress,
    density_from_scene,
    friction_from_scene,
    layout_from_scene,
    write_stress_profile,
)

sys.stderr = open(snakemake.log[0], "w")  # noqa: SIM115 - the log lives as long as the job
scene = snakemake.input.scene
dumps = Path(snakemake.input.diagnostics).parent / "dumps"  # not a declared output: see run_liggghts
pair_friction, wall_friction = friction_from_scene(scene)
profile, stress = coarse_grain_stress([dumps], None, DrumGeometry.from_scene(scene), density_si=density_from_scene(scene),
                                      settings=ProfileSettings(**snakemake.params.settings),
                                      layout=layout_from_scene(scene), pair_friction=pair_friction,
                                      wall_friction=wall_friction)
write_stress_profile(profile, stress, snakemake.output.profiles)
balance = stress.metadata["momentum_balance"]
print(f"{dumps}: theta {profile.theta_deg:.2f} deg, {stress.metadata['frames_used']} contact frames,"
      f" {stress.metadata['contacts_per_frame']:.0f} contacts a frame; momentum balance {balance}", file=sys.stderr)
