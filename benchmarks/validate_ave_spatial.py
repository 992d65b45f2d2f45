"""Validate postproc's profiles against LIGGGHTS' own ``fix ave/spatial`` on one real run.

The run is drumflow's default drum (H = 20 d, W = 2.33 d, about 1400
grains, Omega = 0.025 sqrt(g/d)) with dumps every 1 sqrt(d/g), rendered by
``python -m dem_cases render``. Two lines are added to the rendered
``rotate.lmp`` before it runs: a binary dump of the same columns, and

    fix cells all ave/spatial N 20 20N x lower D/2 y lower D/2 vx vy density/number norm all ave one

with N the dump interval: LIGGGHTS bins the grain centres into 0.5 d x
0.5 d cells of the cross-section on exactly the steps that are dumped, and
writes a block average every 20 frames.

Four comparisons, written to ``benchmarks/results/postproc_ave_spatial.json``
and the profile table ``postproc_ave_spatial.csv`` (the default profile of
the run goes to ``postproc_default_profile.csv``):

1. *Reading*: the dumps, binned into the same cells by this script, against
   ave/spatial's counts and velocities (should agree to dump precision; it
   checks that the frames, box shift and units line up).
2. *Profiles*: ``postproc`` nu(z) and v_x(z) (heaviside, 0.5 d, a = 3 d,
   fixed mean-surface frame) against the same profiles built from the
   ave/spatial cells: cells whose centres fall in the strip and depth bin,
   nu = count x grain volume / (cell area x W), v_x = count-weighted mean of
   the cells' velocity along e_x. The difference measures the two
   coarse-grainings (exact sphere volumes versus centres in 0.5 d cells).
3. The same with postproc's default per-frame surface frame.
4. The text dumps through MDAnalysis against the binary dumps through numpy:
   the same profiles.

Usage::

    python benchmarks/validate_ave_spatial.py            # run (about 2 min) if needed, then compare
    python benchmarks/validate_ave_spatial.py --rerun    # run LIGGGHTS again
    python benchmarks/validate_ave_spatial.py --smoke [--workdir DIR] [--output-dir DIR]   # seconds
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path
from drumflow_base.run_record import read_scene
from postproc.dumps import expand_dump_paths, read_dumps, scan_dumps
from postproc.geometry import DrumGeometry, FreeSurface
from postproc.profiles import ProfileSettings, coarse_grain

ROOT = Path(__file__).resolve().parents[1]
RUN_ROOT = ROOT / "runs" / "postproc_ave_spatial"
RESULTS = ROOT / "benchmarks" / "results"
BLOCK_FRAMES = 20
CELL = 0.5  # grain diameters

SCENE = """\
# The default drum, dumped every 1 sqrt(d/g), for validating postproc.
drum:
  radius: 20.0
  thickness: 2.33
  fill_fraction: 0.5
  omega: 0.025
  end_walls: rotating
grains:
  diameter_m: 0.003
  density_kg_m3: 7800.0
  youngs_modulus_pa: 5.0e6
  poisson_ratio: 0.3
  restitution: 0.6
friction:
  particle_particle: 0.4
  particle_drum: 0.8
  particle_end_wall: 0.3
numerics:
  timestep_fraction: 0.06
  dump_interval: {seconds: 0.0175}
phases:
  fill: {seconds: 1.0}
  transient: {seconds: 1.6}
  average: {seconds: 2.6}
seed: 1
"""


SMOKE_SCENE = """\
# --smoke: the smoke drum made smaller (H = 7 d, W = 2.33 d, about 170 grains) at a third of the steps,
# dumped every 0.57 sqrt(d/g) over a 0.8 s average: four ave/spatial blocks in seconds of LIGGGHTS.
drum:
  radius: 7.0
  thickness: 2.33
  fill_fraction: 0.5
  omega: 0.03
  end_walls: rotating
grains:
  diameter_m: 0.003
  density_kg_m3: 7800.0
  youngs_modulus_pa: 5.0e+6
  poisson_ratio: 0.3
  restitution: 0.6
friction:
  particle_particle: 0.4
  particle_drum: 0.8
  particle_end_wall: 0.3
numerics:
  timestep_fraction: 0.18
  dump_interval: {seconds: 0.01}
phases:
  fill: {seconds: 0.8}
  transient: {seconds: 0.2}
  average: {seconds: 0.8}
seed: 1
"""


def render_and_run(rundir: Path, scene_text: str = SCENE) -> float:
    """Render the scene with dem_cases, add the binary dump and ave/spatial, run; return the wall time in s."""
    rundir.parent.mkdir(parents=True, exist_ok=True)
    scene = rundir.parent / "scene.yaml"
    scene.write_text(scene_text)
    python = sys.executable
    subprocess.run([python, "-m", "dem_cases", "render", str(scene), "-o", str(rundir)], check=True, cwd=ROOT)
    scene = read_scene(rundir, require=("dump_every_steps", "grain_diameter_si", "dump_columns"))
    every, d = scene.dump_every_steps, scene.grain_diameter_si
    rotate = rundir / "rotate.lmp"
    lines = rotate.read_text().splitlines()
    run_at = next(i for i, line in enumerate(lines) if line.startswith("run "))
    columns = " ".join(scene.dump_columns)
    extra = [
        "# postproc validation: a binary dump of the same frames, and LIGGGHTS' own cell averages",
        f"dump frames_bin all custom {every} dumps/drum.*.bin {columns}",
        "dump_modify frames_bin sort id pad 10",
        f"fix cells all ave/spatial {every} {BLOCK_FRAMES} {every * BLOCK_FRAMES} "
        f"x lower {CELL * d:.6g} y lower {CELL * d:.6g} vx vy density/number norm all ave one file ave_spatial.txt",
    ]
    rotate.write_text("\n".join(lines[:run_at] + extra + lines[run_at:]) + "\n")
    start = time.perf_counter()
    subprocess.run([python, "-m", "dem_cases", "run", str(rundir), "--fresh"], check=True, cwd=ROOT)
    wall = time.perf_counter() - start
    (rundir / "wall_time_s.txt").write_text(f"{wall:.3f}\n")
    return wall


def read_ave_spatial(path: Path) -> list[tuple[int, pd.DataFrame]]:
    """Blocks of a 2-d ``fix ave/spatial`` file: (step, table of x, y, count, vx, vy, density)."""
    blocks = []
    with open(path) as handle:
        lines = [ln for ln in handle if not ln.startswith("#")]
    i = 0
    while i < len(lines):
        step, nbins = (int(v) for v in lines[i].split()[:2])
        table = np.loadtxt(lines[i + 1 : i + 1 + nbins])
        frame = pd.DataFrame(table[:, 1:7], columns=["x", "y", "count", "vx", "vy", "density"])
        blocks.append((step, frame))
        i += 1 + nbins
    return blocks


def cell_profiles(cells: pd.DataFrame, surface, geometry, edges, half_width, thickness):
    """nu(z) and v_x(z) in the strip from cell averages (count-weighted)."""
    d = geometry.grain_diameter_si
    X = (cells["x"].to_numpy() - geometry.axis_point_si[0]) / d
    Y = (cells["y"].to_numpy() - geometry.axis_point_si[1]) / d
    x, z = surface.coordinates(X, Y)
    count = cells["count"].to_numpy()
    v_unit = geometry.velocity_unit_si
    vx, _ = surface.components(cells["vx"].to_numpy() / v_unit, cells["vy"].to_numpy() / v_unit)
    inside = np.abs(x) <= half_width
    idx = np.digitize(z, edges) - 1
    n = edges.size - 1
    ok = inside & (idx >= 0) & (idx < n)
    volume = math.pi / 6.0
    cells_per_bin = np.bincount(idx[ok], minlength=n)
    counts = np.bincount(idx[ok], count[ok], minlength=n)
    momentum = np.bincount(idx[ok], (count * vx)[ok], minlength=n)
    area = CELL * CELL
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = counts * volume / (cells_per_bin * area * thickness)
        v = momentum / counts
    return nu, v, cells_per_bin


def _block_window(blocks, steps, every, start_step):
    """The ave/spatial blocks wholly inside the averaging window, and the frame range they cover."""
    first_sample = [s - (BLOCK_FRAMES - 1) * every for s, _ in blocks]
    used = [(s, b) for (s, b), f in zip(blocks, first_sample) if f >= start_step and s <= steps[-1]]
    first = int(np.searchsorted(steps, used[0][0] - (BLOCK_FRAMES - 1) * every))
    last = int(np.searchsorted(steps, used[-1][0])) + 1
    return used, first, last


def check_reading(frames, used_blocks, every, box_lo, d):
    """Bin the dumps' grain centres into ave/spatial's cells, frame by frame, and compare."""
    worst_count = worst_vx = 0.0
    for step, cells in used_blocks:
        members = [f for f in frames if step - (BLOCK_FRAMES - 1) * every <= f.step <= step]
        nx, ny = np.unique(cells["x"]).size, np.unique(cells["y"]).size
        count = np.zeros(nx * ny)
        mom = np.zeros(nx * ny)
        for f in members:
            ix = np.floor((f.positions_si[:, 0] - box_lo[0]) / (CELL * d)).astype(int)
            iy = np.floor((f.positions_si[:, 1] - box_lo[1]) / (CELL * d)).astype(int)
            key = ix * ny + iy  # LIGGGHTS numbers the bins of "x ... y ..." with y fastest
            count += np.bincount(key, minlength=nx * ny)[: nx * ny]
            mom += np.bincount(key, f.velocities_si[:, 0], minlength=nx * ny)[: nx * ny]
        occupied = count > 0
        mean_count = count / len(members)
        vx = np.where(occupied, mom / np.where(occupied, count, 1.0), 0.0)
        worst_count = max(worst_count, float(np.max(np.abs(mean_count - cells["count"].to_numpy()))))
        worst_vx = max(worst_vx, float(np.max(np.abs(vx - cells["vx"].to_numpy())[occupied])))
    return worst_count, worst_vx


def average_blocks(used_blocks) -> pd.DataFrame:
    """The blocks' cells averaged: counts arithmetically, velocities count-weighted."""
    count = np.sum([b["count"].to_numpy() for _, b in used_blocks], axis=0)
    mom_x = np.sum([(b["count"] * b["vx"]).to_numpy() for _, b in used_blocks], axis=0)
    mom_y = np.sum([(b["count"] * b["vy"]).to_numpy() for _, b in used_blocks], axis=0)
    safe = np.where(count > 0, count, 1.0)
    return pd.DataFrame(
        {
            "x": used_blocks[0][1]["x"],
            "y": used_blocks[0][1]["y"],
            "count": count / len(used_blocks),
            "vx": np.where(count > 0, mom_x / safe, 0.0),
            "vy": np.where(count > 0, mom_y / safe, 0.0),
        }
    )


def compare(prof, cells, geometry, thickness):
    """postproc's profile against the cells mapped onto its strip and bins."""
    md = prof.metadata
    slope = math.radians(md["theta_deg"]) * (1 if md["rotation_sense"] == "counter-clockwise" else -1)
    surface = FreeSurface.from_angle(slope, md["surface_offset"])
    nu_ave, v_ave, ncells = cell_profiles(cells, surface, geometry, prof.bin_edges, md["strip_half_width"], thickness)
    z = prof.z
    ok = ncells > 0
    interior = ok & (z > -(md["drum_radius"] - 2.0)) & (z < -1.0)
    layer = ok & (z > -6.0) & (z < -0.5)
    dnu = prof.volume_fraction - nu_ave
    dv = prof.velocity - v_ave
    stats = {
        "nu_rms_difference_bed": float(np.sqrt(np.mean(dnu[interior] ** 2))),
        "nu_max_abs_difference_bed": float(np.max(np.abs(dnu[interior]))),
        "nu_mean_difference_bed": float(np.mean(dnu[interior])),
        "nu_median_err_bed": float(np.median(prof.volume_fraction_err[interior])),
        "vx_rms_difference_bed": float(np.sqrt(np.mean(dv[interior] ** 2))),
        "vx_max_abs_difference_bed": float(np.max(np.abs(dv[interior]))),
        "vx_rms_difference_layer": float(np.sqrt(np.mean(dv[layer] ** 2))),
        "vx_max_abs_difference_layer": float(np.max(np.abs(dv[layer]))),
        "vx_median_err_layer": float(np.median(prof.velocity_err[layer])),
        "vx_max_relative_difference_layer": float(np.max(np.abs(dv[layer]) / np.abs(v_ave[layer]).clip(0.05))),
        "rows_compared": int(np.count_nonzero(interior)),
    }
    table = pd.DataFrame(
        {
            "z": z,
            "volume_fraction": prof.volume_fraction,
            "volume_fraction_err": prof.volume_fraction_err,
            "volume_fraction_ave_spatial": nu_ave,
            "velocity": prof.velocity,
            "velocity_err": prof.velocity_err,
            "velocity_ave_spatial": v_ave,
            "cells": ncells,
        }
    )
    return stats, table


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rerun", action="store_true", help="run LIGGGHTS again")
    parser.add_argument("--smoke", action="store_true",
                        help="the smoke drum for seconds instead (SMOKE_SCENE), run afresh; writes only into the"
                             " --workdir and --output-dir given")
    parser.add_argument("--workdir", type=Path,
                        help="the run goes to WORKDIR/case (default runs/postproc_ave_spatial; with --smoke a"
                             " temporary folder)")
    parser.add_argument("--output-dir", type=Path,
                        help="for the JSON and the profile tables (default benchmarks/results; with --smoke a"
                             " temporary folder)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="drumflow-ave-spatial-") as tmp:
        if args.smoke:
            workdir, output_dir = args.workdir or Path(tmp) / "run", args.output_dir or Path(tmp) / "results"
        else:
            workdir, output_dir = args.workdir or RUN_ROOT, args.output_dir or RESULTS
        check_output_path(output_dir / "postproc_ave_spatial.json")
        return validate(workdir / "case", output_dir, rerun=args.rerun or args.smoke,
                        scene_text=SMOKE_SCENE if args.smoke else SCENE, kept=args.output_dir is not None
                        or not args.smoke)


def validate(rundir: Path, output_dir: Path, *, rerun: bool, scene_text: str, kept: bool) -> int:
    """Run the case in `rundir` if asked or not yet done, make the four comparisons, write them to `output_dir`."""
    if rerun or not (rundir / "diagnostics.json").exists():
        wall = render_and_run(rundir, scene_text)
    else:
        wall = float((rundir / "wall_time_s.txt").read_text())
    geometry = DrumGeometry.from_scene(rundir / "scene.json")
    every = read_scene(rundir, require=("dump_every_steps",)).dump_every_steps
    thickness = geometry.thickness
    d = geometry.grain_diameter_si
    blocks = read_ave_spatial(rundir / "ave_spatial.txt")
    files = expand_dump_paths([rundir / "dumps"], prefer="binary")
    headers = scan_dumps(files, geometry.dump_columns)
    steps = np.array([h.step for h in headers])
    frames = list(read_dumps(files, reader="binary", columns=geometry.dump_columns, headers=headers))

    # The automatic window, and the ave/spatial blocks wholly inside it.
    auto = coarse_grain(frames, geometry, ProfileSettings())
    used_blocks, first, last = _block_window(blocks, steps, every, auto.metadata["step_start"])

    # 1. Reading.
    worst_count, worst_vx = check_reading(frames, used_blocks, every, headers[0].box_lo_si, d)
    reading = {
        "blocks": len(used_blocks),
        "frames": last - first,
        "max_abs_count_difference": worst_count,
        "max_abs_vx_difference_si": worst_vx,
        "max_abs_vx_difference": worst_vx / geometry.velocity_unit_si,
    }

    # 2 and 3. Profiles over exactly the frames of those blocks.
    cells = average_blocks(used_blocks)
    results, tables = {}, []
    for reference in ("mean", "frame"):
        settings = ProfileSettings(surface_reference=reference, start_frame=first, stop_frame=last)
        prof = coarse_grain(frames, geometry, settings)
        stats, table = compare(prof, cells, geometry, thickness)
        results[reference] = stats
        table.insert(0, "surface_reference", reference)
        tables.append(table)

    # 4. The MDAnalysis text path on the same run gives the binary path's profiles.
    text_files = expand_dump_paths([rundir / "dumps"], prefer="text")
    start = time.perf_counter()
    text_profile = coarse_grain(read_dumps(text_files, reader="mdanalysis"), geometry, ProfileSettings())
    text_seconds = time.perf_counter() - start
    same = {
        "window_equal": all(
            text_profile.metadata["window"][k] == auto.metadata["window"][k] for k in ("start_frame", "stop_frame", "n_blocks")
        ),
        "max_abs_frame_theta_difference_deg": float(
            np.max(np.abs(np.asarray(text_profile.time_series["theta_deg"]) - np.asarray(auto.time_series["theta_deg"])))
        ),
        "max_abs_velocity_difference": float(np.max(np.abs(text_profile.velocity - auto.velocity))),
        "max_abs_velocity_rel_difference": float(np.max(np.abs(text_profile.velocity_rel - auto.velocity_rel))),
        "max_abs_volume_fraction_difference": float(np.max(np.abs(text_profile.volume_fraction - auto.volume_fraction))),
        "theta_difference_deg": float(text_profile.metadata["theta_deg"] - auto.metadata["theta_deg"]),
        "mdanalysis_seconds": text_seconds,
    }

    output_dir.mkdir(parents=True, exist_ok=True)
    md = auto.metadata
    summary = {
        "command": "python benchmarks/validate_ave_spatial.py" + (" --smoke" if scene_text == SMOKE_SCENE else ""),
        "run": str(rundir.relative_to(ROOT)) if rundir.is_relative_to(ROOT) else str(rundir),
        "scene": "default drum (H = 20 d, W = 2.33 d, Omega = 0.025), dumps every 1 sqrt(d/g)" if scene_text == SCENE
        else "smaller smoke drum (H = 7 d, W = 2.33 d, Omega = 0.03), dumps every 0.57 sqrt(d/g)",
        "particles": headers[0].natoms,
        "frames": len(headers),
        "dem_wall_time_s": wall,
        "automatic_window": md["window"],
        "t_start": md["t_start"],
        "theta_deg": md["theta_deg"],
        "theta_err_deg": md["theta_err_deg"],
        "bed_omega": md["bed_omega"],
        "bed_omega_err": md["bed_omega_err"],
        "omega": md["omega"],
        "bed_lag": md["bed_lag"],
        "noise_floor": md["noise_floor"],
        "noise_floor_statistical": md["noise_floor_statistical"],
        "noise_floor_systematic": md["noise_floor_systematic"],
        "noise_floor_depth": md["noise_floor_depth"],
        "reading": reading,
        "profiles_vs_ave_spatial": results,
        "mdanalysis_text_vs_binary": same,
        "cell_size": CELL,
        "block_frames": BLOCK_FRAMES,
    }
    (output_dir / "postproc_ave_spatial.json").write_text(json.dumps(summary, indent=2) + "\n")
    pd.concat(tables).to_csv(output_dir / "postproc_ave_spatial.csv", index=False, float_format="%.6g")
    auto.to_dataframe().to_csv(output_dir / "postproc_default_profile.csv", index=False, float_format="%.6g")
    print(json.dumps(summary, indent=2))
    if not kept:
        print("nothing kept (--smoke without --output-dir)")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
