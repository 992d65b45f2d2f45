"""The DEM runs behind benchmarks/results/rivals/: contact lists on, their cost, and the stress profiles.

Runs the default drum (H = 20 d, W = 2.33 d, about 1400 grains, rotating
frictional end walls) with ``output: {contacts: true}`` at
Omega = 0.01, 0.02 and 0.04 sqrt(g/d), one case at a time, and once more at
Omega = 0.02 without contacts for the cost of the option. For the runs at
0.01 and 0.04 two lines are added to the rendered ``rotate.lmp`` before the
averaging phase's run, for the cross-check against LIGGGHTS' own per-atom
stress::

    compute atom_stress all stress/atom
    dump atom_stress_dump all custom N dumps/atom_stress.*.stress id c_atom_stress[1] ... c_atom_stress[6]

Writes into ``benchmarks/results/rivals/``:

``profiles/<case>.csv`` (+ ``.json``)
    The profile CSV of :mod:`postproc` (heaviside 0.5 d, a = 3 d, per-frame
    surfaces, z_top = 2 d) with the stress columns of
    :data:`postproc.stress.STRESS_COLUMNS` appended, and its sidecar with a
    ``stress`` block (momentum balance, wall share).
``contact_cost.csv``
    Wall and CPU time with and without the contact lists on the same run,
    and the disk per frame of each kind of dump.
``stress_atom_check.csv``
    Per depth bin, the contact stress of the contact lists (branch vectors
    spread across the bins) against LIGGGHTS' ``compute stress/atom`` binned
    by grain centre, with the whole-drum sums that must agree exactly.
``campaign.csv``
    The three cases in the ``judge`` input format (case, profiles, omega,
    H), the input of ``benchmarks/rivals.py``.

Usage::

    .venv/bin/python benchmarks/rivals_runs.py            # run what is missing (about 4 x 2-3 min), then analyse
    .venv/bin/python benchmarks/rivals_runs.py --analyse  # only the analysis of finished runs
    .venv/bin/python benchmarks/rivals_runs.py --smoke [--output-dir DIR]  # the smoke drum: every step, in seconds

The runs go to ``runs/rivals/<case>/`` (not tracked).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path
from drumflow_base.run_record import children_cpu_s, read_diagnostics, read_scene
from postproc.contacts import read_contacts
from postproc.dumps import expand_dump_paths, read_dumps, scan_dumps
from postproc.geometry import DrumGeometry, strip_sampled_width
from postproc.kernels import make_kernel, spread_to_bins
from postproc.profiles import ProfileSettings
from postproc.stress import (
    coarse_grain_stress_frames,
    density_from_scene,
    friction_from_scene,
    layout_from_scene,
    write_stress_profile,
)

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "runs" / "rivals"
RESULTS = ROOT / "benchmarks" / "results" / "rivals"
SCENE = ROOT / "dem_cases" / "scenes" / "default.yaml"
CASES = {  # name: (omega, contacts, stress/atom)
    "h20_omega0.01": (0.01, True, True),
    "h20_omega0.02": (0.02, True, False),
    "h20_omega0.04": (0.04, True, True),
    "h20_omega0.02_nocontacts": (0.02, False, False),
}
SETTINGS = ProfileSettings(z_top=2.0)


@dataclass(frozen=True)
class Setup:
    """Where the runs and the results go, the scene the cases vary, the cases, and the two the cost compares."""

    runs: Path = RUNS
    results: Path = RESULTS
    scene: Path = SCENE
    cases: dict = field(default_factory=lambda: dict(CASES))
    changes: dict = field(default_factory=dict)
    """Blocks of the scene updated before each case's own changes (--smoke's time step and phases)."""
    cost_pair: tuple[str, str] = ("h20_omega0.02", "h20_omega0.02_nocontacts")


SMOKE_CASES = {"h6_omega0.02": (0.02, True, True), "h6_omega0.02_nocontacts": (0.02, False, False)}
SMOKE_CHANGES = {"drum": {"radius": 6.0},
                 "numerics": {"timestep_fraction": 0.18, "dump_interval": {"seconds": 0.02}},
                 "phases": {"transient": {"seconds": 0.2}, "average": {"seconds": 0.4}}}
"""--smoke: the smoke drum made smaller (H = 6 d, about 120 grains) at a third of its steps with short phases,
with and without contacts, in seconds: every step of the benchmark, none of its numbers."""


def smoke_setup(folder: Path) -> Setup:
    """--smoke's runs and results, both under `folder`."""
    return Setup(runs=folder / "runs", results=folder / "results", scene=ROOT / "dem_cases" / "scenes" / "smoke.yaml",
                 cases=dict(SMOKE_CASES), changes=SMOKE_CHANGES, cost_pair=tuple(SMOKE_CASES))


def render(name: str, setup: Setup) -> Path:
    omega, contacts, stress_atom = setup.cases[name]
    rundir = setup.runs / name
    rundir.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(setup.scene.read_text().replace("5.0e6", "5.0e+6"))
    for block, changes in setup.changes.items():
        data[block].update(changes)
    data["drum"]["omega"] = omega
    if contacts:
        data["output"] = {"contacts": True}
    scene = setup.runs / f"{name}.yaml"
    scene.write_text(yaml.safe_dump(data, sort_keys=False))
    subprocess.run([sys.executable, "-m", "dem_cases", "render", str(scene), "-o", str(rundir), "--dump-format",
                    "binary"], check=True, cwd=ROOT)
    if stress_atom:
        every = read_scene(rundir, require=("dump_every_steps",)).dump_every_steps
        rotate = rundir / "rotate.lmp"
        lines = rotate.read_text().splitlines()
        last_run = max(i for i, line in enumerate(lines) if line.startswith("run "))
        values = " ".join(f"c_atom_stress[{k}]" for k in range(1, 7))
        lines[last_run:last_run] = [
            "# benchmark: LIGGGHTS' own per-atom stress over the averaging phase, for the cross-check",
            "compute atom_stress all stress/atom",
            f"dump atom_stress_dump all custom {every} dumps/atom_stress.*.stress id {values}",
            "dump_modify atom_stress_dump sort id pad 10",
        ]
        rotate.write_text("\n".join(lines) + "\n")
    return rundir


def run(name: str, setup: Setup) -> dict:
    rundir = render(name, setup)
    before = children_cpu_s()
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "dem_cases", "run", str(rundir)], check=True, cwd=ROOT)
    wall = time.perf_counter() - start
    cpu = children_cpu_s() - before
    (rundir / "timing.json").write_text(json.dumps({"wall_s": wall, "cpu_s": cpu}) + "\n")
    return {"wall_s": wall, "cpu_s": cpu}


def disk_per_frame(rundir: Path, pattern: str) -> tuple[int, float]:
    files = sorted((rundir / "dumps").glob(pattern))
    if not files:
        return 0, 0.0
    return len(files), float(np.mean([f.stat().st_size for f in files]))


def cost_table(setup: Setup) -> list[dict]:
    rows = []
    for name in setup.cost_pair:
        rundir = setup.runs / name
        timing = json.loads((rundir / "timing.json").read_text())
        diagnostics = read_diagnostics(rundir, require=("liggghts_loop_time_s", "steps_done"))
        row = {"case": name, "contacts": setup.cases[name][1], "wall_s": round(timing["wall_s"], 1),
               "cpu_s": round(timing["cpu_s"], 1), "liggghts_loop_time_s": round(diagnostics.liggghts_loop_time_s, 1),
               "steps": diagnostics.steps_done}
        for label, pattern in (("atoms", "drum.*.bin"), ("pair", "pair_contacts.*.local"),
                               ("wall", "wall_contacts.*.local")):
            count, size = disk_per_frame(rundir, pattern)
            row[f"{label}_frames"] = count
            row[f"{label}_kb_per_frame"] = round(size / 1024.0, 1)
        rows.append(row)
    return rows


def stress_atom_check(name: str, frames, stress, profile, geometry, density_si, friction,
                      setup: Setup) -> list[dict]:
    """Bin LIGGGHTS' per-atom stress by grain centre (sphere kernel) and compare with the contact lists."""
    rundir = setup.runs / name
    d = geometry.grain_diameter_si
    force_unit = density_si * geometry.gravity_si * d**3
    mass_si = density_si * math.pi / 6.0 * d**3
    kernel = make_kernel(SETTINGS.kernel, SETTINGS.kernel_width)
    centers = profile.bin_centers
    dz = SETTINGS.bin_spacing
    a = SETTINGS.strip_half_width
    by_step = {f.step: f for f in frames}
    files = sorted((rundir / "dumps").glob("atom_stress.*.stress"))
    first, last = stress.metadata["step_first"], stress.metadata["step_last"]
    pairs = {f.step: f for f in read_contacts([rundir / "dumps"], "pair")}
    from postproc.stress import _records  # noqa: PLC0415

    records, drum_radius, thickness = _records(frames, geometry, SETTINGS)
    step_index = {r.step: r for r in records}
    num = np.zeros((centers.size, 3))  # XX+YY, AA, trace
    den = np.zeros(centers.size)
    totals = []
    for path in files:
        table = np.loadtxt(path, skiprows=9)
        step = int(path.name.split(".")[1])
        if not (first <= step <= last) or step not in by_step:
            continue
        frame = by_step[step]
        order = np.argsort(table[:, 0])
        sa = table[order, 1:7]
        v = frame.velocities_si
        kinetic = mass_si * np.column_stack([v[:, 0] ** 2, v[:, 1] ** 2, v[:, 2] ** 2, v[:, 0] * v[:, 1],
                                             v[:, 0] * v[:, 2], v[:, 1] * v[:, 2]])
        contact = -sa - kinetic  # LIGGGHTS: stress/atom = -(m v v + sum l f / 2), in N m
        pair = pairs[step]
        lf = np.einsum("ca,cb->ab", pair.branch_si(), pair.coulomb_limited_force_si(friction))  # sum l_a f_b
        raw = np.einsum("ca,cb->ab", pair.branch_si(), pair.force_si)
        theirs = contact.sum(axis=0)
        trace = lf[0, 0] + lf[1, 1] + lf[2, 2]
        totals.append([(theirs[0] + theirs[1] + theirs[2] - trace) / trace,
                       (theirs[3] - lf[0, 1]) / trace, (theirs[4] - lf[0, 2]) / trace, (theirs[5] - lf[1, 2]) / trace,
                       (theirs[0] + theirs[1] + theirs[2] - np.trace(raw)) / trace, (theirs[3] - raw[0, 1]) / trace])
        rec = step_index[step]
        surface = rec.surface
        plane = geometry.to_plane(frame)
        x, z = surface.coordinates(plane.X, plane.Y)
        inside = np.abs(x) <= a
        grain, b, q = spread_to_bins(kernel, z[inside], plane.radius[inside], centers, dz)
        volume = (4.0 / 3.0) * np.pi * plane.radius[inside] ** 3
        share = q / volume[grain]  # fraction of the grain per unit depth
        per_atom = contact[inside] / (force_unit * d)  # in rho_p g d x d^3
        in_plane = per_atom[:, 0] + per_atom[:, 1]
        num[:, 0] += np.bincount(b, share * in_plane[grain], centers.size)
        num[:, 1] += np.bincount(b, share * per_atom[grain, 2], centers.size)
        num[:, 2] += np.bincount(b, share * (in_plane + per_atom[:, 2])[grain], centers.size)
        width = kernel.average(lambda zz, off=surface.offset: strip_sampled_width(zz, off, a, drum_radius), centers)
        den += width * thickness
    totals = np.array(totals)
    ours = stress.tensor - stress.kinetic
    rows = []
    for k, zc in enumerate(centers):
        rows.append({
            "case": name, "z": float(zc),
            "pressure_contacts": float(np.trace(ours[k]) / 3.0),
            "pressure_stress_atom": float(num[k, 2] / den[k] / 3.0) if den[k] > 0 else 0.0,
            "in_plane_contacts": float(ours[k, 0, 0] + ours[k, 1, 1]),
            "in_plane_stress_atom": float(num[k, 0] / den[k]) if den[k] > 0 else 0.0,
            "axial_contacts": float(ours[k, 2, 2]),
            "axial_stress_atom": float(num[k, 1] / den[k]) if den[k] > 0 else 0.0,
            "pressure_err": float(stress["pressure_err"][k]),
        })
    summary = {
        "frames": int(totals.shape[0]),
        "note": "whole-drum sums of stress/atom's contact part minus the listed sum l_a f_b, over the listed trace",
        "trace_median_abs": float(np.median(np.abs(totals[:, 0]))),
        "trace_max_abs": float(np.max(np.abs(totals[:, 0]))),
        "xy_median_abs": float(np.median(np.abs(totals[:, 1]))),
        "xz_median_abs": float(np.median(np.abs(totals[:, 2]))),
        "yz_median_abs": float(np.median(np.abs(totals[:, 3]))),
        "trace_median_abs_unlimited": float(np.median(np.abs(totals[:, 4]))),
        "xy_median_abs_unlimited": float(np.median(np.abs(totals[:, 5]))),
    }
    rows_z = np.array([r["z"] for r in rows])
    bed = (rows_z < -1.0) & (rows_z > rows_z.min() + 2.5)
    pc = np.array([r["pressure_contacts"] for r in rows])[bed]
    ps = np.array([r["pressure_stress_atom"] for r in rows])[bed]
    pe = np.array([r["pressure_err"] for r in rows])[bed]
    summary["profile_pressure_rms_difference"] = float(np.sqrt(np.mean((pc - ps) ** 2)))
    summary["profile_pressure_mean_relative_difference"] = float(np.mean((pc - ps) / ps))
    summary["profile_pressure_median_error"] = float(np.median(pe))
    return rows, summary


def analyse(names, setup: Setup) -> None:
    results = setup.results
    (results / "profiles").mkdir(parents=True, exist_ok=True)
    campaign, checks, summaries = [], [], {}
    for name in names:
        rundir = setup.runs / name
        geometry = DrumGeometry.from_scene(rundir)
        density = density_from_scene(rundir)
        layout = layout_from_scene(rundir)
        files = expand_dump_paths([rundir / "dumps"], prefer="binary")
        headers = scan_dumps(files, geometry.dump_columns)
        frames = list(read_dumps(files, reader="binary", columns=geometry.dump_columns, headers=headers))
        pair = read_contacts([rundir / "dumps"], "pair", layout["pair"]["columns"])
        wall = read_contacts([rundir / "dumps"], "wall", layout["wall"]["columns"])
        start = time.perf_counter()
        pair_friction, wall_friction = friction_from_scene(rundir)
        profile, stress = coarse_grain_stress_frames(frames, pair, geometry, density_si=density, settings=SETTINGS,
                                                     wall_contacts=wall, pair_friction=pair_friction,
                                                     wall_friction=wall_friction)
        elapsed = time.perf_counter() - start
        csv_path = results / "profiles" / f"{name}.csv"
        stress.metadata["analysis_seconds"] = round(elapsed, 2)
        write_stress_profile(profile, stress, csv_path)
        campaign.append({"case": name, "profiles": f"profiles/{name}.csv", "omega": setup.cases[name][0],
                         "H": geometry.drum_radius or profile.metadata["drum_radius"]})
        summaries[name] = {"momentum_balance": stress.metadata["momentum_balance"],
                           "wall_share": stress.metadata["wall_share"], "theta_deg": profile.theta_deg,
                           "analysis_seconds": round(elapsed, 2)}
        if setup.cases[name][2]:
            rows, summary = stress_atom_check(name, frames, stress, profile, geometry, density, pair_friction, setup)
            checks += rows
            summaries[name]["stress_atom"] = summary
        print(name, json.dumps(summaries[name]))
    with open(results / "campaign.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["case", "profiles", "omega", "H"], lineterminator="\n")
        writer.writeheader()
        writer.writerows(campaign)
    if checks:
        with open(results / "stress_atom_check.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(checks[0]), lineterminator="\n")
            writer.writeheader()
            for row in checks:
                writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    (results / "runs_summary.json").write_text(json.dumps(summaries, indent=2) + "\n")


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--analyse", action="store_true", help="only analyse finished runs")
    parser.add_argument("--cases", nargs="*", help="which runs (default: all)")
    parser.add_argument("--smoke", action="store_true",
                        help="the smoke drum with and without contacts, short phases, into --output-dir (default a"
                             " temporary folder): the whole path in seconds")
    parser.add_argument("--output-dir", type=Path, help="with --smoke: the folder for its runs and results")
    args = parser.parse_args(argv)
    if args.output_dir is not None and not args.smoke:
        parser.error("--output-dir goes with --smoke (the runs go to runs/rivals, the results to"
                     " benchmarks/results/rivals)")
    with tempfile.TemporaryDirectory(prefix="drumflow-rivals-") as tmp:
        setup = smoke_setup(args.output_dir or Path(tmp)) if args.smoke else Setup()
        unknown = sorted(set(args.cases or ()) - set(setup.cases))
        if unknown:
            parser.error(f"--cases: no case {', '.join(unknown)} (known: {', '.join(setup.cases)})")
        check_output_path(setup.results / "campaign.csv")
        benchmark(setup, args.cases or list(setup.cases), analyse_only=args.analyse)
        if args.smoke and args.output_dir is None:
            print("nothing kept (--smoke without --output-dir)")
    return 0


def benchmark(setup: Setup, cases: list[str], analyse_only: bool = False) -> None:
    """Run the `cases` that are missing (unless `analyse_only`), then the cost table and the analysis."""
    runs, results = setup.runs, setup.results
    if not analyse_only:
        for name in cases:
            if (runs / name / "diagnostics.json").exists() and (runs / name / "timing.json").exists():
                continue
            print(f"running {name}", flush=True)
            print(run(name, setup), flush=True)
    done = [n for n in setup.cases if (runs / n / "diagnostics.json").exists()]
    if all(n in done for n in setup.cost_pair):
        rows = cost_table(setup)
        results.mkdir(parents=True, exist_ok=True)
        with open(results / "contact_cost.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
        print(rows)
    analyse([n for n in done if setup.cases[n][1]], setup)


if __name__ == "__main__":
    sys.exit(run_cli(main))
