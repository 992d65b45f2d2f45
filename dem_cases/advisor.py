r"""The cheapest DEM settings whose measured shifts stay within a tolerance: ``python -m dem_cases advise``.

The advisor answers from the measured speed/accuracy table
(``benchmarks/results/tradeoff.csv``, :data:`TABLE`; ``docs/tradeoff.md``),
in which each knob was moved alone from a reference drum and its shifts on
gamma0, lambda, theta and the creep decay length measured over seeds, with
95% intervals. A setting is admissible for a quantity when the 95% interval
of its relative shift lies within +-tolerance: the verdicts' rule. The
advisor

1. takes, for each knob it may change (:data:`ADVISABLE`), the cheapest
   measured value admissible for every quantity asked for;
2. combines them, cheapest saving first, while the shifts' 95% bounds,
   added (the knobs were measured one at a time, so their effects are
   assumed to add, and the advisor says so), stay within the tolerance, and
   while the scene still validates (a softer grain tightens the Hertz
   bound on the time step);
3. prints the scene's settings beside the advised ones, the estimated
   speed-up (core-seconds of :func:`dem_cases.regimes.estimate_cost`, times
   the measured per-step cost of the contact law and rolling friction), and
   every way the scene differs from the drum the table was measured on:
   those shifts are carried over, not measured, and it says so.

It never changes what defines the drum (radius, gap, fill, rate, grains'
restitution and friction, end walls): those are the physics asked for.

Examples
--------
>>> from dem_cases.spec import builtin_scene, load_scene
>>> advice = advise(load_scene(builtin_scene("default")), 0.05, ["gamma0"], table=_EXAMPLE_TABLE)
>>> advice.overrides
{'numerics.timestep_fraction': 0.12}
>>> round(advice.speedup, 2)
2.0
"""

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dem_cases import physics
from dem_cases.errors import SceneError
from dem_cases.regimes import estimate_cost
from dem_cases.spec import Scene, parse_scene

__all__ = ["ADVISABLE", "QUANTITIES", "TABLE", "Advice", "AdviceError", "advise", "read_table"]

TABLE = Path(__file__).with_name("tradeoff.csv")
"""The measured table: a symbolic link to ``benchmarks/results/tradeoff.csv`` (package data in a wheel)."""

QUANTITIES = {"gamma0": "gamma0", "lam": "lam", "lambda": "lam", "theta": "theta", "theta_deg": "theta",
              "decay_length": "decay", "decay": "decay"}
"""Names a user may give (``--quantities``) and the table's short name of each."""

DEFAULT_QUANTITIES = ("gamma0", "theta", "decay_length")

ADVISABLE = {
    "timestep_fraction": "numerics.timestep_fraction",
    "youngs_modulus_pa": "grains.youngs_modulus_pa",
    "contact_model": "grains.contact_model",
    "rolling_friction": "friction.rolling",
    "average_seconds": "phases.average",
}
"""The knobs the advisor may move, and the scene field each sets."""

PER_STEP_KNOBS = ("contact_model", "rolling_friction")
"""Knobs that change the cost of a step, not the number of steps: their measured cost ratio is applied."""

REFERENCE = {"drum.radius": 20.0, "drum.thickness": 2.33, "drum.fill_fraction": 0.5, "drum.omega": 0.02,
             "drum.end_walls": "rotating", "grains.restitution": 0.6, "grains.poisson_ratio": 0.3,
             "friction.particle_particle": 0.4, "friction.particle_drum": 0.8,
             "friction.particle_end_wall": 0.3}
"""The drum the table was measured on (the default scene at Omega = 0.02): what the advice holds for."""

MEASURED_RANGE = {"drum.radius": ("drum_radius", 12.0, 30.0), "grains.restitution": ("restitution", 0.1, 0.99)}
"""Drum fields the table also moved, with the range moved over: inside it the scene is near what was measured."""


class AdviceError(SceneError):
    """The table cannot be read, or a request cannot be answered from it (one line)."""


@dataclass(frozen=True)
class Choice:
    """One knob's advised value, with its cost ratio and the measured shifts behind it."""

    knob: str
    scene_value: Any
    value: Any
    cost_ratio: float
    shifts: dict
    """Per quantity: (relative shift, 95% low, 95% high)."""


@dataclass
class Advice:
    """What :func:`advise` found."""

    tolerance: float
    quantities: tuple[str, ...]
    choices: list[Choice] = field(default_factory=list)
    rejected: list[str] = field(default_factory=list)
    differences: list[str] = field(default_factory=list)
    speedup: float = 1.0
    scene_core_s: float = math.nan
    advised_core_s: float = math.nan
    combined: dict = field(default_factory=dict)

    @property
    def overrides(self) -> dict:
        """The scene fields to set, as dotted names (a campaign's ``set``)."""
        return _overrides(self.choices)

    @property
    def extrapolated(self) -> bool:
        """Whether the scene differs from the drum the table was measured on."""
        return bool(self.differences)

    def lines(self) -> list[str]:
        """The advice as readable lines."""
        asked = ", ".join(self.quantities)
        out = [f"tolerance: {self.tolerance:g} (95% interval of each shift within +-{self.tolerance:g}) on {asked}"]
        for text in self.differences:
            out.append(f"outside what was measured: {text}")
        if not self.choices:
            out.append("advice: keep the scene's settings; no cheaper measured setting stays within the tolerance")
        for c in self.choices:
            shifts = "; ".join(f"{q} {s[0]:+.3f} ({s[1]:+.3f} to {s[2]:+.3f})" for q, s in c.shifts.items())
            out.append(f"advice: {c.knob} {c.scene_value} -> {c.value} (cost x{c.cost_ratio:.2f} measured; {shifts})")
        for text in self.rejected:
            out.append(f"not advised: {text}")
        if len(self.choices) > 1:
            bounds = "; ".join(f"{q} {lo:+.3f} to {hi:+.3f}" for q, (lo, hi) in self.combined.items())
            out.append("combined: measured one knob at a time; their shifts assumed to add, 95% bounds summed: "
                       + bounds)
        out.append(f"speed-up: {self.speedup:.2f}x ({self.scene_core_s:,.0f} -> {self.advised_core_s:,.0f}"
                   " estimated core-seconds)")
        return out

    def to_dict(self) -> dict:
        return {"tolerance": self.tolerance, "quantities": list(self.quantities), "overrides": self.overrides,
                "speedup": self.speedup, "scene_core_s": self.scene_core_s, "advised_core_s": self.advised_core_s,
                "extrapolated": self.extrapolated, "outside_measured": self.differences,
                "choices": [{"knob": c.knob, "scene_value": c.scene_value, "value": c.value,
                             "cost_ratio": c.cost_ratio, "shifts": c.shifts} for c in self.choices],
                "not_advised": self.rejected}


def read_table(path: Path | str = TABLE) -> list[dict]:
    """The rows of a tradeoff table, with numbers as floats (NaN where empty).

    Raises
    ------
    AdviceError
        If the file is missing or lacks a column the advisor reads.
    """
    path = Path(path)
    try:
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise AdviceError(f"{path}: cannot read the tradeoff table ({exc})") from None
    needed = ["knob", "value", "cpu_ratio", "n_seeds"] + [
        f"{kind}_{short}" for short in set(QUANTITIES.values()) for kind in ("rel", "rel_lo", "rel_hi")]
    if not rows or any(name not in rows[0] for name in needed):
        missing = next((name for name in needed if not rows or name not in rows[0]), "rows")
        raise AdviceError(f"{path}: not a tradeoff table (no {missing!r} column)")
    out = []
    for number, row in enumerate(rows, start=2):
        parsed = dict(row)
        for name in needed[2:]:
            try:
                parsed[name] = float(row[name]) if row[name] not in ("", None) else math.nan
            except ValueError:
                raise AdviceError(f"{path}: line {number}: {name}={row[name]!r} is not a number") from None
        out.append(parsed)
    return out


def _scene_value(scene: Scene, knob: str):
    if knob == "timestep_fraction":
        return scene.numerics.timestep_fraction
    if knob == "youngs_modulus_pa":
        return scene.grains.youngs_modulus_pa
    if knob == "contact_model":
        return scene.grains.contact_model or "hertz"
    if knob == "rolling_friction":
        return scene.friction.rolling
    if knob == "average_seconds":
        return scene.phases.average.to_seconds(scene.drum.omega / physics.time_unit_si(scene.grains.diameter_m))
    raise KeyError(knob)


def _table_value(text: str):
    """A table cell's value: a number where it reads as one (``0.12``), else the word (``hooke``)."""
    try:
        return float(text)
    except ValueError:
        return text


def _differences(scene: Scene) -> list[str]:
    data = scene.to_dict()
    out = []
    for dotted, measured in REFERENCE.items():
        group, name = dotted.split(".")
        value = data[group].get(name)
        if isinstance(measured, float) and isinstance(value, float) and math.isclose(value, measured, rel_tol=1e-6):
            continue
        if value == measured:
            continue
        if dotted in MEASURED_RANGE:
            _, lo, hi = MEASURED_RANGE[dotted]
            where = f"inside the range {lo:g}-{hi:g} the table moved it over" if lo <= value <= hi else \
                f"outside the range {lo:g}-{hi:g} the table moved it over"
            out.append(f"{dotted} = {value} (measured at {measured}; {where}, one knob at a time)")
        else:
            out.append(f"{dotted} = {value} (measured at {measured} only): the shifts are carried over unmeasured")
    return out


def _admissible(row: dict, quantities: Sequence[str], tolerance: float) -> dict | None:
    shifts = {}
    for q in quantities:
        short = QUANTITIES[q]
        rel, lo, hi = row[f"rel_{short}"], row[f"rel_lo_{short}"], row[f"rel_hi_{short}"]
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < -tolerance or hi > tolerance:
            return None
        shifts[q] = (rel, lo, hi)
    return shifts


def _apply(scene: Scene, overrides: dict) -> Scene:
    data = scene.to_dict()
    for dotted, value in overrides.items():
        group, name = dotted.split(".")
        if value is None:
            data[group].pop(name, None)
        else:
            data[group][name] = value
    return parse_scene(data, source="advised scene")


def _estimated_core_s(scene: Scene, choices: Sequence[Choice]) -> float:
    factor = math.prod(c.cost_ratio for c in choices if c.knob in PER_STEP_KNOBS)
    return estimate_cost(scene).core_seconds * factor


def advise(scene: Scene, tolerance: float, quantities: Sequence[str] = DEFAULT_QUANTITIES,
           table: Path | str | list[dict] = TABLE) -> Advice:
    """The cheapest settings for `scene` whose measured shifts stay within `tolerance` (see the module).

    Parameters
    ----------
    scene : Scene
    tolerance : float
        Largest relative shift allowed (0.05: 5%), in (0, 1).
    quantities : sequence of str
        Of :data:`QUANTITIES`.
    table : path or rows
        The tradeoff table (default :data:`TABLE`).

    Raises
    ------
    AdviceError
        For a tolerance or quantity outside what is allowed, or an unreadable table.
    """
    if not (0.0 < tolerance < 1.0):
        raise AdviceError(f"--tolerance {tolerance!r} must lie between 0 and 1 (0.05 is 5%)")
    unknown = [q for q in quantities if q not in QUANTITIES]
    if unknown or not quantities:
        raise AdviceError(f"--quantities {','.join(quantities)!r}: allowed: {', '.join(sorted(QUANTITIES))}")
    rows = table if isinstance(table, list) else read_table(table)
    advice = Advice(tolerance=tolerance, quantities=tuple(quantities), differences=_differences(scene))
    base_cost = estimate_cost(scene).core_seconds
    candidates: list[list[Choice]] = []  # per knob, its admissible values, the cheapest first
    for knob, field_name in ADVISABLE.items():
        current = _scene_value(scene, knob)
        admissible = []
        for row in rows:
            if row["knob"] != knob or not math.isfinite(row["cpu_ratio"]):
                continue
            value = _table_value(row["value"])
            shifts = _admissible(row, quantities, tolerance)
            if knob == "rolling_friction":
                # The table measured turning it on; turning off the same value is the same shift, reversed.
                if current is None or not math.isclose(current, float(value)):
                    continue
                choice_value, ratio = "off", 1.0 / row["cpu_ratio"]
            else:
                if value == current:
                    continue
                choice_value = value
                try:
                    trial = _apply(scene, {field_name: _override(knob, value)})
                except SceneError as exc:
                    advice.rejected.append(f"{knob} = {value}: {exc}")
                    continue
                ratio = row["cpu_ratio"] if knob in PER_STEP_KNOBS else estimate_cost(trial).core_seconds / base_cost
            if shifts is None or ratio >= 1.0:
                continue
            if knob == "average_seconds" and float(value) >= current:
                continue
            admissible.append(Choice(knob, current, choice_value, ratio, shifts))
        if admissible:
            candidates.append(sorted(admissible, key=lambda c: c.cost_ratio))
    # Combine, the knob with the largest saving first, while the summed bounds stay within the tolerance;
    # a knob whose cheapest value would pass them tries its next cheapest.
    combined = {q: (0.0, 0.0) for q in quantities}
    for values in sorted(candidates, key=lambda values: values[0].cost_ratio):
        for choice in values:
            trial_bounds = {q: (combined[q][0] + min(0.0, choice.shifts[q][1]),
                                combined[q][1] + max(0.0, choice.shifts[q][2])) for q in quantities}
            if any(lo < -tolerance or hi > tolerance for lo, hi in trial_bounds.values()):
                advice.rejected.append(f"{choice.knob} = {choice.value} as well: the summed 95% bounds would pass"
                                       f" +-{tolerance:g}")
                continue
            try:
                _apply(scene, _overrides(advice.choices + [choice]))
            except SceneError as exc:
                advice.rejected.append(f"{choice.knob} = {choice.value} with the others: {exc}")
                continue
            advice.choices.append(choice)
            combined = trial_bounds
            break
    advice.combined = combined
    advised = _apply(scene, advice.overrides)
    advice.scene_core_s = base_cost
    advice.advised_core_s = _estimated_core_s(advised, advice.choices)
    advice.speedup = advice.scene_core_s / advice.advised_core_s
    return advice


def _override(knob: str, value):
    if knob == "average_seconds":
        return {"seconds": float(value)}
    if knob == "rolling_friction":
        return None
    return value


def _overrides(choices: Sequence[Choice]) -> dict:
    return {ADVISABLE[c.knob]: _override(c.knob, c.value) for c in choices}


_EXAMPLE_TABLE = [
    {"knob": "reference", "value": "reference", "cpu_ratio": 1.0, "n_seeds": 6.0,
     **{f"{k}_{q}": math.nan for q in ("gamma0", "lam", "theta", "decay") for k in ("rel", "rel_lo", "rel_hi")}},
    {"knob": "timestep_fraction", "value": "0.12", "cpu_ratio": 0.55, "n_seeds": 5.0,
     **{f"{k}_{q}": v for q in ("gamma0", "lam", "theta", "decay")
        for k, v in (("rel", 0.01), ("rel_lo", -0.02), ("rel_hi", 0.04))}},
    {"knob": "timestep_fraction", "value": "0.18", "cpu_ratio": 0.4, "n_seeds": 5.0,
     **{f"{k}_{q}": v for q in ("gamma0", "lam", "theta", "decay")
        for k, v in (("rel", 0.05), ("rel_lo", 0.01), ("rel_hi", 0.09))}},
]
"""A two-row table for the module's example."""
