"""Speed against accuracy, knob by knob: benchmarks/results/tradeoff.csv, its Pareto figure and docs/tradeoff.md's numbers.

Reads three finished campaigns:

* ``benchmarks/tradeoff.yaml`` (``TRADEOFF_DIR``): the default drum at
  Omega = 0.02 sqrt(g/d) with six seeds, and each DEM knob moved away from
  it alone with five seeds (three or two for the costly ones);
* ``benchmarks/tradeoff_ranks.yaml`` (``--ranks``): the reference on two
  MPI ranks;
* ``config/decide.yaml`` (``--decide``): its five seeds of the same drum,
  averaged for 8 s, which this script cuts into windows of 0.5-8 s for the
  averaging-time knob.

It coarse-grains again what is an analysis choice (the kernel and its width,
on the six reference runs; the averaging windows, on the five decide runs)
and fits every profile with the workflow's own fit (``model.fit_profile_file``).

Per setting, each of gamma0, lambda, theta and the creep decay length is a
mean over seeds, with the error of that mean from the seeds' scatter. Its
shift from the reference (``shift_*``, in standard errors) and the 95%
interval of the relative shift come from ``drumflow.campaign.tradeoff``:
the reference's seeds are never among a setting's; Welch's interval with
five or more seeds a side, the scatter pooled over every setting with
fewer; seed-by-seed (paired) for analysis choices made on the same runs.
``detect_*`` is the smallest relative shift each comparison finds with 80%
power.

The cost ``cpu_s`` is per run: LIGGGHTS' CPU seconds (``diagnostics.json``'s
``cpu_time_s`` where the runner wrote it, else Snakemake's benchmark
``cpu_time``, scaled for the stretch after its last sample; see
:func:`dem_cpu`) plus the coarse-graining's wall seconds from its
benchmark file. For the
averaging windows it is the run's cost apportioned by the steps a run that
stopped at the window's end would take; for the kernels, the reference's
DEM plus this script's own coarse-graining time; for real steel it is
extrapolated from the measured cost, as steps grow as E^(1/2).

Usage::

    .venv/bin/python benchmarks/tradeoff.py /work/tradeoff-run --ranks /work/tradeoff-ranks-run \\
        --decide /work/decide-run --walls /work/wall-geometry-run
"""

from __future__ import annotations

import csv
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from drumflow.campaign.statistics import verdict_from_bounds
from drumflow.campaign.tradeoff import compare_to_reference, error_law, pooled_scatter
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import check_output_path
from drumflow_base.run_record import DiagnosticsRecord, SceneRecord, read_diagnostics, read_scene

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN_CONFIG = yaml.safe_load((ROOT / "benchmarks" / "tradeoff.yaml").read_text())
BASE_SETTINGS = CAMPAIGN_CONFIG["coarse_grain"]
"""The tradeoff campaign's coarse_grain block, which every re-analysis starts from."""
FIT_SETTINGS = CAMPAIGN_CONFIG["fit"]
"""Its fit block (form, wall_margin)."""

QUANTITIES = {"gamma0": "gamma0", "lam": "lam", "theta_deg": "theta", "decay_length": "decay"}
"""Each fitted quantity and the short name of its shift columns."""
ERROR_COLUMNS = {"gamma0": "gamma0_err", "lam": "lam_err", "theta_deg": "theta_err_deg",
                 "decay_length": "decay_length_err"}

KNOB_OF_LABEL = {
    "reference": ("reference", None),
    "size": ("drum_radius", "drum.radius"),
    "bigdrum": ("drum_radius", "drum.radius"),
    "soft": ("youngs_modulus_pa", "grains.youngs_modulus_pa"),
    "stiff": ("youngs_modulus_pa", "grains.youngs_modulus_pa"),
    "stiffer": ("youngs_modulus_pa", "grains.youngs_modulus_pa"),
    "restitution": ("restitution", "grains.restitution"),
    "smooth": ("end_walls", "drum.end_walls"),
    "periodic": ("end_walls", "drum.end_walls"),
    "rolling": ("rolling_friction", "friction.rolling"),
    "hooke": ("contact_model", "grains.contact_model"),
    "timestep": ("timestep_fraction", "numerics.timestep_fraction"),
}
"""The tradeoff campaign's group labels: which knob each moves, and the scene field that holds its value."""

KERNELS = {"heaviside 0.25": {"kernel_width": 0.25}, "heaviside 1": {"kernel_width": 1.0},
           "gaussian 0.5": {"kernel": "gaussian"}}
"""The coarse-graining kernels tried on the reference runs (name: settings changed)."""

WINDOWS_S = (0.5, 1.0, 2.0, 4.0, 8.0)
"""Averaging windows cut from the decide runs' 8 s (seconds)."""

DECIDE_SEEDS = ("decide_h20_omega0.02_seed1", "decide_h20_omega0.02_seed2", "decide_seeds_omega0.02_seed3",
                "decide_seeds_omega0.02_seed4", "decide_seeds_omega0.02_seed5")
"""The decide campaign's five runs of the reference drum (H = 20 d, Omega = 0.02, e = 0.6)."""

STEEL_PA = 2.0e11
"""Real steel's Young's modulus, whose cost is extrapolated."""

COLUMNS = ["knob", "value", "n_seeds", "cpu_s", "cpu_ratio",
           "gamma0", "gamma0_err", "lam", "lam_err", "theta_deg", "theta_err_deg",
           "decay_length", "decay_length_err",
           "shift_gamma0", "shift_lam", "shift_theta", "shift_decay",
           *[f"{kind}_{short}" for short in QUANTITIES.values() for kind in ("rel", "rel_lo", "rel_hi", "detect")],
           "scatter_gamma0", "claimed_gamma0_err", "noise_floor", "basis", "reference", "note"]
"""The columns of tradeoff.csv: the issue's, then the relative shifts with their 95% bounds and detectable
shifts, the single-run scatter and the fit's own claimed error of gamma0, the noise floor, and provenance."""


def _benchmark(path: Path) -> dict:
    """A Snakemake benchmark file's row: ``s`` (wall seconds) and ``cpu_time``."""
    with path.open() as handle:
        row = next(csv.DictReader(handle, delimiter="\t"))
    return {"s": float(row["s"]), "cpu_time": float(row["cpu_time"]) if row["cpu_time"] != "NA" else math.nan}


def _diagnostics(workdir: Path, case: str) -> DiagnosticsRecord:
    return read_diagnostics(workdir / "results" / "run_liggghts" / case)


def dem_cpu(workdir: Path, case: str, diagnostics: DiagnosticsRecord | None = None) -> float:
    """A run's LIGGGHTS CPU seconds: diagnostics' ``cpu_time_s``, or Snakemake's benchmark ``cpu_time``.

    Snakemake samples a job's processes every second for its first 30 s, then
    every 30 s, so its ``cpu_time`` misses the stretch after the last sample:
    it is scaled by the job's wall time over the time of that sample.
    LIGGGHTS' loop time is not used: it is wall time, and on a shared machine
    it inflates (the decide campaign's 1,414-grain runs, the same work each,
    took 184-1,293 s of loop time for 159-206 s of CPU).
    """
    diagnostics = diagnostics if diagnostics is not None else _diagnostics(workdir, case)
    if diagnostics.cpu_time_s:
        return diagnostics.cpu_time_s
    bench = _benchmark(workdir / "results" / "benchmarks" / "run_liggghts" / f"{case}.tsv")
    wall = bench["s"]
    last_sample = wall if wall <= 30.0 else 30.0 * math.floor(wall / 30.0)
    return bench["cpu_time"] * wall / last_sample


def _quantities(record: dict) -> dict:
    """gamma0, lambda, theta and the decay length of one fit record (NaN where the fit gave none)."""
    fit = record.get("fit") or {}
    creep = ((fit.get("regimes") or {}).get("exponential")) or {}
    nan = math.nan
    fitted = record.get("status") == "fitted"
    return {
        "gamma0": fit.get("gamma0", nan) if fitted else nan,
        "gamma0_claimed_err": fit.get("gamma0_err", nan) if fitted else nan,
        "lam": fit.get("lam", nan) if fitted else nan,
        "theta_deg": record.get("theta_deg", nan),
        "decay_length": creep.get("decay_length", nan) if fitted else nan,
        "noise_floor": record.get("noise_floor", nan),
    }


def _scene(workdir: Path, case: str, require: tuple[str, ...] = ("seed",)) -> SceneRecord:
    return read_scene(workdir / "results" / "render_deck" / case, require=require)


def _field(scene: SceneRecord, dotted: str):
    value = scene.scene
    for part in dotted.split("."):
        value = value.get(part) if isinstance(value, dict) else None
    return value


def collect_campaign(workdir: Path, knob_of_case) -> list[dict]:
    """One row per run of a finished campaign: its knob, value, seed, cost and fitted quantities."""
    rows = []
    for fit_path in sorted((workdir / "results" / "fit_profile").glob("*/fit.json")):
        case = fit_path.parent.name
        scene, diagnostics = _scene(workdir, case), _diagnostics(workdir, case)
        knob, value = knob_of_case(case, scene)
        bench = workdir / "results" / "benchmarks"
        run = _benchmark(bench / "run_liggghts" / f"{case}.tsv")
        post = _benchmark(bench / "coarse_grain_profiles" / f"{case}.tsv")
        rows.append({"case": case, "knob": knob, "value": value, "seed": scene.seed,
                     "cpu_s": dem_cpu(workdir, case, diagnostics) + post["s"], "run_wall_s": run["s"],
                     "liggghts_loop_s": diagnostics.liggghts_loop_time_s,
                     "run_benchmark_cpu_time": run["cpu_time"], "coarse_grain_wall_s": post["s"],
                     **_quantities(json.loads(fit_path.read_text()))})
    return rows


def tradeoff_knob(case: str, scene: SceneRecord) -> tuple[str, object]:
    """The knob and value of a tradeoff-campaign case, from its group label."""
    label = case.split("_")[1]
    knob, field = KNOB_OF_LABEL[label]
    if field is None:
        return "reference", "reference"
    value = _field(scene, field)
    if knob == "rolling_friction":
        value = f"{value:g}"
    return knob, value


def _coarse_grain_and_fit(rundir: Path, settings: dict, omega: float) -> tuple[dict, float]:
    """Coarse-grain one run's dumps with `settings` and fit it; return the quantities and the CPU seconds taken."""
    from model import fit_profile_file
    from postproc.geometry import DrumGeometry
    from postproc.profiles import ProfileSettings, coarse_grain_dumps

    start = time.process_time()
    geometry = DrumGeometry.from_scene(rundir.parent.parent / "render_deck" / rundir.name / "scene.json")
    profile = coarse_grain_dumps([rundir / "dumps"], geometry, ProfileSettings(**settings))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "profiles.csv"
        profile.write(path)
        record = fit_profile_file(path, omega=omega, **FIT_SETTINGS)
    return _quantities(record), time.process_time() - start




def wall_rows(walls: Path) -> list[dict]:
    """benchmarks/wall_geometry.py's runs: the smooth drum with mesh end planes."""
    rows = []
    for fit_path in sorted((walls / "results" / "run_liggghts").glob("*/fit.json")):
        case = fit_path.parent.name
        scene = _scene(walls, case)
        rows.append({"case": case, "knob": "end_wall_geometry", "value": "mesh", "seed": scene.seed,
                     "cpu_s": dem_cpu(walls, case), **_quantities(json.loads(fit_path.read_text()))})
    return rows


def kernel_rows(workdir: Path, reference_rows: list[dict]) -> list[dict]:
    """The reference runs coarse-grained with each kernel of :data:`KERNELS`."""
    rows = []
    for name, change in KERNELS.items():
        for ref in reference_rows:
            rundir = workdir / "results" / "run_liggghts" / ref["case"]
            quantities, cpu = _coarse_grain_and_fit(rundir, {**BASE_SETTINGS, **change}, omega=0.02)
            dem = dem_cpu(workdir, ref["case"])
            rows.append({"case": ref["case"], "knob": "kernel", "value": name, "seed": ref["seed"],
                         "cpu_s": dem + cpu, **quantities})
            print(f"kernel {name}: {ref['case']} gamma0 {quantities['gamma0']:.4f}", flush=True)
    return rows


def window_rows(decide: Path) -> list[dict]:
    """The decide runs' first 0.5-8 s of averaging, each coarse-grained and fitted."""
    rows = []
    for case in DECIDE_SEEDS:
        rundir = decide / "results" / "run_liggghts" / case
        scene = _scene(decide, case, require=("seed", "steps", "dump_every_steps", "timestep_si"))
        dumps = sorted(int(p.name.split(".")[1]) for p in (rundir / "dumps").glob("drum.*.bin"))
        average_start = scene.average_start
        first = next(i for i, step in enumerate(dumps) if step >= average_start)
        dump_s = scene.dump_every_steps * scene.timestep_si
        run_cpu = dem_cpu(decide, case)
        for seconds in WINDOWS_S:
            frames = round(seconds / dump_s)
            settings = {**BASE_SETTINGS, "start_frame": first, "stop_frame": min(first + frames, len(dumps))}
            quantities, cpu = _coarse_grain_and_fit(rundir, settings, omega=0.02)
            window_steps = round(seconds / scene.timestep_si)
            share = (average_start + window_steps) / scene.steps.total
            rows.append({"case": case, "knob": "average_seconds", "value": seconds, "seed": scene.seed,
                         "cpu_s": run_cpu * min(share, 1.0) + cpu, **quantities})
            print(f"window {seconds:g} s: {case} gamma0 {quantities['gamma0']:.4f}", flush=True)
    return rows


RUN_INTS = ("seed",)
ANALYSIS_KNOBS = {"kernel": "kernels", "average_seconds": "windows", "end_wall_geometry": "walls"}
"""Rows of tradeoff_runs.csv that are analysis choices or other campaigns, by knob, and where they go."""


def _typed(value: str, name: str):
    if name in RUN_INTS:
        return int(value)
    if name in ("case", "knob"):
        return value
    try:
        return float(value)
    except ValueError:
        return value


def read_runs(path: Path) -> dict[str, list[dict]]:
    """The committed per-run rows (``tradeoff_runs.csv``), split as :func:`build_table` takes them.

    Returns ``{"runs": ..., "kernels": ..., "windows": ..., "walls": ...}``;
    numbers come back as floats (seeds as ints), empty cells are left out.
    """
    out = {"runs": [], "kernels": [], "windows": [], "walls": []}
    with path.open(newline="") as handle:
        for raw in csv.DictReader(handle):
            row = {k: _typed(v, k) for k, v in raw.items() if v != ""}
            out[ANALYSIS_KNOBS.get(row["knob"], "runs")].append(row)
    return out


def speed_control(added: list[dict], committed: list[dict]) -> float:
    """This day's CPU seconds over the committed ones, from reference runs repeated with the same seed.

    One rank of LIGGGHTS is deterministic, so a repeated reference seed does
    the committed run's work step for step: the ratio of its cost is the
    machine's, and the added runs' cost is divided by it to join the table.
    """
    then = {r["seed"]: r["cpu_s"] for r in committed if r["knob"] == "reference"}
    ratios = [r["cpu_s"] / then[r["seed"]] for r in added if r["knob"] == "reference" and r["seed"] in then]
    if not ratios:
        raise ValueError("the added campaign repeats no committed reference seed, so its CPU cannot be scaled")
    return float(np.median(ratios))


def _group(rows: list[dict], knob: str, value) -> list[dict]:
    return sorted((r for r in rows if r["knob"] == knob and r["value"] == value), key=lambda r: r["case"])


def summarise(rows: list[dict], reference: list[dict], *, paired: bool, reference_name: str,
              pooled: dict, note: str = "") -> dict:
    """One row of tradeoff.csv: a setting's means over seeds and their shifts from the reference."""
    out = {"knob": rows[0]["knob"], "value": rows[0]["value"], "n_seeds": len(rows),
           "cpu_s": float(np.median([r["cpu_s"] for r in rows])), "reference": reference_name, "note": note}
    bases = set()
    for quantity, short in QUANTITIES.items():
        values = np.array([r[quantity] for r in rows], dtype=float)
        ref = np.array([r[quantity] for r in reference], dtype=float)
        finite = values[np.isfinite(values)]
        out[quantity] = float(finite.mean()) if finite.size else math.nan
        out[ERROR_COLUMNS[quantity]] = float(finite.std(ddof=1) / math.sqrt(finite.size)) if finite.size > 1 \
            else math.nan
        if quantity == "gamma0":
            out["scatter_gamma0"] = float(finite.std(ddof=1)) if finite.size > 1 else math.nan
            claimed = [r["gamma0_claimed_err"] for r in rows]
            out["claimed_gamma0_err"] = float(np.nanmean(claimed)) if np.isfinite(claimed).any() else math.nan
        if rows is reference:  # a reference row: its own shifts are not defined
            for kind in ("shift", "rel", "rel_lo", "rel_hi", "detect"):
                out[f"{kind}_{short}"] = math.nan
            continue
        try:
            shift = compare_to_reference(values, ref, pooled=pooled.get(quantity), paired=paired)
        except ValueError as exc:
            out[f"shift_{short}"] = math.nan
            for kind in ("rel", "rel_lo", "rel_hi", "detect"):
                out[f"{kind}_{short}"] = math.nan
            out["note"] = (out["note"] + f"; {short}: {exc}").strip("; ")
            continue
        bases.add(shift.basis)
        lo, hi = shift.relative_interval
        out.update({f"shift_{short}": shift.shift, f"rel_{short}": shift.relative, f"rel_lo_{short}": lo,
                    f"rel_hi_{short}": hi, f"detect_{short}": shift.detectable})
    out["noise_floor"] = float(np.nanmedian([r["noise_floor"] for r in rows]))
    out["basis"] = "/".join(sorted(bases)) if bases else "reference"
    return out


def build_table(runs: list[dict], kernels: list[dict], windows: list[dict], walls: list[dict] = ()) -> list[dict]:
    """Every setting of every knob, each against its reference, in knob order."""
    reference = _group(runs, "reference", "reference")
    smooth = _group(runs, "end_walls", "frictionless")
    settings = sorted({(r["knob"], r["value"]) for r in runs if r["knob"] != "reference"},
                      key=lambda setting: (setting[0], str(setting[1])))
    groups = [reference] + [_group(runs, knob, value) for knob, value in settings]
    pooled = {q: pooled_scatter([np.array([r[q] for r in g], dtype=float) for g in groups]) for q in QUANTITIES}
    table = [summarise(reference, reference, paired=False, reference_name="itself: 6 seeds", pooled=pooled,
                       note="the default scene at Omega = 0.02")]
    for group in groups[1:]:
        table.append(summarise(group, reference, paired=False, reference_name="reference", pooled=pooled))
    # Analysis choices on the reference runs themselves: seed by seed.
    for name in KERNELS:
        group = _group(kernels, "kernel", name)
        if group:
            table.append(summarise(group, reference, paired=True, reference_name="reference (same runs)",
                                   pooled=pooled))
    if walls and smooth:
        table.append(summarise(list(walls), smooth, paired=False, reference_name="end_walls frictionless (primitive)",
                               pooled=pooled, note="frictionless end walls as static meshes"))
    full = _group(windows, "average_seconds", WINDOWS_S[-1])
    for seconds in WINDOWS_S:
        group = _group(windows, "average_seconds", seconds)
        if group:
            last = seconds == WINDOWS_S[-1]
            table.append(summarise(group, group if last else full, paired=True, pooled=pooled,
                                   reference_name="itself: the windows' reference" if last
                                   else "decide runs' 8 s (same runs)",
                                   note="the decide runs (2.5 s transient)"))
    return table


def steel_row(table: list[dict]) -> dict:
    """Real steel's cost, extrapolated from the stiffest measured grains (steps grow as E^(1/2))."""
    stiff = max((r for r in table if r["knob"] == "youngs_modulus_pa"), key=lambda r: float(r["value"]))
    row = {c: math.nan for c in COLUMNS}
    row.update({"knob": "youngs_modulus_pa", "value": STEEL_PA, "n_seeds": 0,
                "cpu_s": stiff["cpu_s"] * math.sqrt(STEEL_PA / float(stiff["value"])), "basis": "extrapolated",
                "reference": "reference",
                "note": f"cost extrapolated from E = {float(stiff['value']):.0e} Pa as E^(1/2); not run"})
    return row


def write_table(table: list[dict], path: Path) -> None:
    reference_cost = table[0]["cpu_s"]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in table:
            row = {**row, "cpu_ratio": row["cpu_s"] / reference_cost}
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


TRADE_KNOBS = ("reference", "timestep_fraction", "youngs_modulus_pa", "contact_model", "rolling_friction",
               "average_seconds", "kernel", "mpi_ranks", "end_wall_geometry")
"""Knobs a user trades for speed; the others (drum size, restitution, end-wall friction) define the drum."""


def plot_shifts(table: list[dict], path: Path, tolerance: float) -> None:
    """Every setting's relative shift with its 95% interval, per quantity, against a tolerance band."""
    from matplotlib.figure import Figure

    rows = [r for r in table if r["knob"] != "reference" and math.isfinite(r.get("rel_gamma0", math.nan))]
    fig = Figure(figsize=(13, 0.32 * len(rows) + 1.6), constrained_layout=True)
    axes = fig.subplots(1, 3, sharey=True)
    labels = [f"{r['knob'].replace('_', ' ')} = {r['value']} ({r['n_seeds']})" for r in rows]
    y = np.arange(len(rows))
    for ax, (short, label) in zip(axes, (("gamma0", r"$\dot\gamma_0$"), ("theta", r"$\theta$"),
                                         ("decay", "creep decay length")), strict=True):
        rel = np.array([r[f"rel_{short}"] for r in rows])
        lo = np.array([r[f"rel_lo_{short}"] for r in rows])
        hi = np.array([r[f"rel_hi_{short}"] for r in rows])
        inside = (lo >= -tolerance) & (hi <= tolerance)
        outside = (hi < -tolerance) | (lo > tolerance)
        colours = np.where(inside, "C2", np.where(outside, "C3", "C7"))
        ax.axvspan(-tolerance, tolerance, color="0.9", zorder=0)
        ax.axvline(0.0, color="0.5", lw=0.8)
        for i in range(len(rows)):
            ax.errorbar(rel[i], y[i], xerr=[[rel[i] - lo[i]], [hi[i] - rel[i]]], fmt="o", color=colours[i], ms=4)
        ax.set(xlabel=f"relative shift of {label}, 95% interval", xscale="symlog", xlim=(-1.5, 1.5))
        ax.set_xscale("symlog", linthresh=0.05)
        ticks = [-1.0, -0.3, -0.1, 0.0, 0.1, 0.3, 1.0]
        ax.set_xticks(ticks, [f"{t:+g}" if t else "0" for t in ticks])
    axes[0].set_yticks(y, labels, fontsize=7)
    axes[0].invert_yaxis()
    fig.suptitle(f"Each setting against its reference (seeds in brackets): green within +-{tolerance:g},"
                 " red beyond, grey undecided; shaded: the tolerance")
    fig.savefig(path, dpi=130)


def plot_pareto(table: list[dict], path: Path) -> None:
    """Cost against the single-run error of each quantity, one point per setting; the Pareto front drawn."""
    from matplotlib.figure import Figure

    table = [r for r in table if r["knob"] in TRADE_KNOBS]
    fig = Figure(figsize=(13, 4.6), constrained_layout=True)
    axes = fig.subplots(1, 3)
    shown = {"gamma0": r"$\dot\gamma_0$", "theta_deg": r"$\theta$", "decay_length": "creep decay length"}
    reference = table[0]
    markers = dict(zip(sorted({r["knob"] for r in table}), "os^vD<>phX*P+", strict=False))
    for ax, (quantity, label) in zip(axes, shown.items(), strict=True):
        short = QUANTITIES[quantity]
        points = []
        for row in table:
            if not math.isfinite(row.get(quantity, math.nan)):
                continue
            # A single run's error: its seed scatter and the setting's bias, in quadrature, relative.
            scatter = row[ERROR_COLUMNS[quantity]] * math.sqrt(row["n_seeds"]) / abs(row[quantity])
            bias = row.get(f"rel_{short}", math.nan)
            error = math.hypot(scatter, bias if math.isfinite(bias) else 0.0)
            points.append((row["cpu_s"], error, row))
        for cost, error, row in points:
            ax.scatter(cost, error, marker=markers[row["knob"]], s=40,
                       color="k" if row is reference else None, zorder=3)
            ax.annotate(f"{row['knob'].replace('_', ' ')} {row['value']}" if row is not reference else "reference",
                        (cost, error), textcoords="offset points", xytext=(4, 3), fontsize=6)
        front, best = [], math.inf
        for cost, error, _ in sorted(points, key=lambda p: p[0]):
            if error < best:
                front.append((cost, error))
                best = error
        if front:
            ax.step(*zip(*front, strict=True), where="post", color="C3", lw=1, label="Pareto front")
        ax.set(xscale="log", yscale="log", xlabel="CPU seconds per run", ylabel=f"relative error of {label}, one run")
        ax.legend(fontsize=7)
    fig.suptitle("Default drum, Omega = 0.02: each setting a user trades, its cost against one run's error"
                 " (seed scatter and bias in quadrature)")
    fig.savefig(path, dpi=130)


def error_laws(table: list[dict]) -> dict:
    """The power law of each quantity's seed scatter against the averaging time."""
    rows = [r for r in table if r["knob"] == "average_seconds"]
    laws = {}
    for quantity in QUANTITIES:
        times = [float(r["value"]) for r in rows]
        scatter = [r[ERROR_COLUMNS[quantity]] * math.sqrt(r["n_seeds"]) for r in rows]
        try:
            law = error_law(times, scatter)
        except ValueError:
            continue
        laws[quantity] = {"exponent": law.exponent, "exponent_ci95": list(law.exponent_interval),
                          "scatter_at_1s": law.prefactor, "seconds": times, "scatter": scatter}
    claimed = [r["claimed_gamma0_err"] for r in rows]
    law = error_law([float(r["value"]) for r in rows], claimed)
    laws["gamma0_claimed"] = {"exponent": law.exponent, "exponent_ci95": list(law.exponent_interval),
                              "error_at_1s": law.prefactor, "claimed": claimed,
                              "note": "the fits' own gamma0 errors (block averages), mean over the seeds"}
    laws["noise_floor"] = {"seconds": [float(r["value"]) for r in rows], "median": [r["noise_floor"] for r in rows]}
    return laws


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tradeoff", type=Path, help="the --directory benchmarks/tradeoff.yaml ran in")
    parser.add_argument("--ranks", type=Path, help="the --directory benchmarks/tradeoff_ranks.yaml ran in")
    parser.add_argument("--decide", type=Path, help="the --directory config/decide.yaml ran in")
    parser.add_argument("--walls", type=Path, help="the -o folder of benchmarks/wall_geometry.py")
    parser.add_argument("--output-dir", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--tolerance", type=float, default=0.05, help="for the summary's verdicts (default 0.05)")
    parser.add_argument("--from-runs", type=Path, metavar="CSV",
                        help="start from these committed per-run rows (tradeoff_runs.csv) and add the runs of the"
                             " campaign given (benchmarks/tradeoff_timestep.yaml), their CPU scaled by the"
                             " reference seeds it repeats")
    args = parser.parse_args(argv)
    if args.from_runs is not None and (args.ranks or args.decide or args.walls):
        parser.error("--from-runs takes the ranks, decide and wall rows from its CSV: drop --ranks, --decide, --walls")
    check_output_path(args.output_dir / "tradeoff.csv")
    speed = None
    try:
        if args.from_runs is not None:
            committed = read_runs(args.from_runs)
            added = collect_campaign(args.tradeoff, tradeoff_knob)
            speed = speed_control(added, committed["runs"])
            new = [{**r, "cpu_s": r["cpu_s"] / speed, "cpu_scale": speed} for r in added if r["knob"] != "reference"]
            # A run already in the CSV (this campaign added before) is replaced, not counted twice.
            replaced = {r["case"] for r in new}
            runs = [r for r in committed["runs"] if r["case"] not in replaced] + new
            kernels, windows, walls = committed["kernels"], committed["windows"], committed["walls"]
        else:
            runs = collect_campaign(args.tradeoff, tradeoff_knob)
            if args.ranks:
                runs += collect_campaign(args.ranks, lambda case, scene: ("mpi_ranks", 2))
        reference = _group(runs, "reference", "reference")
        if len(reference) < 2:
            raise ValueError("fewer than 2 reference runs")
        if args.from_runs is None:
            kernels = kernel_rows(args.tradeoff, reference)
            windows = window_rows(args.decide) if args.decide else []
            walls = wall_rows(args.walls) if args.walls else []
    except (OSError, KeyError, ValueError, StopIteration, DrumflowError) as exc:
        print(f"error: {args.tradeoff}: not a finished tradeoff campaign ({exc})", file=sys.stderr)
        return 2
    if speed is not None:
        print(f"added runs: CPU divided by {speed:.3f}, the repeated reference seeds' cost now over then",
              file=sys.stderr)
    table = build_table(runs, kernels, windows, walls)
    if any(r["knob"] == "youngs_modulus_pa" for r in table):
        table.append(steel_row(table))
    args.output_dir.mkdir(parents=True, exist_ok=True)
    write_table(table, args.output_dir / "tradeoff.csv")
    plot_pareto(table, args.output_dir / "tradeoff.png")
    plot_shifts(table, args.output_dir / "tradeoff_shifts.png", args.tolerance)
    runs_path = args.output_dir / "tradeoff_runs.csv"
    fields = list(dict.fromkeys(k for row in runs for k in row))
    with runs_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for row in runs + kernels + windows + walls:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    laws = error_laws(table)
    (args.output_dir / "tradeoff_laws.json").write_text(json.dumps(laws, indent=2) + "\n")
    for row in table:
        verdicts = []
        for short in QUANTITIES.values():
            if math.isfinite(row.get(f"rel_{short}", math.nan)):
                verdict = verdict_from_bounds(row[f"rel_lo_{short}"], row[f"rel_hi_{short}"], 0.0, args.tolerance)
                verdicts.append(f"{short} {row[f'rel_{short}']:+.3f} {verdict}")
        print(f"{row['knob']:>18} {row['value']!s:>14} n={row['n_seeds']} cpu {row['cpu_s']:7.1f} s  "
              + ", ".join(verdicts))
    print(json.dumps(laws, indent=1))
    print(f"wrote {args.output_dir / 'tradeoff.csv'}, tradeoff.png, tradeoff_runs.csv and tradeoff_laws.json")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
