"""Where the DEM and the model stop working: time step, rotation rate, fill, restitution, gap and drum size.

Every case is a variant of the smoke drum (``dem_cases/scenes/smoke.yaml``:
H = 10 d, W = 2.33 d, half full, about 350 grains) run through the real
runner (``dem_cases.runner.run_case`` with ``force=True``, so that the
runner's own time-step refusal does not stop the sweep; LIGGGHTS' in-run
check then only warns). Two commands::

    .venv/bin/python benchmarks/stability.py run [--groups timestep,omega,...] [--workdir DIR]
    .venv/bin/python benchmarks/stability.py table [--workdir DIR] [-o benchmarks/results/stability.csv]

Its cheapest run is two cases at big time steps, one that finishes in a
second of CPU and one that loses grains at once::

    .venv/bin/python benchmarks/stability.py run --groups timestep --only E5e+06_dt0.7 E5e+06_dt2 --workdir DIR
    .venv/bin/python benchmarks/stability.py table --workdir DIR -o DIR/stability.csv --figure DIR/stability.png

``run`` renders and runs every case of the groups asked for, one LIGGGHTS
process at a time, skipping a case whose folder already holds its
``record.json`` (so a killed sweep resumes). Each case keeps
``diagnostics.json`` (a finished run) or its logs (a failed one) and a
``record.json`` with its CPU time, how it ended and the shape of its free
surface, measured from the dumps of the averaging phase, which are then
deleted. ``table`` rebuilds the CSV from the folders, recomputing the
measured regime with the current :mod:`dem_cases.diagnostics`, so that a
change of the detector needs no new run.

How a variant is built: the smoke scene is loaded and validated, and each
changed field is set with pydantic's ``model_copy(update=...)``, which does
not validate. That is what lets the time-step sweep go past the schema's
caps (0.2 of the Rayleigh time, 0.1 of the Hertz time); whether a variant
would pass the schema is recorded (``inside_schema``). The deck is then
rendered by ``dem_cases.deck.render_deck`` as for any scene; no rendered
line is edited.

Groups (the numerical controls are the smoke scene's unless a group says):

- ``timestep``: the time step from 0.06 to 2 Rayleigh times, for the
  scenes' grains (E = 5e6 Pa) and grains 10 and 100 times stiffer.
- ``omega``: Omega from 1e-5 to 3 sqrt(g/d) at 0.12 of the Rayleigh time
  (the accuracy trade-off in ``docs/benchmarks.md`` leaves theta unchanged
  there), turning long enough to tilt the bed and see several avalanches.
- ``omega_h20``: the slow rates in the default drum (H = 20 d), to see how
  the avalanching boundary moves with the drum size.
- ``fill``, ``restitution``, ``thickness``: one knob at a time at
  Omega = 0.03, 0.12 of the Rayleigh time.
- ``radius``: H from 2.5 d up, at the smoke drum's Froude number.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dem_cases import physics, regimes
from dem_cases.deck import render_deck
from dem_cases.diagnostics import compute_diagnostics
from dem_cases.errors import SceneError
from dem_cases.regimes import predict_regime
from dem_cases.runner import merged_rows, previous_logs, run_case
from dem_cases.schedule import SETTLE_TIME, plan_fill
from dem_cases.spec import Duration, Scene, builtin_scene, load_scene, parse_scene
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import atomic_open, check_output_path, write_json
from drumflow_base.run_record import children_cpu_s, read_diagnostics, read_scene

HERE = Path(__file__).resolve().parent
DEFAULT_WORKDIR = Path("/tmp/drumflow-stability")
DEFAULT_OUTPUT = HERE / "results" / "stability.csv"


# --- the cases ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One variant of a base scene: dotted field names and their values."""

    group: str
    name: str
    updates: dict[str, Any]
    base: str = "smoke"
    tilt_phases: bool = False
    """Size the transient to tilt the bed and the averaging to hold several avalanches (slow drums)."""
    frames: int = 40
    """Dumps over the averaging phase, for the surface shape."""
    notes: str = ""
    extra: dict = field(default_factory=dict)


def _timestep_cases() -> list[Case]:
    cases = []
    grains = {5e6: (0.06, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 1.0, 1.5, 2.0),
              5e7: (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
              5e8: (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.1, 1.2, 1.3, 1.5)}
    for modulus, fractions in grains.items():
        for fraction in fractions:
            cases.append(Case("timestep", f"E{modulus:.0e}_dt{fraction:g}",
                              {"grains.youngs_modulus_pa": modulus, "numerics.timestep_fraction": fraction}))
    # A second seed where the first blew up or nearly did.
    for modulus, fraction in ((5e6, 0.7), (5e6, 0.75), (5e7, 0.8), (5e7, 0.9), (5e8, 1.1), (5e8, 1.2)):
        cases.append(Case("timestep", f"E{modulus:.0e}_dt{fraction:g}_seed2",
                          {"grains.youngs_modulus_pa": modulus, "numerics.timestep_fraction": fraction,
                           "seed": 2}))
    return cases


SWEEP_DT = 0.12
"""Time step (of the Rayleigh time) of the physical sweeps."""


def _omega_cases() -> list[Case]:
    cases = [Case("omega", "omega1e-05", {"drum.omega": 1e-5}, notes="smoke phases: the drum turns 1 mrad")]
    for omega in (0.001, 0.002, 0.003, 0.005, 0.007, 0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2,
                  0.25, 0.3, 0.35, 0.4, 0.5, 0.7, 1.0, 3.0):
        cases.append(Case("omega", f"omega{omega:g}", {"drum.omega": omega,
                                                       "numerics.timestep_fraction": SWEEP_DT},
                          tilt_phases=True))
    return cases


def _omega_h20_cases() -> list[Case]:
    return [Case("omega_h20", f"h20_omega{omega:g}", {"drum.omega": omega, "numerics.timestep_fraction": SWEEP_DT},
                 base="default", tilt_phases=True)
            for omega in (0.001, 0.002, 0.003)]


def _knob_cases() -> list[Case]:
    fixed = {"drum.omega": 0.03, "numerics.timestep_fraction": SWEEP_DT}
    cases = []
    for fill in (0.2, 0.3, 0.4, 0.6, 0.7, 0.8):
        cases.append(Case("fill", f"fill{fill:g}", {**fixed, "drum.fill_fraction": fill}, tilt_phases=True))
    for restitution in (0.1, 0.3, 0.9, 0.99):
        cases.append(Case("restitution", f"e{restitution:g}", {**fixed, "grains.restitution": restitution},
                          tilt_phases=True))
    for thickness in (1.1, 1.25, 1.3, 1.5, 2.0, 3.5, 5.0, 10.0):
        cases.append(Case("thickness", f"w{thickness:g}", {**fixed, "drum.thickness": thickness}, tilt_phases=True))
    froude = 0.03**2 * 10.0
    for radius in (2.5, 3.0, 4.0, 6.0, 15.0):
        omega = round(math.sqrt(froude / radius), 4)
        cases.append(Case("radius", f"h{radius:g}", {**fixed, "drum.radius": radius, "drum.omega": omega},
                          tilt_phases=True))
    return cases


def _limit_cases() -> list[Case]:
    """Drums at the edge of what can be filled and run at all."""
    fixed = {"drum.omega": 0.03, "numerics.timestep_fraction": SWEEP_DT}
    froude = 0.03**2 * 10.0
    cases = [Case("limits", f"h{radius:g}", {**fixed, "drum.radius": radius,
                                             "drum.omega": round(math.sqrt(froude / radius), 4)}, tilt_phases=True)
             for radius in (1.5, 2.0)]
    cases += [Case("limits", f"fill{fill:g}", {**fixed, "drum.fill_fraction": fill}, tilt_phases=True)
              for fill in (0.02, 0.05, 0.1)]
    cases.append(Case("limits", "w1.05_periodic", {**fixed, "drum.thickness": 1.05, "drum.end_walls": "periodic",
                                                   "friction.particle_end_wall": None}, tilt_phases=True))
    return cases


GROUPS = {
    "timestep": _timestep_cases,
    "omega": _omega_cases,
    "omega_h20": _omega_h20_cases,
    "knobs": _knob_cases,
    "limits": _limit_cases,
}


def all_cases(groups: list[str]) -> list[Case]:
    cases = []
    for group in groups:
        cases += GROUPS[group]()
    return cases


# --- building a variant ---------------------------------------------------------------------


def _set(model, dotted: str, value):
    head, _, rest = dotted.partition(".")
    if not rest:
        return model.model_copy(update={head: value})
    return model.model_copy(update={head: _set(getattr(model, head), rest, value)})


def _seconds(scene: Scene, duration: float) -> float:
    """A duration in sqrt(d/g) as simulated seconds."""
    return duration * physics.time_unit_si(scene.grains.diameter_m)


TILT_ANGLE = 0.9
"""Drum rotation (rad) that brings a level bed to its first avalanche, with margin (measured: 0.86 at H = 10 d)."""

AVALANCHE_CYCLE_ANGLE = 0.2
"""Drum rotation (rad) between two avalanches of the smoke drum (measured at Omega = 0.002)."""


def build_scene(case: Case) -> tuple[Scene, str | None]:
    """The variant's scene, and why it would not pass the schema (None if it would)."""
    scene = load_scene(builtin_scene(case.base))
    for dotted, value in case.updates.items():
        scene = _set(scene, dotted, value)
    omega = scene.drum.omega
    if case.tilt_phases:
        transient = max(57.0, TILT_ANGLE / omega + 40.0)
        cycle = AVALANCHE_CYCLE_ANGLE / omega + 30.0
        average = min(1200.0, max(100.0, 5.0 * cycle))
        scene = _set(scene, "phases.transient", Duration(seconds=round(_seconds(scene, transient), 4)))
        scene = _set(scene, "phases.average", Duration(seconds=round(_seconds(scene, average), 4)))
        scene = _set(scene, "numerics.dump_interval",
                     Duration(seconds=round(_seconds(scene, average / case.frames), 5)))
    dt = scene.contact_times.timestep_si
    unit = physics.time_unit_si(scene.grains.diameter_m)
    fill = plan_fill(scene, dt)
    needed = (fill.batches * fill.every_steps + math.ceil(SETTLE_TIME * unit / dt)) * dt
    if scene.phases.fill.to_seconds(scene.drum.omega / unit) < 1.05 * needed:
        scene = _set(scene, "phases.fill", Duration(seconds=round(1.1 * needed, 4)))
    try:
        parse_scene(scene.to_dict())
        outside = None
    except SceneError as exc:
        outside = str(exc)
    return scene, outside


# --- running ------------------------------------------------------------------------------


def _failure_details(rundir: Path, derived: dict) -> dict:
    rows, _, _ = merged_rows(previous_logs(rundir))
    if not rows:
        return {"failed_step": 0, "failed_phase": "fill", "atoms_last": 0}
    last = rows[-1]
    return {
        "failed_step": last.step,
        "failed_phase": "fill" if last.step <= derived["steps"]["fill"] else "rotating",
        "atoms_last": last.atoms,
        "atoms_most": max(row.atoms for row in rows),
        "ke_last_j": last.ke,
    }


def surface_shape(rundir: Path, scene: Scene) -> dict:
    """Shape of the mean free surface over the averaging phase, from the dumps.

    In each frame the central stretch of the surface (half its chord) is
    found by :func:`postproc.geometry.find_free_surface`; along that line,
    columns 1.5 d wide across 90% of the chord are given the height that
    their grains would fill if packed as the bed packs on average, above the
    drum wall. The heights are averaged over the frames.

    Returns the RMS of the central half's heights about their line
    (flatness at the centre), the largest distance of the heights from the
    central line across the chord (an S-shaped or curved surface), the
    cubic and quadratic parts of a cubic fit across the chord at its ends
    (S shape and bulge, in d), and the angles of the central line and of
    the whole chord.
    """
    from postproc.dumps import read_dumps, scan_dumps
    from postproc.errors import PostprocError
    from postproc.geometry import DrumGeometry, find_free_surface

    rendered = read_scene(rundir, require=("steps", "particle_count"))
    start = rendered.average_start
    files = sorted((rundir / "dumps").glob("drum.*.bin"))
    headers = [h for h in scan_dumps(files) if h.step > start]
    if not headers:
        return {"surface_note": "no dumps in the averaging phase"}
    geometry = DrumGeometry.from_scene(rundir)
    radius, thickness = scene.drum.radius, scene.drum.thickness
    settled = read_diagnostics(rundir, require=("fill_fraction_settled",)).fill_fraction_settled
    count = rendered.particle_count
    packing = count * (math.pi / 6.0) / (thickness * settled * math.pi * radius**2)
    width = 1.5
    sums, weights, thetas, failures = None, None, [], 0
    previous = None
    for frame in read_dumps(headers=headers, paths=files, reader="binary"):
        plane = geometry.to_plane(frame)
        try:
            chord_guess = math.sqrt(max(radius**2 - (previous.offset if previous else 0.0) ** 2, 4.0))
            surface = find_free_surface(plane, thickness, fit_half_length=max(1.5, 0.5 * chord_guess),
                                        column_width=min(2.0, max(1.0, 0.2 * chord_guess)), initial=previous)
        except PostprocError:
            failures += 1
            continue
        previous = surface
        half_chord = math.sqrt(max(radius**2 - surface.offset**2, 1.0))
        edges = np.arange(-0.9 * half_chord, 0.9 * half_chord + 1e-9, width)
        if edges.size < 4:
            edges = np.linspace(-0.9 * half_chord, 0.9 * half_chord, 4)
        if sums is None or sums.size != edges.size - 1:
            sums, weights, fixed_edges = np.zeros(edges.size - 1), np.zeros(edges.size - 1), edges / half_chord
        edges = fixed_edges * half_chord
        x, _ = surface.coordinates(plane.X, plane.Y)
        counts, _ = np.histogram(x, bins=edges)
        centres = 0.5 * (edges[:-1] + edges[1:])
        wall = -surface.offset - np.sqrt(np.maximum(radius**2 - centres**2, 0.0))
        heights = wall + counts * (math.pi / 6.0) / (packing * thickness * np.diff(edges))
        sums += heights
        weights += 1.0
        thetas.append(surface.theta_deg)
    if sums is None or not weights.any():
        return {"surface_note": f"no free surface found in {failures} frames"}
    heights = sums / weights
    u = 0.5 * (fixed_edges[:-1] + fixed_edges[1:])  # position along the chord, -0.9..0.9 of the half chord
    half_chord = radius * math.sqrt(max(1.0 - (heights.mean() / radius) ** 2, 0.01))
    x = u * half_chord
    central = np.abs(u) <= 0.5
    line = np.polyfit(x[central], heights[central], 1) if central.sum() >= 2 else np.polyfit(x, heights, 1)
    central_rms = float(np.sqrt(np.mean((heights[central] - np.polyval(line, x[central])) ** 2)))
    deviation = float(np.max(np.abs(heights - np.polyval(line, x))))
    cubic = np.polyfit(x, heights, 3) if x.size >= 4 else np.array([0.0, 0.0, *line])
    chord = np.polyfit(x, heights, 1)
    end = x.max()
    return {
        "surface_frames": int(weights.max()),
        "surface_frames_failed": failures,
        "surface_central_rms": central_rms,
        "surface_deviation": deviation,
        "surface_s_amplitude": float(cubic[0] * end**3),
        "surface_bulge": float(cubic[1] * end**2),
        "surface_theta_centre_deg": float(np.median(thetas)) if thetas else None,
        "surface_theta_chord_deg": float(np.median(thetas) + math.degrees(math.atan(chord[0]) - math.atan(line[0])))
        if thetas else None,
        "surface_heights": [round(float(h), 3) for h in heights],
        "surface_positions": [round(float(v), 3) for v in u],
    }


def run_one(case: Case, workdir: Path, log) -> dict:
    rundir = workdir / case.group / case.name
    record_path = rundir / "record.json"
    if record_path.exists():
        return json.loads(record_path.read_text())
    scene, outside = build_scene(case)
    if rundir.exists():
        shutil.rmtree(rundir)
    render_deck(scene, rundir, dump_format="binary")
    rendered = read_scene(rundir, require=("steps", "particle_count"))
    record: dict[str, Any] = {"group": case.group, "case": case.name, "updates": case.updates,
                              "inside_schema": outside is None, "schema_refusal": outside, "notes": case.notes}
    cpu0, wall0 = children_cpu_s(), time.monotonic()
    with open(rundir / "progress.txt", "w") as progress:
        try:
            diagnostics = run_case(rundir, nprocs=1, force=True, progress_stream=progress)
            record["status"] = "finished"
        except DrumflowError as exc:
            diagnostics = None
            record["status"] = "failed"
            record["failure"] = str(exc).replace(str(rundir), "<case>")
            record.update(_failure_details(rundir, rendered.derived))
    record["cpu_s"] = round(children_cpu_s() - cpu0, 2)
    record["wall_s"] = round(time.monotonic() - wall0, 2)
    record["steps_total"] = rendered.steps.total
    record["particle_count"] = rendered.particle_count
    if diagnostics is not None:
        try:
            record.update(surface_shape(rundir, scene))
        except Exception as exc:  # noqa: BLE001 - a benchmark keeps going and says why
            record["surface_note"] = f"surface not measured: {type(exc).__name__}: {exc}"
    shutil.rmtree(rundir / "dumps", ignore_errors=True)
    shutil.rmtree(rundir / "restart", ignore_errors=True)
    write_json(record_path, record)
    log(f"{case.group}/{case.name}: {record['status']}"
        + (f" ({record.get('failure')})" if record["status"] == "failed" else "")
        + f", {record['cpu_s']} core-s")
    return record


# --- the table ------------------------------------------------------------------------------

COLUMNS = [
    "group", "case", "status", "failure", "failed_phase", "failed_step", "steps_total", "cpu_s",
    "particle_count", "radius", "thickness", "fill_fraction_requested", "omega", "froude", "restitution",
    "youngs_modulus_pa", "timestep_fraction_rayleigh", "timestep_fraction_hertz", "inside_schema",
    "theta_deg", "theta_std_deg", "wall_slip_ratio", "fill_fraction", "fill_fraction_settled",
    "kinetic_energy_settled", "kinetic_energy_steady",
    "revolutions_averaged", "theta_rate_skewness", "rigid_rise_fraction", "avalanche_count",
    "avalanche_drop_deg", "centroid_distance_ratio",
    "surface_central_rms", "surface_deviation", "surface_s_amplitude", "surface_bulge",
    "surface_theta_centre_deg", "surface_theta_chord_deg",
    "measured_regime", "measured_flags", "predicted_regime", "predicted_flags",
]


def _round(value):
    if isinstance(value, float):
        return float(f"{value:.4g}")
    return value


def table_row(rundir: Path) -> dict:
    record = json.loads((rundir / "record.json").read_text())
    data = read_scene(rundir).as_dict()
    scene, derived = data["scene"], data["derived"]
    row = {key: record.get(key) for key in COLUMNS if key in record}
    row.update({
        "radius": scene["drum"]["radius"], "thickness": scene["drum"]["thickness"],
        "fill_fraction_requested": scene["drum"]["fill_fraction"], "omega": scene["drum"]["omega"],
        "froude": scene["drum"]["omega"] ** 2 * scene["drum"]["radius"],
        "restitution": scene["grains"]["restitution"], "youngs_modulus_pa": scene["grains"]["youngs_modulus_pa"],
        "timestep_fraction_rayleigh": derived["timestep_fraction_rayleigh"],
        "timestep_fraction_hertz": derived["timestep_fraction_hertz"],
    })
    try:
        predicted = predict_regime(parse_scene(scene, source="scene.json"))
    except SceneError as exc:
        predicted = None
        row["predicted_regime"] = "refused"
        row["predicted_flags"] = str(exc).removeprefix("scene.json: ")
    if predicted is not None:
        row["predicted_regime"] = predicted.regime
        row["predicted_flags"] = " ".join(predicted.flags)
    if record["status"] == "finished":
        # Rebuilt from the logs with the current code, so that a change of the detector needs no new run.
        rows, loops, _ = merged_rows(previous_logs(rundir))
        diagnostics = compute_diagnostics(data, rows, loops, resumed_from=[], wall_time_s=0.0, nprocs=1)
        for key in ("theta_deg", "theta_std_deg", "wall_slip_ratio", "fill_fraction", "fill_fraction_settled",
                    "kinetic_energy_settled"):
            row[key] = diagnostics[key]
        series = diagnostics["series"]
        window = [i for i, t in enumerate(series["time"])
                  if diagnostics["steady_window"][0] <= t <= diagnostics["steady_window"][1]]
        row["kinetic_energy_steady"] = float(np.mean([series["kinetic_energy"][i] for i in window]))
        row.update({key: value for key, value in diagnostics["flow_regime_measures"].items() if key in COLUMNS})
        row["measured_regime"] = diagnostics["flow_regime"]
        row["measured_flags"] = " ".join(diagnostics["flow_regime_flags"])
    return {key: _round(row.get(key)) for key in COLUMNS}


def write_table(workdir: Path, output: Path) -> list[dict]:
    rows = [table_row(path.parent) for path in sorted(workdir.glob("*/*/record.json"))]
    output.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(output) as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return rows


def _series(workdir: Path, group: str, case: str) -> tuple[np.ndarray, np.ndarray] | None:
    rundir = workdir / group / case
    if not (rundir / "record.json").exists() or json.loads((rundir / "record.json").read_text())["status"] != "finished":
        return None
    data = read_scene(rundir).as_dict()
    rows, loops, _ = merged_rows(previous_logs(rundir))
    diagnostics = compute_diagnostics(data, rows, loops, resumed_from=[], wall_time_s=0.0, nprocs=1)
    series = diagnostics["series"]
    return np.array(series["time"]), np.array(series["theta_deg"])


def write_figure(workdir: Path, table: Path, output: Path) -> None:
    """Three panels: theta(t) across the regimes, the regime measures against Fr, the time step."""
    import pandas as pd
    from matplotlib.figure import Figure

    rows = pd.read_csv(table)
    fig = Figure(figsize=(15, 4.6), layout="constrained")
    ax_theta, ax_froude, ax_dt = fig.subplots(1, 3)
    for group, case, label in (("omega", "omega0.002", "H = 10 d, Omega = 0.002: avalanching"),
                               ("omega", "omega0.03", "H = 10 d, Omega = 0.03: rolling"),
                               ("omega_h20", "h20_omega0.001", "H = 20 d, Omega = 0.001: avalanching"),
                               ("omega_h20", "h20_omega0.003", "H = 20 d, Omega = 0.003: rolling")):
        found = _series(workdir, group, case)
        if found is None:
            continue
        t, theta = found
        keep = t >= 0
        ax_theta.plot(t[keep], theta[keep], lw=0.8, label=label)
    ax_theta.set(xlabel="time since the drum started (sqrt(d/g))", ylabel="theta from the centroid (deg)",
                 title="the sawtooth of avalanches, and rolling", xlim=(0, 1200), ylim=(20, 50))
    if ax_theta.lines:
        ax_theta.legend(fontsize=8)

    omega = rows[(rows.group == "omega") & (rows.status == "finished") & (rows.froude > 0)].sort_values("froude")
    ax_froude.semilogx(omega.froude, omega.rigid_rise_fraction, "o-", label="time theta rises with the drum")
    ax_froude.semilogx(omega.froude, omega.centroid_distance_ratio, "s-", label="centroid distance / settled")
    surface = omega[omega.measured_regime.isin(["avalanching", "rolling"])]
    ax_froude.semilogx(surface.froude, 10 * surface.surface_s_amplitude / surface.radius, "^-",
                       label="10 x the S of the surface (cubic part at the chord's ends) / H")
    h20 = rows[(rows.group == "omega_h20") & (rows.status == "finished")].sort_values("froude")
    if len(h20):
        ax_froude.semilogx(h20.froude, h20.rigid_rise_fraction, "o--", color="C0", mfc="none",
                           label="time theta rises with the drum, H = 20 d")
    for name, value in (("cascading", "FROUDE_CASCADING"), ("cataracting", "FROUDE_CATARACTING"),
                        ("centrifuging", "FROUDE_CENTRIFUGING")):
        ax_froude.axvline(getattr(regimes, value), color="0.6", lw=0.8, ls=":")
        ax_froude.text(getattr(regimes, value), 1.13, name, fontsize=7, rotation=90, va="top", ha="right")
    ax_froude.set(xlabel="Froude number Omega^2 H", ylabel="measure", title="H = 10 d: the regimes by Froude number",
                  ylim=(-0.1, 1.2))
    ax_froude.legend(fontsize=7)

    steps = rows[rows.group == "timestep"]
    for k, (modulus, group) in enumerate(steps.groupby("youngs_modulus_pa")):
        done = group[group.status == "finished"]
        lost = group[group.status == "failed"]
        colour = f"C{k}"
        ax_dt.semilogy(done.timestep_fraction_hertz, done.kinetic_energy_settled.clip(lower=1e-16), "o",
                       color=colour, label=f"E = {modulus:.0e} Pa: kinetic energy of the settled bed")
        if len(lost):
            ax_dt.semilogy(lost.timestep_fraction_hertz, np.full(len(lost), 1.0), "x", color=colour, ms=9,
                           label=f"E = {modulus:.0e} Pa: grains lost")
    ax_dt.set(xlabel="time step / Hertz time at the impact speed", ylabel="m g d per grain",
              title="time step: the bed heats, then grains are lost")
    ax_dt.legend(fontsize=7)
    output.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(output, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the cases of some groups (resumable)")
    run.add_argument("--groups", default=",".join(GROUPS), help=f"comma-separated, of {', '.join(GROUPS)}")
    run.add_argument("--only", nargs="*", default=None, help="case names to run (default: all of the groups)")
    run.add_argument("--workdir", type=Path, default=DEFAULT_WORKDIR)
    table = sub.add_parser("table", help="rebuild the CSV and the figure from the case folders")
    table.add_argument("--workdir", type=Path, default=DEFAULT_WORKDIR)
    table.add_argument("-o", "--output", type=Path, default=DEFAULT_OUTPUT)
    table.add_argument("--figure", type=Path, default=DEFAULT_OUTPUT.with_suffix(".png"))
    args = parser.parse_args(argv)

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    if args.command == "run":
        groups = args.groups.split(",")
        unknown = [g for g in groups if g not in GROUPS]
        if unknown:
            parser.error(f"unknown group(s) {', '.join(unknown)}; known: {', '.join(GROUPS)}")
        cases = all_cases(groups)
        if args.only:
            unknown = sorted(set(args.only) - {c.name for c in cases})
            if unknown:
                parser.error(f"--only: no case {', '.join(unknown)} in the groups {', '.join(groups)}")
            cases = [c for c in cases if c.name in set(args.only)]
        total = 0.0
        for case in cases:
            record = run_one(case, args.workdir, log)
            total += record.get("cpu_s", 0.0)
        log(f"{len(cases)} cases, {total:.0f} core-s in their records")
    else:
        if not any(args.workdir.glob("*/*/record.json")):
            parser.error(f"--workdir {args.workdir}: no case folder with a record.json (run some cases first)")
        check_output_path(args.output)
        check_output_path(args.figure)
        rows = write_table(args.workdir, args.output)
        write_figure(args.workdir, args.output, args.figure)
        log(f"wrote {len(rows)} rows to {args.output} and the figure {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
