"""How the strip half-width a and the kernel width w trade layering against resolution.

In a thin drum (W = 2.33 d) monodisperse grains order in layers about one
diameter apart, parallel to the walls, so a finely binned nu(z) oscillates.
On the run of ``benchmarks/validate_ave_spatial.py`` this measures, for
each (kernel, w, a):

* ``nu_oscillation``: RMS of nu(z) minus its 2 d running mean in the bed
  (-H + 3 < z < -6), the layering that the kernel lets through (plus the
  statistical noise, ``nu_err``), and ``nu_oscillation_wall`` the same in the
  3 d next to the drum wall, where the grains layer against the wall;
* ``nu_err`` and ``velocity_rel_err``: median block errors in the bed;
* ``surface_width``: the depth over which nu rises from 10% to 90% of its
  value 2 d below the surface (resolution at the interface);
* ``creep_length``: the decay length of velocity_rel fitted between the
  base of the flowing layer and the floor (from 1 d below the depth where
  velocity_rel falls to 0.1 of its surface value, down to where it reaches
  3 x the noise floor, above the floor's depth), and the decades it spans;
* ``velocity_rel_surface``: velocity_rel in the row just below the surface.

Results: ``benchmarks/results/postproc_kernel_tradeoff.csv`` (``-o`` to change
it). ``--run`` measures another run folder with binary dumps; a small one
takes seconds.

Usage::

    python benchmarks/postproc_kernel_tradeoff.py [--run RUNDIR] [-o CSV]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path
from postproc.dumps import expand_dump_paths, read_dumps
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "runs" / "postproc_ave_spatial" / "case"
OUTPUT = ROOT / "benchmarks" / "results" / "postproc_kernel_tradeoff.csv"
CASES = [
    ("heaviside", 0.25, 3.0),
    ("heaviside", 0.5, 3.0),
    ("heaviside", 1.0, 3.0),
    ("gaussian", 0.25, 3.0),
    ("gaussian", 0.5, 3.0),
    ("heaviside", 0.5, 1.0),
    ("heaviside", 0.5, 2.0),
    ("heaviside", 0.5, 5.0),
    ("heaviside", 0.5, 8.0),
]


def measure(profile) -> dict:
    z = profile.z
    nu = profile.volume_fraction
    md = profile.metadata
    dz = md["bin_spacing"]
    bed = (z > -md["drum_radius"] + 3.0) & (z < -6.0)
    k = max(1, int(round(2.0 / dz)))
    smooth = np.convolve(nu, np.ones(k) / k, mode="same")
    oscillation = float(np.sqrt(np.mean((nu - smooth)[bed] ** 2)))
    wall = (z > -md["drum_radius"] - md["surface_offset"] + 1.0) & (z < -md["drum_radius"] + 4.0)
    oscillation_wall = float(np.sqrt(np.mean((nu - smooth)[wall] ** 2)))
    ref = float(np.interp(-2.0, z, nu))
    above = z > -4.0
    z_up, nu_up = z[above], nu[above]
    z10 = float(np.interp(0.1 * ref, nu_up[::-1], z_up[::-1]))
    z90 = float(np.interp(0.9 * ref, nu_up[::-1], z_up[::-1]))
    v = profile.velocity_rel
    surface_v = float(v[np.searchsorted(z, 0.0) - 1])
    base = z[(v < 0.1 * surface_v) & (z < 0)].max() - 1.0
    floor = md["noise_floor"]
    fit = (z < base) & (z > md["noise_floor_depth"]) & (v > 3.0 * floor)
    if np.count_nonzero(fit) >= 3:
        slope = np.polyfit(z[fit], np.log(v[fit]), 1)[0]
        creep = float(1.0 / slope)
        decades = float(np.log10(v[fit].max() / v[fit].min()))
    else:
        creep = decades = float("nan")
    return {
        "nu_oscillation": oscillation,
        "nu_oscillation_wall": oscillation_wall,
        "nu_err": float(np.median(profile.volume_fraction_err[bed])),
        "velocity_rel_err": float(np.median(profile.velocity_rel_err[bed])),
        "surface_width": z10 - z90 if z10 > z90 else z90 - z10,
        "creep_length": creep,
        "creep_fit_decades": decades,
        "velocity_rel_surface": surface_v,
        "noise_floor": floor,
        "theta_deg": md["theta_deg"],
    }


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=RUN, help="a run folder with binary dumps/ and scene.json"
                        " (default: benchmarks/validate_ave_spatial.py's)")
    parser.add_argument("-o", "--output", type=Path, default=OUTPUT, help="the table (default %(default)s)")
    args = parser.parse_args(argv)
    if not (args.run / "scene.json").exists():
        print(f"no run at {args.run}: run benchmarks/validate_ave_spatial.py first", file=sys.stderr)
        return 2
    check_output_path(args.output)
    geometry = DrumGeometry.from_scene(args.run)
    frames = list(read_dumps(expand_dump_paths([args.run / "dumps"], prefer="binary"), reader="binary",
                             columns=geometry.dump_columns))
    rows = []
    for kernel, width, half_width in CASES:
        settings = ProfileSettings(kernel=kernel, kernel_width=width, strip_half_width=half_width, spacing=0.25)
        profile = coarse_grain(frames, geometry, settings)
        rows.append({"kernel": kernel, "kernel_width": width, "strip_half_width": half_width, **measure(profile)})
    table = pd.DataFrame(rows)
    with atomic_open(args.output) as handle:
        table.to_csv(handle, index=False, float_format="%.4g")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
