r"""Shared fills: cases with the same grains, drum and fill fill once and branch from the settled restart.

A fresh run (``in.drum``) fills the drum at rest, removes the static walls,
writes ``restart/drum.<fill>.restart`` and only then starts to turn. Nothing
before that restart depends on how fast the drum will turn or for how long,
so the cases of a rotation-rate sweep would all compute the same fill.
This module runs that fill once and lets each case start from its restart:

:func:`fill_key`
    What decides the state at the end of the fill, hashed: the drum without
    its rotation rate (radius, thickness, fill fraction, end walls), the
    grains, the friction, the time-step fraction and the packing that sizes
    the fill, ``phases.fill``, the seed, the fill's step count (rounded up
    to whole dump intervals, so the dump interval counts only through it),
    the characteristic velocity of a Hooke contact, the neighbour skin when
    the scene sets one, and the LIGGGHTS and drumflow versions. Not the rotation rate, the transient, the averaging,
    the dump interval or ``output``. The deck text is no key: ``physics.lmp``
    divides by the wall speed for its wall-slip diagnostic. Rendering writes
    the key into ``scene.json`` (``derived["fill_key"]``).
:func:`run_fill`
    Runs only the fill of a rendered folder: ``in.fill`` is ``in.drum``
    through its ``write_restart`` line. Progress is shown, and LIGGGHTS
    errors, lost grains and a short fill are refused as the runner refuses
    them. Only a finished fill gets its completion marker ``fill.json``.
:func:`branch_from_fill`
    Copies the fill's restart into a case's ``restart/`` and the fill's log
    as the case's earliest log, ``log.liggghts.1``. The runner then resumes
    the case from the fill step, by the path it resumes any killed run
    (:func:`dem_cases.runner.run_case`): branching is resuming. The case
    records where its fill came from in ``fill_source.json``.

A branched case is not bit for bit the case run fresh: LIGGGHTS resumed from
a restart departs from the uninterrupted run (``docs/workflow.md``, Kill
anywhere), so it is another realisation of the same case, as statistically
equivalent as a resumed run.
"""

import hashlib
import json
import math
import os
import shutil
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import drumflow_base
from dem_cases import physics
from dem_cases.deck import liggghts_version
from dem_cases.errors import RenderError, RunError
from dem_cases.logs import parse_log
from dem_cases.runner import (
    BLOWUP_FACTOR,
    LOG_NAME,
    Progress,
    check_timestep,
    deck_fingerprint,
    finished_run,
    liggghts_command,
    merged_rows,
    newest_complete_restart,
    previous_logs,
    read_run_folder,
    restart_files,
    run_lock,
    stream_run,
    unlogged_steps,
)
from dem_cases.schedule import Schedule, plan_schedule
from dem_cases.spec import Scene
from drumflow_base.io import atomic_open, write_json
from drumflow_base.run_record import children_cpu_s

FILL_DECK = "in.fill"
FILL_MARKER = "fill.json"
FILL_SOURCE = "fill_source.json"

__all__ = ["FILL_DECK", "FILL_MARKER", "FILL_SOURCE", "branch_from_fill", "fill_deck", "fill_key",
           "fill_source", "group_by_fill", "read_fill", "run_fill"]


def fill_key(scene: Scene, schedule: Schedule | None = None) -> str:
    """The key of a scene's fill: equal keys fill the drum alike.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    schedule : Schedule, optional
        Its :func:`~dem_cases.schedule.plan_schedule`, when the caller has it.

    Returns
    -------
    str
        16 hex digits of the SHA-256 of the fields that decide the state at
        the end of the fill (see the module docstring).

    Examples
    --------
    >>> from dem_cases.spec import SCENES_DIR, load_scene
    >>> scene = load_scene(SCENES_DIR / "smoke.yaml")
    >>> faster = scene.model_copy(update={"drum": scene.drum.model_copy(update={"omega": 0.04})})
    >>> fill_key(scene) == fill_key(faster)
    True
    """
    schedule = schedule or plan_schedule(scene)
    drum = scene.drum
    grains = scene.grains.model_dump(mode="json")
    fields = {
        "drum": {"radius": drum.radius, "thickness": drum.thickness, "fill_fraction": drum.fill_fraction,
                 "end_walls": drum.end_walls},
        "grains": grains,
        "friction": scene.friction.model_dump(mode="json"),
        "timestep_fraction": scene.numerics.timestep_fraction,
        "packing_fraction": scene.packing_fraction,
        "phases_fill": scene.phases.fill.model_dump(mode="json"),
        "seed": scene.seed,
        "fill_steps": schedule.fill,
        "liggghts_version": liggghts_version(),
        "drumflow_version": drumflow_base.__version__,
    }
    if scene.grains.contact_model == "hooke":
        # Hooke's stiffness is Hertz's at the impact speed, which the wall speed can set.
        fields["characteristic_velocity_si"] = scene.impact_speed_si
    if scene.numerics.neighbor_skin is not None:
        # The skin changes when lists are rebuilt, so the fill's round-off: a fill
        # at another skin is another realisation. Absent, the keys stay as they were.
        fields["neighbor_skin"] = scene.numerics.neighbor_skin
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def group_by_fill(scenes: Mapping[str, Scene]) -> dict[str, list[str]]:
    """The cases that can share a fill: groups of two or more with one fill key.

    Parameters
    ----------
    scenes : mapping
        Case name to its validated scene.

    Returns
    -------
    dict
        Each group named after its first case (in name order), to its case
        names in name order. A case alone with its key is in no group.
    """
    by_key: dict[str, list[str]] = {}
    for name in sorted(scenes):
        by_key.setdefault(fill_key(scenes[name]), []).append(name)
    return {names[0]: names for names in by_key.values() if len(names) > 1}


def fill_deck(rundir: str | Path) -> str:
    """The fill deck of a rendered folder: ``in.drum`` through its ``write_restart`` line.

    Raises
    ------
    RenderError
        If ``in.drum`` cannot be read or writes no restart after its fill.
    """
    path = Path(rundir) / "in.drum"
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise RenderError(f"{path}: cannot read the deck ({exc.strerror})") from None
    end = next((i for i, line in enumerate(lines) if line.startswith("write_restart ")), None)
    if end is None:
        raise RenderError(f"{path}: no 'write_restart' line after the fill; render the case again")
    header = "# drumflow: the fill of in.drum alone, through its restart (generated by dem_cases.fills)"
    return "\n".join([header, *lines[: end + 1], ""])


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        while chunk := handle.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()


def _folder_key(rundir: Path, data: dict) -> str:
    key = data["derived"].get("fill_key")
    if not isinstance(key, str):
        raise RenderError(f"{rundir / 'scene.json'}: no fill_key (rendered before fills were shared); render it again")
    return key


def read_fill(filldir: str | Path) -> dict | None:
    """The ``fill.json`` of a fill folder whose fill finished and whose restart is intact, or None.

    None means the fill is unfinished: no marker, an unreadable one, or a
    restart that is missing or not the one the fill wrote.
    """
    filldir = Path(filldir)
    try:
        record = json.loads((filldir / FILL_MARKER).read_text())
        restart = filldir / record["restart"]
        whole = restart.is_file() and restart.stat().st_size == record["restart_bytes"]
        if not whole or _sha256(restart) != record["restart_sha256"]:
            return None
        log = filldir / record["log"]
        if not log.is_file() or _sha256(log) != record["log_sha256"]:
            return None
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return None
    return record


def run_fill(filldir: str | Path, nprocs: int = 1, progress_stream=sys.stderr, *, force: bool = False) -> dict:
    """Run only the fill of a rendered folder and write ``fill.json``.

    Parameters
    ----------
    filldir : path-like
        A folder made by :func:`dem_cases.deck.render_deck` (any case of the
        fill key will do).
    nprocs : int
        MPI processes.
    progress_stream : file-like
        Where progress and LIGGGHTS warnings go.
    force : bool
        Run even if the time step exceeds the Rayleigh or Hertz bound.

    Returns
    -------
    dict
        The record written to ``fill.json``: ``fill_key``, ``step``,
        ``particle_count``, ``atoms`` (grains at the end of the fill),
        ``restart``, ``restart_bytes``, ``restart_sha256``, ``log``,
        ``log_sha256``, ``cpu_time_s`` (CPU seconds of every LIGGGHTS
        process), ``wall_time_s``, ``nprocs``, ``fill_fraction_requested``,
        ``fill_fraction_settled`` (from the bed's centroid),
        ``kinetic_energy_settled`` (m g d per grain) and ``deck_sha256``.
        A folder whose fill already finished is not run again.

    Raises
    ------
    RunError
        On a refused time step, a LIGGGHTS error, lost grains, a kinetic
        energy blow-up, a fill that ended short of its step or with fewer
        grains than it inserts, a full disk, or a folder another process runs.
    RenderError
        If the folder is not rendered, or was rendered without a fill key.
    """
    if nprocs < 1:
        raise RunError(f"--np {nprocs}: allowed: a positive number of processes")
    filldir = Path(filldir)
    data = read_run_folder(filldir)
    key = _folder_key(filldir, data)
    with run_lock(filldir):
        done = read_fill(filldir)
        if done is not None and done["fill_key"] == key:
            progress_stream.write(f"{filldir.name}: fill already complete ({filldir / FILL_MARKER})\n")
            return done
        return _fill_locked(filldir, data, key, nprocs=nprocs, force=force, progress_stream=progress_stream)


def _fill_locked(filldir: Path, data: dict, key: str, *, nprocs: int, force: bool, progress_stream) -> dict:
    derived = data["derived"]
    step = derived["steps"]["fill"]
    expected = derived["particle_count"]
    (filldir / FILL_MARKER).unlink(missing_ok=True)
    if not force:
        check_timestep(filldir, derived)
    deck = fill_deck(filldir)
    for old in previous_logs(filldir):
        old.unlink()
    for _, path in restart_files(filldir):
        path.unlink()
    try:
        with atomic_open(filldir / FILL_DECK) as handle:
            handle.write(deck)
        (filldir / "restart").mkdir(exist_ok=True)
    except OSError as exc:
        raise RunError(f"{filldir}: cannot write the fill deck ({exc.strerror})") from None

    def log(message: str) -> None:
        progress_stream.write(message + "\n")
        progress_stream.flush()

    command = [*liggghts_command(nprocs), "-in", FILL_DECK, "-var", "timestep_error", "no" if force else "yes",
               "-log", LOG_NAME, "-echo", "none"]
    ke_limit = BLOWUP_FACTOR * expected * 0.5 * derived["particle_mass_si"] * derived["impact_speed_si"] ** 2
    log(f"{filldir.name}: filling the drum at rest ({expected} grains, {step} steps)")
    started, cpu_before = time.monotonic(), children_cpu_s()
    returncode, parsed, stopped = stream_run(command, filldir, ke_limit,
                                             Progress(f"{filldir.name} (fill)", step, progress_stream), log)
    wall_time, cpu_time = time.monotonic() - started, children_cpu_s() - cpu_before
    restart = filldir / "restart" / f"drum.{step}.restart"
    if stopped is not None:
        raise RunError(f"{filldir}: {stopped}")
    if parsed.errors or returncode != 0:
        line = parsed.errors[0] if parsed.errors else f"liggghts exited with status {returncode}"
        raise RunError(f"{filldir}: LIGGGHTS failed: {line}")
    unlogged = unlogged_steps(filldir, parsed.rows)
    if unlogged:
        restart.unlink(missing_ok=True)
        raise RunError(f"{filldir}: LIGGGHTS could not write its output from step {unlogged[0]} on (log.liggghts"
                       " stops there: a full disk?); its restart is removed; make room and fill again")
    rows = parse_log(filldir / LOG_NAME).rows
    if not rows or rows[-1].step != step:
        reached = rows[-1].step if rows else 0
        raise RunError(f"{filldir}: the fill stopped at step {reached} of {step}")
    last = rows[-1]
    if last.atoms != expected:
        raise RunError(f"{filldir}: {last.atoms} of {expected} grains in the drum at step {step}; the fill phase"
                       " ended before every batch was inserted, or grains were lost")
    if not restart.is_file() or restart.stat().st_size == 0:
        raise RunError(f"{filldir}: LIGGGHTS wrote no restart at the end of the fill ({restart.name}); fill again")
    d = derived["grain_diameter_si"]
    distance = math.hypot(last.bed_x, last.bed_y) / d
    energy_unit = derived["particle_mass_si"] * derived["gravity_si"] * d
    record = {
        "fill_key": key,
        "step": step,
        "particle_count": expected,
        "atoms": last.atoms,
        "restart": str(restart.relative_to(filldir)),
        "restart_bytes": restart.stat().st_size,
        "restart_sha256": _sha256(restart),
        "log": LOG_NAME,
        "log_sha256": _sha256(filldir / LOG_NAME),
        "cpu_time_s": cpu_time,
        "wall_time_s": wall_time,
        "nprocs": nprocs,
        "fill_fraction_requested": data["scene"]["drum"]["fill_fraction"],
        "fill_fraction_settled": physics.fill_from_centroid(distance, drum_radius=derived["drum_radius"]),
        "kinetic_energy_settled": last.ke / (last.atoms * energy_unit),
        "deck_sha256": deck_fingerprint(filldir),
    }
    write_json(filldir / FILL_MARKER, record)
    log(f"{filldir.name}: filled, {last.atoms} grains settled to fill {record['fill_fraction_settled']:.3f}"
        f" in {cpu_time:.1f} CPU s ({filldir / FILL_MARKER})")
    return record


def _copy(source: Path, target: Path) -> None:
    """Copy `source` to `target` through a temporary file, so that `target` is whole or absent."""
    partial = target.with_name(f".{target.name}.partial")
    shutil.copyfile(source, partial)
    os.replace(partial, target)


def branch_from_fill(filldir: str | Path, rundir: str | Path, *, progress_stream=None) -> dict | None:
    """Start the case in `rundir` from the finished fill in `filldir`.

    The fill's restart goes into ``rundir/restart/`` and its log becomes the
    case's earliest log, ``log.liggghts.1``; :func:`dem_cases.runner.run_case`
    then resumes the case from the fill step. ``fill_source.json`` records
    the fill folder (relative to `rundir`), its key, step, CPU and wall
    seconds, and the checksums of what was copied (:func:`fill_source`).

    A case that has already run past its fill, with its own complete restart
    at or after the fill step or a finished ``diagnostics.json``, is left
    alone. Otherwise whatever the case holds of an earlier attempt is that of
    an unfinished fill, which the runner would discard anyway: its logs and
    restarts are removed before the copy (its dumps are kept).

    Parameters
    ----------
    filldir : path-like
        A folder filled by :func:`run_fill`.
    rundir : path-like
        A rendered case with the same fill key.
    progress_stream : file-like, optional
        Where to say what was done.

    Returns
    -------
    dict or None
        The ``fill_source.json`` record, or None when the case was left alone.

    Raises
    ------
    RunError
        If the fill is unfinished, or its key is not the case's, naming both
        folders; or if another process runs the case.
    RenderError
        If either folder is not rendered, or has no fill key.
    """
    filldir, rundir = Path(filldir), Path(rundir)
    fill = read_fill(filldir)
    if fill is None:
        raise RunError(f"{rundir}: cannot branch from {filldir}: its fill is unfinished (no intact {FILL_MARKER});"
                       f" run python -m dem_cases fill {filldir} first")
    data = read_run_folder(rundir)
    key = _folder_key(rundir, data)
    if key != fill["fill_key"]:
        raise RunError(f"{rundir}: cannot branch from {filldir}: fill key {key} is not the fill's"
                       f" {fill['fill_key']} (other grains, drum, fill, seed or versions)")
    step = fill["step"]

    def say(message: str) -> None:
        if progress_stream is not None:
            progress_stream.write(message + "\n")
            progress_stream.flush()

    with run_lock(rundir):
        try:
            finished, _ = finished_run(rundir, data)
        except RunError:
            finished = "refused"  # diagnostics of another deck: the runner says so, in its own words
        rows, _, _ = merged_rows(previous_logs(rundir))
        own = newest_complete_restart(rundir, rows[-1].step if rows else -1)
        if finished is not None or (own is not None and own[0] >= step):
            say(f"{rundir.name}: already past its fill (step {step}); not branched from {filldir}")
            return None
        try:
            for old in previous_logs(rundir):
                old.unlink()
            for _, path in restart_files(rundir):
                path.unlink()
            (rundir / "restart").mkdir(exist_ok=True)
            _copy(filldir / fill["restart"], rundir / "restart" / Path(fill["restart"]).name)
            log = rundir / f"{LOG_NAME}.1"
            _copy(filldir / fill["log"], log)  # last of the two: the log makes the restart complete
            record = {
                "fill_dir": os.path.relpath(filldir.resolve(), rundir.resolve()),
                "fill_key": fill["fill_key"],
                "step": step,
                "restart": fill["restart"],
                "restart_sha256": fill["restart_sha256"],
                "log": log.name,
                "log_sha256": fill["log_sha256"],
                "fill_cpu_time_s": fill["cpu_time_s"],
                "fill_wall_time_s": fill["wall_time_s"],
            }
            write_json(rundir / FILL_SOURCE, record)
        except OSError as exc:
            raise RunError(f"{rundir}: cannot branch from {filldir} ({exc.strerror})") from None
    say(f"{rundir.name}: branched from the fill in {filldir} (step {step}, key {key})")
    return record


def fill_source(rundir: str | Path) -> dict | None:
    """Where the case in `rundir` got its fill, or None if it filled the drum itself.

    The record of ``fill_source.json`` counts only while the fill's log is
    still the case's ``log.liggghts.1``: a run started again from step 0
    (``--fresh``) removes it, and the case then filled the drum itself.
    """
    rundir = Path(rundir)
    try:
        record = json.loads((rundir / FILL_SOURCE).read_text())
        log = rundir / record["log"]
        if not log.is_file() or _sha256(log) != record["log_sha256"]:
            return None
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return None
    return record
