r"""Run a rendered case in LIGGGHTS: progress, restarts, resume and loud failure.

:func:`run_case` drives ``liggghts`` (under ``mpirun`` for more than one
process) in a run folder made by :func:`dem_cases.deck.render_deck`:

- before the run it checks the deck's time step against the Rayleigh and
  Hertz bounds and refuses a step above them unless ``force`` is given;
- it reads LIGGGHTS' thermo output as it comes and shows the percentage done
  with an estimate of the time left;
- it stops the run and raises :class:`~dem_cases.errors.RunError` with the
  LIGGGHTS error line on ``ERROR``, lost atoms or a kinetic-energy blow-up;
- it notices what LIGGGHTS does not: on a full disk LIGGGHTS writes short
  logs, dumps and restarts and exits 0, so the runner checks that every
  thermo line it read reached the log and that every dump frame is whole;
- run again after a kill, it resumes from the newest complete restart file
  and ends at the same final step;
- only when every step is done does it write ``diagnostics.json``, with a
  fingerprint of the deck it ran; run again, it does nothing only when that
  file says every step ran (``steps_done == steps_total``) with every grain
  kept, for this deck (:func:`finished_run`). Diagnostics short of the last
  step, or unreadable, are set aside and the run resumes from its newest
  restart; diagnostics of another deck, or of a run that lost grains, are
  refused with one line that says why.

A run holds ``run.lock`` in its folder (:func:`run_lock`, ``fcntl.flock``)
while it runs, so a second run of the same folder is refused in one line;
the kernel drops the lock when the process dies, even by SIGKILL, so a
killed run never leaves a stale lock behind.

Each attempt writes ``log.liggghts``; the log of an earlier, interrupted
attempt is kept as ``log.liggghts.1``, ``.2`` and so on, and the diagnostics
read them all.

A scene whose averaging asks for errors (``phases.average.until_error``)
is checked as it runs: at each step of ``derived.stop_check`` the runner
calls the `stop_check` it was given (the workflow passes
:class:`drumflow.campaign.stopping.ErrorTarget`, which coarse-grains and
fits the frames so far; this package cannot, see the import contracts).
When the check says the errors are met at two checks in a row
(:data:`CONFIRM_CHECKS`), the runner stops LIGGGHTS, removes
the frames and restarts after that step, and the run ends there:
``diagnostics.json`` says so in ``average_stop``, and its ``steps_done`` is
that step. Reaching ``max`` first, it warns with the errors it measured.
Without a `stop_check` such a run averages for its ``max``.
"""

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import math
import os
import re
import json
import shutil
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from dem_cases import physics
from dem_cases.deck import DECK_FILES
from dem_cases.diagnostics import compute_diagnostics
from dem_cases.errors import RenderError, RunError
from dem_cases.logs import LogParser, ThermoRow, parse_log
from drumflow_base.io import file_sha256, write_json
from drumflow_base.run_record import (
    DIAGNOSTICS_NAME,
    SCENE_NAME,
    RunRecordError,
    children_cpu_s,
    read_diagnostics,
    read_scene,
)

LOG_NAME = "log.liggghts"

BRANCH_SOURCE = "branch_source.json"
"""Where a run branched from another case's flowing bed records its parent (:mod:`dem_cases.branches`)."""
LOCK_NAME = "run.lock"
KEEP_RESTARTS = 2
"""Restart files kept: the newest complete one and the one before it."""

BLOWUP_FACTOR = 100.0
"""A kinetic energy this many times that of every grain moving at the impact speed is a blow-up."""

_RESTART = re.compile(r"drum\.(\d+)\.restart$")


@dataclass(frozen=True)
class StopDecision:
    """What a check of a run's errors found (see :data:`StopCheck`).

    Attributes
    ----------
    stop : bool
        The errors asked for are met: averaging may end here.
    summary : dict
        JSON-ready: what the check measured (each error, whether the
        profile is steady), for ``diagnostics.json``.
    reason : str
        One line: why the run goes on, or that it may stop.
    """

    stop: bool
    reason: str
    summary: dict = field(default_factory=dict)


CONFIRM_CHECKS = 2
"""A run stops averaging once its errors are met at this many checks in a row.

Stopping at the first check that meets them favours a check whose error
estimate came out low. On synthetic series with 3 frames of correlation
time, the 95% intervals of runs so stopped covered 0.81-0.83, against
0.87-0.90 for runs of the same lengths chosen blind; two checks in a row
covered 0.85-0.87, for runs 0.57-0.85 of the maximum long instead of
0.39-0.68 (:func:`drumflow.campaign.stopping.sequential_coverage`,
``benchmarks/results/stopping_coverage.csv``, docs/dem.md)."""

StopCheck = Callable[[Path, int], StopDecision]
"""Called with the run folder and a step: may the run stop averaging at that step, every frame up to it written?"""


def read_run_folder(rundir: str | Path) -> dict:
    """Load ``scene.json`` of a rendered run folder, as plain data (``{"scene": ..., "derived": ...}``).

    Read and checked by :func:`drumflow_base.run_record.read_scene`, with
    the step counts required.

    Raises
    ------
    RenderError
        If the folder or its ``scene.json`` is missing or unreadable,
        naming the file and the field at fault.
    """
    try:
        return read_scene(Path(rundir) / SCENE_NAME, require=("steps",)).as_dict()
    except RunRecordError as exc:
        raise RenderError(str(exc)) from None


_HELD_LOCKS: set[Path] = set()
"""Run folders whose lock this process holds (the CLI locks before staging, then run_case again)."""


@contextlib.contextmanager
def run_lock(rundir: str | Path, *, create: bool = False):
    """Hold ``run.lock`` in `rundir` for the duration of the block: one run per folder at a time.

    The lock is ``fcntl.flock`` on the file, exclusive and non-blocking;
    the kernel releases it when the holder exits, however it dies. The
    holder writes its process id into the file, for the refusal message.
    Held already by this process, the block just runs.

    Parameters
    ----------
    rundir : path-like
        The run folder.
    create : bool
        Create the folder if it is missing (a ``--workdir`` to stage into).

    Raises
    ------
    RunError
        If another process holds the lock, naming its process id, or the
        lock file cannot be opened.
    """
    rundir = Path(rundir)
    key = rundir.resolve()
    if key in _HELD_LOCKS:
        yield
        return
    path = rundir / LOCK_NAME
    try:
        if create:
            rundir.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise RunError(f"{path}: cannot open the run lock ({exc.strerror})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise RunError(f"{path}: cannot take the run lock ({exc.strerror})") from None
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip()
            who = f"process {holder}" if holder.isdigit() else "another process"
            raise RunError(f"{rundir}: already running ({who} holds {LOCK_NAME}); wait for it to end,"
                           " or stop it, before running this folder again") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD_LOCKS.add(key)
        try:
            yield
        finally:
            _HELD_LOCKS.discard(key)
            os.ftruncate(fd, 0)
    finally:
        os.close(fd)  # closing the only descriptor releases the flock


def deck_fingerprint(rundir: str | Path) -> str:
    """SHA-256 of the rendered deck: the deck files, ``scene.json`` and the meshes, in a fixed order.

    The diagnostics record it, so that they can tell their own deck from another.
    """
    rundir = Path(rundir)
    digest = hashlib.sha256()
    names = [*DECK_FILES, *sorted(str(p.relative_to(rundir)) for p in rundir.glob("meshes/*.stl"))]
    for name in names:
        path = rundir / name
        digest.update(name.encode() + b"\0")
        digest.update(path.read_bytes() if path.is_file() else b"(missing)")
        digest.update(b"\0")
    return digest.hexdigest()


def finished_run(rundir: Path, data: dict) -> tuple[dict | None, str | None]:
    """Whether ``diagnostics.json`` in `rundir` holds a finished run of this deck.

    A run is finished when its diagnostics say every step ran
    (``steps_done == steps_total``, the deck's last step) and the grain count
    stayed constant at the deck's particle count, and their deck fingerprint,
    where they have one, is this deck's.

    Parameters
    ----------
    rundir : Path
        The run folder.
    data : dict
        Its ``scene.json``.

    Returns
    -------
    diagnostics : dict or None
        The diagnostics of a finished run; None otherwise.
    why : str or None
        Why diagnostics that are there do not count as finished (the run is
        then resumed); None when the run is finished or there are none.

    Raises
    ------
    RunError
        If the diagnostics belong to another deck, or say grains were lost:
        resuming would not mend either, so the user chooses (``--fresh``).
    """
    path = rundir / DIAGNOSTICS_NAME
    if not path.exists():
        return None, None
    derived = data["derived"]
    total, expected = derived["steps"]["total"], derived["particle_count"]
    try:
        record = read_diagnostics(path, require=("steps_done", "steps_total", "atoms", "atoms_constant"))
    except RunRecordError as exc:
        return None, f"{path.name} is unreadable ({exc.reason})"
    diagnostics, fingerprint = record.data, record.deck_sha256
    done, planned, atoms, constant = record.steps_done, record.steps_total, record.atoms, record.atoms_constant
    other = None
    if planned != total:
        other = f"a deck of {planned} steps; this one has {total}"
    elif fingerprint is not None and fingerprint != deck_fingerprint(rundir):
        other = "another deck: its deck_sha256 is not this deck's"
    if other is not None:
        raise RunError(f"{path}: written for {other}; render the case again, or run with --fresh"
                       " to start this deck from step 0")
    if atoms != expected or constant is not True:
        raise RunError(
            f"{path}: that run lost grains ({atoms} of the {expected} inserted, atoms_constant {constant});"
            " run with --fresh to start again from step 0"
        )
    if done != end_step(diagnostics, total):
        return None, f"{path.name} says step {done} of {total} was the last"
    return diagnostics, None


def end_step(diagnostics: dict, total: int) -> int:
    """The last step of a run: its deck's, or the step where it stopped at the errors asked for."""
    stop = diagnostics.get("average_stop") or {}
    return int(stop["step"]) if stop.get("stopped") else total


def deck_timestep_si(rundir: Path) -> float:
    """The ``timestep`` the deck actually sets, read from ``physics.lmp``."""
    path = rundir / "physics.lmp"
    try:
        text = path.read_text()
    except OSError as exc:
        raise RenderError(f"{path}: cannot read the deck ({exc.strerror})") from None
    match = re.search(r"^timestep\s+(\S+)", text, flags=re.M)
    if match is None:
        raise RenderError(f"{path}: no 'timestep' line")
    try:
        return float(match[1])
    except ValueError:
        raise RenderError(f"{path}: bad timestep {match[1]!r}") from None


def check_timestep(rundir: Path, derived: dict) -> None:
    """Refuse a deck whose time step exceeds the Rayleigh or Hertz bound.

    Raises
    ------
    RunError
        Naming the bound, the fraction found and the largest allowed.
    """
    dt = deck_timestep_si(rundir)
    for name, period, bound in (
        ("Rayleigh", derived["rayleigh_time_si"], physics.RAYLEIGH_BOUND),
        ("Hertz", derived["hertz_time_si"], physics.HERTZ_BOUND),
    ):
        if dt > bound * period:
            msg = (
                f"{rundir / 'physics.lmp'}: timestep {dt:.4g} s is {dt / period:.3f} of the {name}"
                f" time ({period:.4g} s); allowed: <= {bound} (use --force to run anyway)"
            )
            raise RunError(msg)


def restart_files(rundir: Path) -> list[tuple[int, Path]]:
    """Restart files of the run, as (step, path), oldest first."""
    found = []
    for path in (rundir / "restart").glob("drum.*.restart"):
        match = _RESTART.search(path.name)
        if match:
            found.append((int(match[1]), path))
    return sorted(found)


def previous_logs(rundir: Path) -> list[Path]:
    """Logs of earlier attempts and the current one, oldest first."""
    numbered = []
    for path in rundir.glob(f"{LOG_NAME}.*"):
        suffix = path.name.removeprefix(f"{LOG_NAME}.")
        if suffix.isdigit():
            numbered.append((int(suffix), path))
    logs = [path for _, path in sorted(numbered)]
    current = rundir / LOG_NAME
    if current.exists():
        logs.append(current)
    return logs


def started_from(rundir: Path, data: dict) -> tuple[bool, tuple[int, Path] | None]:
    """Whether the run in `rundir` is finished (or holds another deck's diagnostics), and its newest whole restart.

    What a branch (from a shared fill or from another case) checks before it
    replaces a run folder's logs and restarts: a finished run, or one past
    the step it would start from, is left alone.

    Returns
    -------
    finished : bool
        True when ``diagnostics.json`` holds a finished run of this deck, or
        diagnostics the runner would refuse (it says so, in its own words).
    restart : (int, Path) or None
        :func:`newest_complete_restart` of the logged steps.
    """
    try:
        finished = finished_run(rundir, data)[0] is not None
    except RunError:
        finished = True
    rows, _, _ = merged_rows(previous_logs(rundir))
    return finished, newest_complete_restart(rundir, rows[-1].step if rows else -1)


def start_record(rundir: str | Path, name: str) -> dict | None:
    """The record ``name`` (``fill_source.json``, ``branch_source.json``) of where a run started, or None.

    It counts only while the log it names is still the run's, with the
    checksum it recorded: a run started again from step 0 removes that log,
    and the record then says nothing.
    """
    rundir = Path(rundir)
    try:
        record = json.loads((rundir / name).read_text())
        log = rundir / record["log"]
        if not log.is_file() or file_sha256(log) != record["log_sha256"]:
            return None
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return None
    return record


def discard_attempts(rundir: Path) -> None:
    """Remove every log and restart file of the run in `rundir` (its dumps stay), before a branch replaces them."""
    for old in previous_logs(rundir):
        old.unlink()
    for _, path in restart_files(rundir):
        path.unlink()


def merged_rows(logs: list[Path]) -> tuple[list[ThermoRow], list, list[int]]:
    """Thermo rows of all attempts, with a later attempt replacing what it re-ran.

    Returns
    -------
    rows : list of ThermoRow
        Increasing in step.
    loops : list of Loop
        Every finished ``run`` command of every attempt.
    starts : list of int
        The first step of each attempt.
    """
    rows: list[ThermoRow] = []
    loops = []
    starts = []
    for log in logs:
        parsed = parse_log(log)
        if not parsed.rows:
            continue
        first = parsed.rows[0].step
        starts.append(first)
        rows = [row for row in rows if row.step < first] + parsed.rows
        loops += parsed.loops
    return rows, loops, starts


def newest_complete_restart(rundir: Path, last_logged_step: int) -> tuple[int, Path] | None:
    """The newest restart file known to be whole.

    LIGGGHTS writes a step's restart before its thermo line, so a restart
    at step S is complete once a thermo line at a step >= S was logged.
    An empty restart file (LIGGGHTS writes on without a word when the disk
    is full) is never whole.
    """
    complete = [(step, path) for step, path in restart_files(rundir)
                if step <= last_logged_step and path.stat().st_size > 0]
    return complete[-1] if complete else None


def _free_space(path: Path) -> str:
    try:
        stats = os.statvfs(path)
    except OSError:
        return "unknown space"
    return f"{stats.f_bavail * stats.f_frsize / 1024:.0f} KiB"


def unlogged_steps(rundir: Path, screen_rows: list[ThermoRow]) -> list[int]:
    """Thermo steps LIGGGHTS printed on its output but that did not reach ``log.liggghts``.

    LIGGGHTS writes every thermo line both to its output, which the runner
    reads through a pipe, and to its log; it does not check its writes, so
    on a full disk the log, the dumps and the restarts come out short while
    it carries on and exits with status 0. Lines missing from the log are
    the sign.
    """
    log = rundir / LOG_NAME
    logged = {row.step for row in parse_log(log).rows} if log.exists() else set()
    return [row.step for row in screen_rows if row.step not in logged]


def _text_dump_whole(path: Path, natoms: int) -> bool:
    lines, last = 0, b"\n"
    with path.open("rb") as handle:
        while chunk := handle.read(1 << 20):
            lines += chunk.count(b"\n")
            last = chunk[-1:]
    return last == b"\n" and lines == 9 + natoms  # TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS (4), ATOMS: 9 header lines


def _binary_dump_whole(path: Path, natoms: int) -> bool:
    # LIGGGHTS 3.8's layout: step, natoms (int64), triclinic, 6 boundary codes, size_one, chunk count (int32),
    # 6 box doubles before size_one; then each chunk: its value count (int32) and that many doubles.
    size = path.stat().st_size
    with path.open("rb") as handle:
        header = handle.read(100)
        if len(header) < 100:
            return False
        _, atoms_in_file, _ = struct.unpack_from("<qqi", header, 0)
        size_one, nchunk = struct.unpack_from("<ii", header, 92)
        if atoms_in_file != natoms or not 0 < nchunk < 100_000:
            return False
        position, values = 100, 0
        for _ in range(nchunk):
            handle.seek(position)
            count = handle.read(4)
            if len(count) < 4:
                return False
            (n,) = struct.unpack("<i", count)
            values += n
            position += 4 + 8 * n
    return position == size and values == natoms * size_one


def broken_dumps(rundir: Path, derived: dict, end: int | None = None) -> list[str]:
    """The frames of a finished run that are missing or not whole, by file name.

    Every frame from the end of the fill to the last step (`end`, default
    the deck's) must be there and hold every grain: a text frame its 9 header lines and one line per
    grain, a binary frame its chunks to the last byte. Only the structure
    is checked, not the numbers; :mod:`postproc` reads them.
    """
    steps = derived["steps"]
    pattern = derived.get("dump_pattern", "dumps/drum.*.lammpsdump")
    binary = pattern.endswith(".bin")
    present = {}
    for path in rundir.glob(pattern):
        digits = path.name.split(".")[1]
        if digits.isdigit():
            present[int(digits)] = path
    broken = []
    last = steps["total"] if end is None else end
    for step in range(steps["fill"], last + 1, derived["dump_every_steps"]):
        path = present.get(step)
        if path is None:
            broken.append(f"the frame of step {step} (missing)")
        elif not (_binary_dump_whole if binary else _text_dump_whole)(path, derived["particle_count"]):
            broken.append(path.name)
    return broken


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Have the kernel kill LIGGGHTS if the runner dies, even by SIGKILL."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    os.setpgrp()


def liggghts_command(nprocs: int) -> list[str]:
    """The command prefix that starts LIGGGHTS on `nprocs` processes, line-buffered."""
    exe = shutil.which("liggghts")
    if exe is None:
        raise RunError("liggghts is not on PATH; install Debian's liggghts package (make install)")
    stdbuf = shutil.which("stdbuf")
    prefix = [stdbuf, "-oL"] if stdbuf else []
    if nprocs == 1:
        return [*prefix, exe]
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        raise RunError(f"--np {nprocs} needs mpirun, which is not on PATH (apt-get install openmpi-bin)")
    command = [mpirun, "-np", str(nprocs)]
    if os.geteuid() == 0:
        command.append("--allow-run-as-root")
    # Open MPI counts a SLURM task, not its CPUs, as one slot: a job of one
    # task with N CPUs must let mpirun start N ranks in it.
    if nprocs > (os.cpu_count() or 1) or "SLURM_JOB_ID" in os.environ:
        command.append("--oversubscribe")
    return [*command, *prefix, exe]


class Progress:
    """Percentage done and time left, on one refreshed line or every few percent.

    Parameters
    ----------
    label : str
        The case's name.
    total : int
        The last step.
    stream : file-like
        Where to write; a terminal gets a refreshed line, anything else
        (a log file) a line every `every_percent`.
    """

    def __init__(self, label: str, total: int, stream=sys.stderr, every_percent: float = 5.0):
        self.label = label
        self.total = total
        self.stream = stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.every = every_percent
        self._start_step: int | None = None
        self._start_time = time.monotonic()
        self._last_percent = -math.inf
        self._last_draw = 0.0

    def update(self, step: int) -> None:
        now = time.monotonic()
        if self._start_step is None:
            self._start_step, self._start_time = step, now
        percent = 100.0 * step / self.total
        done = step - self._start_step
        rate = done / (now - self._start_time) if now > self._start_time and done > 0 else 0.0
        eta = (self.total - step) / rate if rate > 0 else math.nan
        eta_text = f"{eta:5.0f} s left" if math.isfinite(eta) else "  ... s left"
        line = f"{self.label}: {percent:5.1f}%  step {step}/{self.total}  {eta_text}"
        if self.tty:
            if now - self._last_draw > 0.2 or step >= self.total:
                self.stream.write("\r" + line)
                self.stream.flush()
                self._last_draw = now
        elif percent - self._last_percent >= self.every or step >= self.total:
            self.stream.write(line + "\n")
            self.stream.flush()
            self._last_percent = percent

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


@dataclass
class _Checks:
    """The error checks of one attempt: where they fall, what they found, and where the run stopped."""

    steps: list[int]
    check: StopCheck | None
    total: int
    done: list[dict] = field(default_factory=list)
    stopped_at: int | None = None
    last: StopDecision | None = None
    cpu_s: float = 0.0
    streak: int = 0
    group_cpu_s: float | None = None

    def due(self, step: int) -> int | None:
        """The check step that the thermo line at `step` makes due (its frame is written), if any."""
        if self.check is None or not self.steps or step < self.steps[0]:
            return None
        due = self.steps.pop(0)
        while self.steps and self.steps[0] <= step:  # a coarse thermo interval: skip to the newest
            due = self.steps.pop(0)
        return due

    def run(self, rundir: Path, step: int, log: Callable[[str], None]) -> bool:
        """Check at `step`; True when the errors were met at this and the checks before it (:data:`CONFIRM_CHECKS`)."""
        started = time.process_time()
        decision = self.check(rundir, step)
        self.cpu_s += time.process_time() - started
        self.last = decision
        self.streak = self.streak + 1 if decision.stop else 0
        self.done.append({"step": step, "stop": decision.stop, "reason": decision.reason, **decision.summary})
        log(f"{rundir.name}: check at step {step}: {decision.reason}")
        if self.streak >= CONFIRM_CHECKS:
            self.stopped_at = step
            return True
        return False


def stream_run(command: list[str], rundir: Path, ke_limit: float, progress: Progress,
               log: Callable[[str], None], checks: _Checks | None = None) -> tuple[int, LogParser, str | None]:
    """Run LIGGGHTS, watching its output.

    LIGGGHTS runs in its own process group and dies with this process;
    SIGTERM, SIGINT and SIGHUP received meanwhile end it and are raised here
    as :class:`KeyboardInterrupt`.

    Parameters
    ----------
    command : list of str
        The command line, as from :func:`liggghts_command` and the deck's
        arguments.
    rundir : Path
        The run folder: the working directory of LIGGGHTS.
    ke_limit : float
        Kinetic energy in J above which the run is a blow-up (the runner
        takes :data:`BLOWUP_FACTOR` times that of every grain moving at the
        impact speed).
    progress : Progress
        Updated with the step of each thermo line, and closed at the end.
    log : callable
        Called with each distinct ``WARNING`` line once (numbers aside), and
        with the result of each check; errors are left to the caller's
        message.
    checks : _Checks, optional
        The error checks of :func:`run_case`: each check step is checked
        once its thermo line is out, and a check that says stop ends
        LIGGGHTS (``checks.stopped_at``, and ``checks.group_cpu_s`` the CPU
        time of its processes, read before they are ended).

    Returns
    -------
    returncode : int
        The exit code of LIGGGHTS (negative for a signal, as from
        :class:`subprocess.Popen`).
    parsed : LogParser
        Its output, parsed.
    stopped : str or None
        Why the runner stopped the run early (a kinetic-energy blow-up or
        lost grains), if it did; None otherwise, also when a check ended it.
    """
    parser = LogParser()
    stopped = None
    most_atoms = 0
    warned = set()
    with subprocess.Popen(command, cwd=rundir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, bufsize=1, errors="replace", preexec_fn=_die_with_parent) as process:

        def forward(signum, _frame):
            _terminate(process)
            raise KeyboardInterrupt

        previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)}
        try:
            for line in process.stdout:
                row = parser.feed(line)
                if row is not None:
                    progress.update(row.step)
                    most_atoms = max(most_atoms, row.atoms)
                    if row.atoms < most_atoms:
                        stopped = f"lost grains at step {row.step}: {row.atoms} of {most_atoms} left"
                    elif not math.isfinite(row.ke) or row.ke > ke_limit:
                        stopped = (f"kinetic energy blew up at step {row.step}: {row.ke:.4g} J"
                                   f" > {ke_limit:.4g} J")
                    if stopped:
                        _terminate(process)
                        break
                    due = checks.due(row.step) if checks is not None else None
                    if due is not None and checks.run(rundir, due, log) and row.step < checks.total:
                        # mpirun dies without reaping its ranks, so their CPU never reaches this
                        # process's accounting: read it from /proc before ending them
                        checks.group_cpu_s = _process_group_cpu_s(process.pid)
                        _terminate(process)  # the errors are met: the rest of the averaging is not needed
                        break
                elif line.startswith("WARNING"):  # errors go into the RunError message
                    key = re.sub(r"[-+]?\d[\d.e+-]*", "#", line.strip())
                    if key not in warned:
                        warned.add(key)
                        log(line.rstrip())
            process.wait()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if process.poll() is None:
                _terminate(process)
            progress.close()
    return process.returncode, parser, stopped


def _terminate(process: subprocess.Popen) -> None:
    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=10)
    except ProcessLookupError:
        return
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


def _prune_restarts(rundir: Path) -> None:
    for _, path in restart_files(rundir)[:-KEEP_RESTARTS]:
        path.unlink(missing_ok=True)


def run_case(rundir: str | Path, *, nprocs: int = 1, force: bool = False, fresh: bool = False,
             progress_stream=sys.stderr, stop_check: StopCheck | None = None) -> dict:
    """Run, or resume, the LIGGGHTS case in `rundir` and write ``diagnostics.json``.

    Parameters
    ----------
    rundir : path-like
        A folder made by :func:`dem_cases.deck.render_deck`.
    nprocs : int
        MPI processes; the domain is split along the drum's longest axis
        across the bed.
    force : bool
        Run even if the time step exceeds the Rayleigh or Hertz bound (the
        in-run check then only warns).
    fresh : bool
        Start from step 0 even if the folder holds a finished or a
        resumable run, or the diagnostics of another deck.
    progress_stream : file-like
        Where progress and LIGGGHTS warnings go.
    stop_check : callable, optional
        For a scene with ``phases.average.until_error``: called at each
        check step (:data:`StopCheck`); the run ends at the first step it
        says stop. Without it such a run averages for its ``max``. Ignored
        for a fixed averaging span.

    Returns
    -------
    dict
        The diagnostics, as written to ``diagnostics.json``.

    Raises
    ------
    RunError
        On a refused time step, a LIGGGHTS error, lost atoms, a kinetic-energy
        blow-up, a run that ended short of its last step, diagnostics of
        another deck or of a run that lost grains (see :func:`finished_run`),
        or a folder that another process is running (see :func:`run_lock`).
    """
    if nprocs < 1:
        raise RunError(f"--np {nprocs}: allowed: a positive number of processes")
    rundir = Path(rundir)
    data = read_run_folder(rundir)
    with run_lock(rundir):
        return _run_locked(rundir, data, nprocs=nprocs, force=force, fresh=fresh, progress_stream=progress_stream,
                           stop_check=stop_check)


def _run_locked(rundir: Path, data: dict, *, nprocs: int, force: bool, fresh: bool, progress_stream,
                stop_check: StopCheck | None) -> dict:
    """The body of :func:`run_case`, under the run folder's lock."""
    derived = data["derived"]
    total = derived["steps"]["total"]
    target = derived.get("stop_check")
    diagnostics_path = rundir / DIAGNOSTICS_NAME
    if not fresh:
        finished, unfinished = finished_run(rundir, data)
        if finished is not None:
            progress_stream.write(f"{rundir.name}: already complete ({diagnostics_path})\n")
            return finished
        if unfinished is not None:
            progress_stream.write(f"{rundir.name}: not finished: {unfinished}; resuming\n")
    diagnostics_path.unlink(missing_ok=True)
    if not force:
        check_timestep(rundir, derived)

    restart = None
    if not fresh:
        rows, _, _ = merged_rows(previous_logs(rundir))
        restart = newest_complete_restart(rundir, rows[-1].step if rows else -1)
    current_log = rundir / LOG_NAME
    if restart is None:
        for old in previous_logs(rundir):
            old.unlink()
        for _, path in restart_files(rundir):
            path.unlink()
        deck = ["-in", "in.drum"]
    else:
        count = len(previous_logs(rundir))
        if current_log.exists():
            current_log.rename(rundir / f"{LOG_NAME}.{count}")
        deck = ["-in", "in.resume", "-var", "restart_file", str(restart[1].relative_to(rundir))]
    (rundir / "dumps").mkdir(exist_ok=True)
    (rundir / "restart").mkdir(exist_ok=True)

    def log(message: str) -> None:
        progress_stream.write(message + "\n")
        progress_stream.flush()

    if restart is not None:
        log(f"{rundir.name}: resuming from step {restart[0]} of {total} ({restart[1].name})")
    first = restart[0] if restart is not None else 0
    checks = None
    if target is not None:
        steps = [step for step in _check_steps(target) if step > first]
        checks = _Checks(steps, stop_check, total)
        if stop_check is None:
            log(f"{rundir.name}: note: this run checks no errors (no stop check given): it averages for its max")
    if restart is not None and restart[0] >= total:
        returncode, parsed, stopped, wall_time, cpu_time = 0, LogParser(), None, 0.0, 0.0  # every step was done
    else:
        returncode, parsed, stopped, wall_time, cpu_time = _attempt(rundir, deck, nprocs, force, derived,
                                                          progress_stream, log, checks)
    if stopped is not None:
        raise RunError(f"{rundir}: {stopped}")
    end = total
    if checks is not None and checks.stopped_at is not None and checks.stopped_at < total:
        end = checks.stopped_at
        _remove_after(rundir, derived, end)
        returncode = 0  # the runner ended LIGGGHTS itself
        parsed.rows = [row for row in parsed.rows if row.step <= end]
    if parsed.errors or returncode != 0:
        line = parsed.errors[0] if parsed.errors else f"liggghts exited with status {returncode}"
        raise RunError(f"{rundir}: LIGGGHTS failed: {line}")
    unlogged = unlogged_steps(rundir, parsed.rows)
    if unlogged:
        # Its dumps and restarts are as short as its log: keep none of the restarts it wrote.
        started = restart[0] if restart is not None else -1
        for step, path in restart_files(rundir):
            if step > started:
                path.unlink(missing_ok=True)
        raise RunError(
            f"{rundir}: LIGGGHTS could not write its output from step {unlogged[0]} on (log.liggghts stops"
            f" there; {_free_space(rundir)} free on that file system: a full disk?); its restarts are removed;"
            " make room and run again"
        )
    rows, loops, starts = merged_rows(previous_logs(rundir))
    rows = [row for row in rows if row.step <= end]
    if not rows or rows[-1].step < end - (derived["schedule"]["thermo_every"] if end < total else 0):
        reached = rows[-1].step if rows else 0
        raise RunError(f"{rundir}: the run stopped at step {reached} of {total}")
    expected = derived["particle_count"]
    short = [row for row in rows if row.step >= derived["steps"]["fill"] and row.atoms != expected]
    if short:
        raise RunError(
            f"{rundir}: {short[0].atoms} of {expected} grains in the drum at step {short[0].step};"
            " the fill phase ended before every batch was inserted, or grains were lost"
        )
    broken = broken_dumps(rundir, derived, end)
    if broken:
        raise RunError(
            f"{rundir}: {len(broken)} dump frame(s) missing or not whole, the first {broken[0]}"
            f" ({_free_space(rundir)} free on that file system: a full disk?); run again with --fresh"
        )
    _prune_restarts(rundir)
    diagnostics = compute_diagnostics(data, rows, loops, resumed_from=starts[1:],
                                      wall_time_s=wall_time, nprocs=nprocs, cpu_time_s=cpu_time, end_step=end)
    if checks is not None:
        diagnostics["average_stop"] = _average_stop(derived, checks, end)
    diagnostics["deck_sha256"] = deck_fingerprint(rundir)
    write_json(diagnostics_path, diagnostics)
    # A branched run's bed at its fill step is its parent's flowing bed, not a settled fill: no fill advice.
    advice = None if (rundir / BRANCH_SOURCE).is_file() else fill_advice(diagnostics)
    if advice:
        log(f"{rundir.name}: warning: {advice}")
    if checks is not None and checks.check is not None and not diagnostics["average_stop"]["met"]:
        last = checks.last.reason if checks.last is not None else "no check ran"
        log(f"{rundir.name}: warning: averaged for the maximum without meeting the errors asked for ({last})")
    return diagnostics


def _check_steps(target: dict) -> list[int]:
    """The check steps of ``derived.stop_check``: every ``every_steps`` from ``first_step``, and the last step."""
    every, last = target["every_steps"], target["last_step"]
    return [*range(target["first_step"], last, every), last]


def _average_stop(derived: dict, checks: _Checks, end: int) -> dict:
    """``diagnostics.json``'s account of a run that averages until its errors are met."""
    dt, unit = derived["timestep_si"], derived["time_unit_si"]
    start = derived["steps"]["fill"] + derived["steps"]["transient"]
    met = checks.last is not None and checks.last.stop
    return {
        "until_error": derived["stop_check"]["until_error"],
        "checked": checks.check is not None,
        "met": met,
        "stopped": end < derived["steps"]["total"],
        "step": end,
        "average_time": (end - start) * dt / unit,
        "average_time_max": derived["steps"]["average"] * dt / unit,
        "check_cpu_time_s": checks.cpu_s,
        "checks": checks.done,
    }


def _remove_after(rundir: Path, derived: dict, end: int) -> None:
    """Remove the frames, contact lists and restarts a run wrote after the step where it stopped."""
    patterns = [derived.get("dump_pattern", "dumps/drum.*.lammpsdump"), "restart/drum.*.restart"]
    patterns += [dump["pattern"] for dump in (derived.get("contact_dumps") or {}).values() if isinstance(dump, dict)]
    for pattern in patterns:
        for path in rundir.glob(pattern):
            digits = path.name.split(".")[1]
            if digits.isdigit() and int(digits) > end:
                path.unlink(missing_ok=True)


def fill_advice(diagnostics: dict) -> str | None:
    """What to change when the settled bed missed the requested fill by more than the tolerance."""
    settled, requested = diagnostics["fill_fraction_settled"], diagnostics["fill_fraction_requested"]
    miss = settled / requested - 1.0
    if abs(miss) <= physics.FILL_TOLERANCE:
        return None
    advice = (f"the bed settled to fill {settled:.3f} of the drum, {100 * miss:+.1f}% off the requested {requested:g}"
              f" (tolerance {100 * physics.FILL_TOLERANCE:.0f}%)")
    if diagnostics.get("packing_fraction_for_fill"):
        advice += (f"; it packed at {diagnostics['packing_fraction_for_fill']:.3f}, not the"
                   f" {diagnostics['packing_fraction_used']:.3f} that sized it: set numerics.packing_fraction"
                   f" to {diagnostics['packing_fraction_for_fill']:.3f}")
    return advice


def _attempt(rundir: Path, deck: list[str], nprocs: int, force: bool, derived: dict,
             progress_stream, log: Callable[[str], None],
             checks: _Checks | None = None) -> tuple[int, LogParser, str | None, float, float]:
    """One LIGGGHTS attempt: (exit code, parsed output, why it was stopped, wall time in s, CPU time in s).

    The CPU time is that of LIGGGHTS and every process under it (mpirun's
    ranks), from the kernel's accounting of reaped children.
    """
    total = derived["steps"]["total"]
    command = [
        *liggghts_command(nprocs), *deck,
        "-var", "timestep_error", "no" if force else "yes",
        "-log", LOG_NAME, "-echo", "none",
    ]
    mass = derived["particle_mass_si"]
    ke_limit = BLOWUP_FACTOR * derived["particle_count"] * 0.5 * mass * derived["impact_speed_si"] ** 2
    started, cpu_before = time.monotonic(), children_cpu_s()
    returncode, parsed, stopped = stream_run(command, rundir, ke_limit,
                                             Progress(rundir.name, total, progress_stream), log, checks)
    cpu = children_cpu_s() - cpu_before
    if checks is not None and checks.group_cpu_s is not None:
        cpu = max(cpu, checks.group_cpu_s)
    return returncode, parsed, stopped, time.monotonic() - started, cpu


def _process_group_cpu_s(pgid: int) -> float | None:
    """User and system CPU seconds of the live processes in process group `pgid` (from /proc); None if unreadable."""
    ticks = os.sysconf("SC_CLK_TCK")
    total = 0.0
    try:
        entries = [entry for entry in os.listdir("/proc") if entry.isdigit()]
    except OSError:
        return None
    for entry in entries:
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue  # gone meanwhile
        fields = stat[stat.rindex(")") + 2:].split()  # after the command name, which may hold spaces
        if int(fields[2]) == pgid:  # field 5 of stat: the process group
            total += (int(fields[11]) + int(fields[12])) / ticks  # fields 14, 15: utime, stime
    return total
