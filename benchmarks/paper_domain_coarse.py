"""Coarse-grain a run folder as config/paper_domain.yaml does: its profiles, the two analysis variants and the stress.

Usage: .venv/bin/python benchmarks/paper_domain_coarse.py RUNDIR OUTDIR (writes profiles, gaussian_kernel,
mean_surface and stress, each .csv with its .json sidecar).
"""
import sys
from pathlib import Path

from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps
from postproc.stress import coarse_grain_run_stress, write_stress_profile

run, out = Path(sys.argv[1]), Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)
base = {"strip_half_width": 5.0, "kernel": "heaviside", "kernel_width": 0.5, "z_top": 0.0}
geometry = DrumGeometry.from_scene(run / "scene.json")
for name, extra in (("profiles", {}), ("gaussian_kernel", {"kernel": "gaussian"}), ("mean_surface", {"surface_reference": "mean"})):
    profile = coarse_grain_dumps([run / "dumps"], geometry, ProfileSettings(**{**base, **extra}))
    profile.write(out / f"{name}.csv")
    print(name, profile.theta_deg, profile.metadata["frames_used"], profile.metadata.get("steady"), file=sys.stderr)
profile, stress = coarse_grain_run_stress(run / "scene.json", run / "dumps", ProfileSettings(**base))
write_stress_profile(profile, stress, out / "stress.csv")
print("stress", stress.metadata["frames_used"], file=sys.stderr)
