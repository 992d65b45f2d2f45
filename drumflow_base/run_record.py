"""A run folder's two records, read once and checked: ``scene.json`` and ``diagnostics.json``.

A drumflow run folder carries two JSON files that everything downstream of
the DEM reads:

``scene.json``
    Written by :func:`dem_cases.deck.render_deck` when the case is rendered:
    the resolved scene (``scene``) and the SI and step values derived from it
    (``derived``: grain diameter, drum, time step, step counts, dump layout;
    ``docs/dem.md``). Read here by :func:`read_scene` into a
    :class:`SceneRecord`.
``diagnostics.json``
    Written by :func:`dem_cases.runner.run_case` when every step of the run
    is done: what the run did (steps, grains kept, the free-surface angle,
    the flow regime) and what it cost, ``cpu_time_s`` above all. Read here
    by :func:`read_diagnostics` into a :class:`DiagnosticsRecord`.

Every field a reader uses is a typed attribute; a field the file does not
hold is None, since files written by other tools (the synthetic drum of
:mod:`postproc.synthetic`, tests, older run folders) hold only some. A
reader names the fields it cannot do without (``require=``). A missing
file, a file that is not JSON, a field of the wrong type or a required
field that is absent is one :class:`RunRecordError` naming the file and the
field, never a traceback.

The CPU seconds of a run are counted one way, the runner's: user and system
time of LIGGGHTS and every process under it (MPI's ranks), from the
kernel's accounting of reaped children (:func:`children_cpu_s`), written as
``cpu_time_s``. Snakemake's benchmark ``cpu_time`` samples the job's
processes (every 30 s after its first 30) and misses the end of the job, so
it serves as a cross-check only.
"""

from __future__ import annotations

import json
import resource
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from drumflow_base.errors import DrumflowError

__all__ = ["DIAGNOSTICS_NAME", "SCENE_NAME", "DiagnosticsRecord", "RunRecordError", "SceneRecord", "Steps",
           "children_cpu_s", "read_diagnostics", "read_scene"]

SCENE_NAME = "scene.json"
DIAGNOSTICS_NAME = "diagnostics.json"


class RunRecordError(DrumflowError):
    """A run folder's ``scene.json`` or ``diagnostics.json`` that is missing or not as drumflow writes it.

    Attributes
    ----------
    path : Path
        The file.
    reason : str
        What is wrong with it, without the file's name.
    field : str or None
        The field at fault, dotted as in the file (``derived.steps.total``),
        or None when the file as a whole is at fault.
    """

    def __init__(self, path: str | Path, reason: str, field: str | None = None):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.field = Path(path), reason, field


@dataclass(frozen=True)
class Steps:
    """The step counts of a rendered deck's phases (``derived.steps``).

    Attributes
    ----------
    fill, transient, average : int
        Steps of the fill (drum at rest), of the transient after the drum
        starts to turn, and of the averaging phase (its ``max`` for a run
        that averages until its errors are met).
    total : int
        The deck's last step: their sum.
    """

    fill: int
    transient: int
    average: int
    total: int


# -- kinds of field: each takes the value as JSON gives it and returns it typed, or None if it is the wrong type --


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(value: Any) -> float | None:
    return float(value) if _is_number(value) else None


def _count(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _text(value: Any) -> str | None:
    return value if isinstance(value, str) else None


def _flag(value: Any) -> bool | None:
    return value if isinstance(value, bool) else None


def _block(value: Any) -> dict | None:
    return value if isinstance(value, dict) else None


def _vector(value: Any) -> tuple[float, float, float] | None:
    if isinstance(value, list) and len(value) == 3 and all(_is_number(v) for v in value):
        return tuple(float(v) for v in value)
    return None


def _names(value: Any) -> tuple[str, ...] | None:
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    return None


def _counts(value: Any) -> tuple[int, ...] | None:
    if isinstance(value, list) and all(_count(v) is not None for v in value):
        return tuple(value)
    return None


def _pair(value: Any) -> tuple[float, float] | None:
    if isinstance(value, list) and len(value) == 2 and all(_is_number(v) for v in value):
        return float(value[0]), float(value[1])
    return None


class _PartWrong(Exception):
    """Raised by a kind whose value is an object with one part wrong: that part's key, and what it holds."""

    def __init__(self, key: str, value: Any, expected: str):
        super().__init__(key)
        self.key, self.value, self.expected = key, value, expected


def _steps(value: Any) -> Steps | None:
    if not isinstance(value, dict):
        return None
    for key in ("fill", "transient", "average", "total"):
        if _count(value.get(key)) is None:
            raise _PartWrong(key, value.get(key), "a whole number")
    return Steps(value["fill"], value["transient"], value["average"], value["total"])


_EXPECTED = {_number: "a number", _count: "a whole number", _text: "a string", _flag: "true or false",
             _block: "an object", _vector: "a list of 3 numbers", _names: "a list of strings",
             _counts: "a list of whole numbers", _pair: "a list of 2 numbers",
             _steps: "an object of fill, transient, average and total steps"}
"""What each kind of field must be, for the error that says it is not."""


def _at(where: str, kind) -> Any:
    """A field of a record: read from `where` in the file (dotted) by `kind`; None when the file has none."""
    return field(default=None, metadata={"at": where, "kind": kind})


@dataclass(frozen=True)
class SceneRecord:
    """A run folder's ``scene.json``: the resolved scene and its derived SI values.

    Lengths without ``_si`` are in grain diameters d, rates in sqrt(g/d);
    the rest is SI, as :func:`dem_cases.deck.derive` writes them
    (``docs/dem.md``). An attribute is None where the file holds no such
    field.

    Attributes
    ----------
    path : Path
        The file read.
    scene : dict
        The resolved scene as written (``dem_cases.spec.Scene.to_dict``);
        empty when the file has none.
    derived : dict
        The ``derived`` block as written, every key of it.
    grain_diameter_si, gravity_si, time_unit_si, velocity_unit_si : float
        d (m), g (m/s^2), sqrt(d/g) (s) and sqrt(g d) (m/s).
    drum_radius, drum_thickness : float
        The drum's radius and its thickness along the axis (d).
    drum_radius_si, drum_thickness_si : float
        The same in m.
    drum_center_si : tuple of 3 float
        A point of the drum axis (m).
    drum_axis : str
        ``x``, ``y`` or ``z``.
    gravity_direction : tuple of 3 float
        The direction gravity pulls in.
    omega, omega_si : float
        The drum's rotation rate (sqrt(g/d); rad/s), positive
        counter-clockwise about the axis.
    timestep_si, rayleigh_time_si, hertz_time_si : float
        The time step, and the Rayleigh and Hertz contact times it is held
        under (s).
    timestep_fraction_rayleigh, timestep_fraction_hertz : float
        The time step over each.
    impact_speed_si : float
        The speed of the Hertz contact time (m/s).
    particle_count : int
        Grains inserted.
    packing_fraction : float
        The packing that sized the fill.
    particle_density_si, particle_mass_si : float
        Grain material density (kg/m^3) and mass (kg).
    steps : Steps
        The phases' step counts.
    schedule : dict
        The whole schedule (``dem_cases.schedule.Schedule.to_dict``).
    dump_every_steps : int
        Steps between dump frames.
    dump_format, dump_pattern : str
        ``text`` or ``binary``; the dump files relative to the run folder.
    dump_columns : tuple of str
        The per-atom columns of every dump.
    fill_key : str
        What decides the state after the fill, hashed: cases of one key can
        share a fill (:func:`dem_cases.fills.fill_key`).
    stop_check : dict
        Only for a run that averages until its errors are met: the errors
        asked for and the check steps.
    contact_dumps : dict
        Only with ``output.contacts``: the contact lists' layout
        (``docs/stress.md``).
    seed : int
        The scene's seed (``scene.seed``).
    pair_friction, wall_friction : float
        Grain-grain and grain-end-wall sliding friction coefficients
        (``scene.friction.particle_particle`` and ``particle_end_wall``).
    """

    path: Path
    scene: dict
    derived: dict
    grain_diameter_si: float | None = _at("derived.grain_diameter_si", _number)
    gravity_si: float | None = _at("derived.gravity_si", _number)
    time_unit_si: float | None = _at("derived.time_unit_si", _number)
    velocity_unit_si: float | None = _at("derived.velocity_unit_si", _number)
    drum_radius: float | None = _at("derived.drum_radius", _number)
    drum_radius_si: float | None = _at("derived.drum_radius_si", _number)
    drum_thickness: float | None = _at("derived.drum_thickness", _number)
    drum_thickness_si: float | None = _at("derived.drum_thickness_si", _number)
    drum_center_si: tuple[float, float, float] | None = _at("derived.drum_center_si", _vector)
    drum_axis: str | None = _at("derived.drum_axis", _text)
    gravity_direction: tuple[float, float, float] | None = _at("derived.gravity_direction", _vector)
    omega: float | None = _at("derived.omega", _number)
    omega_si: float | None = _at("derived.omega_si", _number)
    timestep_si: float | None = _at("derived.timestep_si", _number)
    timestep_fraction_rayleigh: float | None = _at("derived.timestep_fraction_rayleigh", _number)
    timestep_fraction_hertz: float | None = _at("derived.timestep_fraction_hertz", _number)
    rayleigh_time_si: float | None = _at("derived.rayleigh_time_si", _number)
    hertz_time_si: float | None = _at("derived.hertz_time_si", _number)
    impact_speed_si: float | None = _at("derived.impact_speed_si", _number)
    particle_count: int | None = _at("derived.particle_count", _count)
    packing_fraction: float | None = _at("derived.packing_fraction", _number)
    particle_density_si: float | None = _at("derived.particle_density_si", _number)
    particle_mass_si: float | None = _at("derived.particle_mass_si", _number)
    steps: Steps | None = _at("derived.steps", _steps)
    schedule: dict | None = _at("derived.schedule", _block)
    dump_every_steps: int | None = _at("derived.dump_every_steps", _count)
    dump_format: str | None = _at("derived.dump_format", _text)
    dump_pattern: str | None = _at("derived.dump_pattern", _text)
    dump_columns: tuple[str, ...] | None = _at("derived.dump_columns", _names)
    fill_key: str | None = _at("derived.fill_key", _text)
    stop_check: dict | None = _at("derived.stop_check", _block)
    contact_dumps: dict | None = _at("derived.contact_dumps", _block)
    seed: int | None = _at("scene.seed", _count)
    pair_friction: float | None = _at("scene.friction.particle_particle", _number)
    wall_friction: float | None = _at("scene.friction.particle_end_wall", _number)

    @property
    def average_start(self) -> int | None:
        """The step where averaging starts: after the fill and the transient (None without ``steps``)."""
        return None if self.steps is None else self.steps.fill + self.steps.transient

    def as_dict(self) -> dict:
        """The file's two blocks, ``{"scene": ..., "derived": ...}``, as the runner's functions take them."""
        return {"scene": self.scene, "derived": self.derived}


@dataclass(frozen=True)
class DiagnosticsRecord:
    """A finished run's ``diagnostics.json`` (the keys of ``docs/dem.md``).

    An attribute is None where the file holds no such field (or, for
    ``cpu_time_s``, holds null: the run was not measured).

    Attributes
    ----------
    path : Path
        The file read.
    data : dict
        Every key as written (the time series, the regime's measures ...).
    steps_done, steps_total : int
        The last step run (earlier than the deck's last for a run that
        stopped at its errors) and the deck's last step.
    atoms : int
        Grains in the turning drum.
    atoms_constant : bool
        Whether that count stayed the same throughout.
    resumed_from : tuple of int
        Steps the run resumed from, if it did.
    deck_sha256 : str
        The fingerprint of the deck that ran (``runner.deck_fingerprint``).
    cpu_time_s : float
        CPU seconds of the last attempt's LIGGGHTS processes, every rank
        (:func:`children_cpu_s`): the cost of the run.
    wall_time_s, liggghts_loop_time_s : float
        The last attempt's wall time, and LIGGGHTS' own loop time (s; wall
        time too, which inflates on a shared machine).
    particle_steps_per_second : float
        Grains times steps over the loop time.
    nprocs : int
        MPI processes of the last attempt.
    theta_deg, theta_std_deg : float
        The free-surface angle from the bed's centroid over the averaging
        phase, and its spread (degrees).
    fill_fraction, fill_fraction_requested, fill_fraction_settled : float
        The bed's fill of the drum while turning, as asked, and at rest after
        the fill.
    flow_regime : str
        The regime the run showed (static, avalanching, rolling,
        cataracting, centrifuging or unresolved).
    flow_regime_flags : tuple of str
        ``slipping`` where the bed slid on the drum wall.
    flow_regime_measures : dict
        The numbers that decided the regime.
    steady_window : tuple of float
        The averaging phase's first and last time (sqrt(d/g)).
    average_stop : dict
        Only for a run that averages until its errors are met: whether they
        were met, where it stopped, the averaging time against its maximum.
    series : dict
        The thermo time series (``time``, ``theta_deg``, ...), lists of numbers.
    """

    path: Path
    data: dict
    steps_done: int | None = _at("steps_done", _count)
    steps_total: int | None = _at("steps_total", _count)
    atoms: int | None = _at("atoms", _count)
    atoms_constant: bool | None = _at("atoms_constant", _flag)
    resumed_from: tuple[int, ...] | None = _at("resumed_from", _counts)
    deck_sha256: str | None = _at("deck_sha256", _text)
    cpu_time_s: float | None = _at("cpu_time_s", _number)
    wall_time_s: float | None = _at("wall_time_s", _number)
    liggghts_loop_time_s: float | None = _at("liggghts_loop_time_s", _number)
    particle_steps_per_second: float | None = _at("particle_steps_per_second", _number)
    nprocs: int | None = _at("nprocs", _count)
    theta_deg: float | None = _at("theta_deg", _number)
    theta_std_deg: float | None = _at("theta_std_deg", _number)
    fill_fraction: float | None = _at("fill_fraction", _number)
    fill_fraction_requested: float | None = _at("fill_fraction_requested", _number)
    fill_fraction_settled: float | None = _at("fill_fraction_settled", _number)
    flow_regime: str | None = _at("flow_regime", _text)
    flow_regime_flags: tuple[str, ...] | None = _at("flow_regime_flags", _names)
    flow_regime_measures: dict | None = _at("flow_regime_measures", _block)
    steady_window: tuple[float, float] | None = _at("steady_window", _pair)
    average_stop: dict | None = _at("average_stop", _block)
    series: dict | None = _at("series", _block)


def _locate(path: str | Path, name: str) -> Path:
    path = Path(path)
    return path / name if path.is_dir() else path


def _load(path: Path, missing: str) -> dict:
    """The JSON object in `path`, or RunRecordError."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunRecordError(path, f"not found; {missing}") from None
    except OSError as exc:
        raise RunRecordError(path, f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise RunRecordError(path, "not JSON (not UTF-8 text)") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise RunRecordError(path, f"not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise RunRecordError(path, f"not a drumflow {path.name} (a JSON {type(data).__name__}, not an object)")
    return data


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _fill(record_type, path: Path, content: dict, require, **given):
    """Build `record_type` from the file's `content`, each field from where its metadata says; check `require`."""
    known = {f.name: f for f in fields(record_type) if "at" in f.metadata}
    unknown = [name for name in require if name not in known]
    if unknown:
        raise ValueError(f"require={unknown[0]!r}: not a field of {record_type.__name__}")
    values = {}
    for name, spec in known.items():
        where, kind = spec.metadata["at"], spec.metadata["kind"]
        raw: Any = content
        for key in where.split("."):
            raw = raw.get(key) if isinstance(raw, dict) else None
        if raw is None:
            if name in require:
                raise RunRecordError(path, f"{where} is missing", where)
            values[name] = None
            continue
        try:
            typed = kind(raw)
        except _PartWrong as part:
            at = f"{where}.{part.key}"
            found = "missing" if part.value is None else f"{_short(part.value)}; expected {part.expected}"
            raise RunRecordError(path, f"{at} is {found}", at) from None
        if typed is None:
            raise RunRecordError(path, f"{where} is {_short(raw)}; expected {_EXPECTED[kind]}", where)
        values[name] = typed
    return record_type(path=path, **given, **values)


def read_scene(path: str | Path, *, require: tuple[str, ...] = ()) -> SceneRecord:
    """Read a run folder's ``scene.json`` (or the file itself).

    Parameters
    ----------
    path : path-like
        A run folder, or its ``scene.json``.
    require : tuple of str
        Names of :class:`SceneRecord` fields the caller cannot do without.

    Returns
    -------
    SceneRecord

    Raises
    ------
    RunRecordError
        If the file is missing or not JSON, has no ``derived`` block, holds a
        known field of the wrong type, or lacks a field in `require`.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> folder = tempfile.TemporaryDirectory()
    >>> derived = {"grain_diameter_si": 0.003, "steps": {"fill": 10, "transient": 5, "average": 20, "total": 35}}
    >>> _ = Path(folder.name, "scene.json").write_text(json.dumps({"scene": {"seed": 7}, "derived": derived}))
    >>> record = read_scene(folder.name, require=("steps",))
    >>> record.grain_diameter_si, record.steps.total, record.average_start, record.seed
    (0.003, 35, 15, 7)
    >>> record.timestep_si is None
    True
    >>> read_scene(folder.name, require=("timestep_si",))
    Traceback (most recent call last):
    ...
    drumflow_base.run_record.RunRecordError: .../scene.json: derived.timestep_si is missing
    >>> folder.cleanup()
    """
    path = _locate(path, SCENE_NAME)
    data = _load(path, "render the case first (python -m dem_cases render)")
    derived = data.get("derived")
    if not isinstance(derived, dict):
        raise RunRecordError(path, "no 'derived' block; not the scene.json of a drumflow run", "derived")
    scene = data.get("scene", {})
    if not isinstance(scene, dict):
        raise RunRecordError(path, f"scene is {_short(scene)}; expected an object", "scene")
    return _fill(SceneRecord, path, data, require, scene=scene, derived=derived)


def read_diagnostics(path: str | Path, *, require: tuple[str, ...] = ()) -> DiagnosticsRecord:
    """Read a run folder's ``diagnostics.json`` (or the file itself).

    Parameters
    ----------
    path : path-like
        A run folder, or its ``diagnostics.json``.
    require : tuple of str
        Names of :class:`DiagnosticsRecord` fields the caller cannot do without.

    Returns
    -------
    DiagnosticsRecord

    Raises
    ------
    RunRecordError
        If the file is missing or not JSON, holds a known field of the wrong
        type, or lacks a field in `require`.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> folder = tempfile.TemporaryDirectory()
    >>> path = Path(folder.name, "diagnostics.json")
    >>> _ = path.write_text(json.dumps({"cpu_time_s": 812.5, "steps_done": 4000}))
    >>> record = read_diagnostics(folder.name, require=("cpu_time_s",))
    >>> record.cpu_time_s, record.steps_done, record.flow_regime
    (812.5, 4000, None)
    >>> _ = path.write_text('{"cpu_time_s": "fast"}')
    >>> read_diagnostics(path)
    Traceback (most recent call last):
    ...
    drumflow_base.run_record.RunRecordError: .../diagnostics.json: cpu_time_s is 'fast'; expected a number
    >>> folder.cleanup()
    """
    path = _locate(path, DIAGNOSTICS_NAME)
    data = _load(path, "the run has not finished (python -m dem_cases run)")
    return _fill(DiagnosticsRecord, path, data, require, data=data)


def children_cpu_s() -> float:
    """User and system CPU seconds of this process's children that have ended and been waited for.

    The difference of two calls around a run of LIGGGHTS is the run's
    ``cpu_time_s``: the kernel counts a child's time, and that of every
    process under it that it waited for (``mpirun``'s ranks), once the
    child is reaped, however long it ran.

    Examples
    --------
    >>> import subprocess, sys
    >>> before = children_cpu_s()
    >>> _ = subprocess.run([sys.executable, "-c", "sum(range(10**6))"], check=True)
    >>> children_cpu_s() - before > 0.0
    True
    """
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime
