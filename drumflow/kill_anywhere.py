"""Kill anywhere: SIGKILL a one-case workflow inside a chosen rule, run it again, and check what it left.

Shared by ``tests/workflow/test_kill_anywhere.py`` (two kills in make test)
and ``benchmarks/kill_anywhere.py`` (eight trials and five seeds, the
committed result). It runs the checkout's own workflow (its ``Snakefile``
and ``config/smoke.yaml``, :data:`REPO`) with the ``snakemake`` beside the
running Python, as the editable install of ``make install`` has them.

The campaign is one tiny case: the smoke drum (H = 10 d, 346 grains) at
Omega = 0.03 with a 0.5 s transient and a 0.6 s average, whose targets are
its fit (``fit_profile``) and the campaign's verdicts (``judge_campaign``),
so that its jobs are rendering, LIGGGHTS, coarse-graining and the two fits
(no analysis variants).

A kill is aimed by the job's own progress: the wanted rule's job has been
logged as started in Snakemake's log, its processes (the rule's script and
everything under it, LIGGGHTS included) have used the CPU seconds drawn by
the caller, and then the whole process group gets SIGKILL (the runner's
LIGGGHTS dies with it, by PR_SET_PDEATHSIG). CPU seconds, unlike wall
seconds, are not stretched by whatever else the machine is running, so a
moment drawn as a fraction of the uninterrupted run's CPU seconds for the
rule (:func:`run_reference` measures them the same way) falls inside the
job under any load. Read after the kill, the log says which jobs were
running: that is where the kill landed.

After each kill, :func:`unfinished_outputs` checks that no file looks
finished when it is not: every output present must be whole (JSON that
parses, a profile that the strict reader reads with its sidecar, tables of
consistent rows, a deck whose files are all there), a run's
``diagnostics.json`` must say that every step ran, and nothing of a partial
write may stand under a final name. Then the workflow is run again as
docs/workflow.md says (``--unlock``, then the same command; the workflow
profile reruns incomplete jobs).
"""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
"""The drumflow checkout whose workflow is run (its Snakefile and config/)."""
CONFIG_DIR = REPO / "config"
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))

CAMPAIGN = "kill"
CASE = "kill_h10_omega0.03"
STAGES = ("render_deck", "run_liggghts", "coarse_grain_profiles", "fit_profile", "judge_campaign")
TARGETS = (f"results/fit_profile/{CASE}/fit.json", f"results/judge_campaign/{CAMPAIGN}/campaign.json")
DECK_FILES = ("in.drum", "in.resume", "physics.lmp", "rotate.lmp")


def snakemake_command(workdir: Path, *args: str) -> list[str]:
    """The command line of Snakemake on the repository's workflow, run in `workdir`."""
    return [SNAKEMAKE, "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir), *args]


def run_snakemake(workdir: Path, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run Snakemake to the end (in its own process group, killed whole on a time-out).

    Raises
    ------
    RuntimeError
        If it has not finished within `timeout` seconds, with the end of its output.
    """
    with subprocess.Popen(snakemake_command(workdir, *args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, start_new_session=True, cwd=workdir) as process:
        try:
            output, _ = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            output, _ = process.communicate()
            raise RuntimeError(f"snakemake {' '.join(args)} did not finish within {timeout:.0f} s:\n"
                               f"{output[-4000:]}") from None
    return subprocess.CompletedProcess(process.args, process.returncode, output, "")


def write_config(path: Path, seed: int = 1) -> Path:
    """The one-case campaign: config/smoke.yaml at Omega = 0.03, shorter phases, the given seed, no analysis variants.

    Without variants every rule's script runs in one job at a time, which
    :func:`job_cpu_seconds` needs to tell the jobs apart.
    """
    config = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())
    config["analysis_variants"] = {}
    config["campaign"] = {
        "name": CAMPAIGN,
        "set": {"phases.transient": {"seconds": 0.5}, "phases.average": {"seconds": 0.6}, "seed": seed},
        "groups": [{"scene": "smoke", "label": "h10", "sweep": {"drum.omega": [0.03]}}],
    }
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def jobs(log_text: str) -> tuple[dict[str, str], set[str]]:
    """From Snakemake's log: the rule of every job logged as started (by job id), and the ids logged as finished."""
    started, finished = {}, set()
    for block in re.split(r"\n(?=\S)", log_text):
        rule = re.match(r"(?:local)?rule (\w+):", block)
        job = re.search(r"^\s+jobid: (\d+)", block, flags=re.M)
        if rule and job:
            started[job[1]] = rule[1]
    finished.update(re.findall(r"Finished jobid: (\d+)", log_text))
    return started, finished


def running_rules(log_text: str) -> list[str]:
    """Rules whose jobs were logged as started and not as finished."""
    started, finished = jobs(log_text)
    return sorted(rule for job, rule in started.items() if job not in finished)


def _processes_in(folder: Path) -> list[int]:
    """Ids of the processes whose working directory lies in `folder` (LIGGGHTS runs in its run folder)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cwd = Path(os.readlink(entry / "cwd"))
            except OSError:
                continue
            if cwd == folder or folder in cwd.parents:
                found.append(int(entry.name))
    return found


_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def _stat(pid: str) -> tuple[int, float] | None:
    """A process's parent and the CPU seconds it has used (user and system), or None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as handle:
            stat = handle.read()
    except OSError:
        return None
    fields = stat[stat.rindex(b")") + 2:].split()  # after "pid (comm) ": state, ppid, ...
    return int(fields[1]), (int(fields[11]) + int(fields[12])) * _TICK_S


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as handle:
            return handle.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def process_tree() -> tuple[dict[int, tuple[int, float]], dict[int, list[int]]]:
    """One read of /proc: every process's parent and CPU seconds, and every process's children."""
    stats = {int(pid): st for pid in os.listdir("/proc") if pid.isdigit() and (st := _stat(pid)) is not None}
    children: dict[int, list[int]] = {}
    for pid, (ppid, _) in stats.items():
        children.setdefault(ppid, []).append(pid)
    return stats, children


def job_cpu_seconds(root: int, stage: str, tree=None) -> float | None:
    """CPU seconds used so far by the job of rule `stage` under process `root` (None when none is running).

    The job's processes are those below `root` whose command line runs the
    rule's script (Snakemake runs ``workflow/scripts/<stage>.py`` as a copy
    named ``.snakemake/scripts/tmp*.<stage>.py``), and all of theirs.
    `tree` is a :func:`process_tree` already read, to look up several jobs in one read.
    """
    stats, children = process_tree() if tree is None else tree
    below, stack = [], [root]
    while stack:
        for child in children.get(stack.pop(), []):
            below.append(child)
            stack.append(child)
    matching = [pid for pid in below if f".{stage}.py" in _cmdline(pid)]
    if not matching:
        return None
    roots = [pid for pid in matching if stats[pid][0] not in matching]
    if len(roots) > 1:  # the campaign has no analysis variants, whose rule runs the same script
        raise RuntimeError(f"{len(roots)} jobs run {stage}.py at once; cannot tell which to aim at")
    job, stack = set(), roots
    while stack:
        pid = stack.pop()
        if pid not in job:
            job.add(pid)
            stack += children.get(pid, [])
    return sum(stats[pid][1] for pid in job)


@dataclass
class Kill:
    """Where one SIGKILL landed."""

    stage: str
    cpu_s: float
    delay_s: float
    running: list[str]
    finished_rules: list[str]
    elapsed_s: float
    survivors: list[int] = field(default_factory=list)

    @property
    def landed(self) -> bool:
        """The aimed rule was still running when the kill came."""
        return self.stage in self.running


POLL_S = 0.05
"""How often the job's CPU seconds and Snakemake's log are read while aiming or measuring (a read costs about
2 ms of CPU)."""


def kill_during(workdir: Path, config: Path, stage: str, cpu_s: float, log_name: str, timeout: float = 600.0) -> Kill:
    """Start the workflow (or start it again), SIGKILL it once `stage`'s job has used `cpu_s`, and say where it landed.

    A workflow killed before is unlocked first, as a person would. Should
    the job end before it has used `cpu_s`, the kill comes at once and
    :attr:`Kill.landed` is false.

    Raises
    ------
    RuntimeError
        If the workflow ends, or `stage` does not start, before the kill.
    """
    locks = workdir / ".snakemake" / "locks"
    if locks.is_dir() and any(locks.iterdir()):
        unlock(workdir, config)
    log_path = workdir / log_name
    command = snakemake_command(workdir, *TARGETS, "--cores", "2", "--configfile", str(config))
    started_at = time.monotonic()
    with log_path.open("w") as log:
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=workdir)
    try:
        deadline = time.monotonic() + timeout
        while stage not in running_rules(log_path.read_text()):
            if process.poll() is not None:
                msg = f"the workflow ended (status {process.returncode}) before {stage} started:\n" + \
                      log_path.read_text()[-3000:]
                raise RuntimeError(msg)
            if time.monotonic() > deadline:
                raise RuntimeError(f"{stage} did not start within {timeout:.0f} s")
            time.sleep(POLL_S)
        stage_at = time.monotonic()
        while True:
            used = job_cpu_seconds(process.pid, stage)
            if used is not None and used >= cpu_s:
                break
            if used is None and stage not in running_rules(log_path.read_text()):
                break  # the job ended first: the kill will not land
            if process.poll() is not None or time.monotonic() > deadline:
                break
            time.sleep(POLL_S)
        delay = time.monotonic() - stage_at
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    elapsed = time.monotonic() - started_at
    # The kernel kills LIGGGHTS once the runner is gone; give it a moment, then look for survivors.
    for _ in range(50):
        survivors = _processes_in(workdir)
        if not survivors:
            break
        time.sleep(0.1)
    text = log_path.read_text()
    started, finished = jobs(text)
    return Kill(stage=stage, cpu_s=cpu_s, delay_s=delay, running=running_rules(text),
                finished_rules=sorted(started[j] for j in finished if j in started), elapsed_s=elapsed,
                survivors=survivors)


def unlock(workdir: Path, config: Path) -> None:
    """``snakemake --unlock``: a SIGKILL leaves Snakemake's lock behind (docs/workflow.md)."""
    done = run_snakemake(workdir, *TARGETS, "--unlock", "--cores", "2", "--configfile", str(config), timeout=120)
    if done.returncode != 0:
        raise RuntimeError(f"snakemake --unlock failed:\n{done.stdout[-3000:]}")


def run_again(workdir: Path, config: Path, log_name: str, timeout: float = 600.0) -> str:
    """After a SIGKILL: ``--unlock``, then the same command to the end; returns Snakemake's output."""
    unlock(workdir, config)
    done = run_snakemake(workdir, *TARGETS, "--cores", "2", "--configfile", str(config), timeout=timeout)
    (workdir / log_name).write_text(done.stdout)
    if done.returncode != 0:
        raise RuntimeError(f"the run after the kill failed:\n{done.stdout[-5000:]}")
    return done.stdout


REFERENCE_CPU_NAME = "reference_cpu_seconds.json"


def run_reference(workdir: Path, config: Path, timeout: float = 600.0) -> str:
    """The uninterrupted run; the CPU seconds each rule's job used go to ``reference_cpu_seconds.json``.

    They are read as :func:`kill_during` reads them, every :data:`POLL_S`,
    so they fall short of the truth by at most one poll's worth.
    """
    log_path = workdir / "reference.log"
    command = snakemake_command(workdir, *TARGETS, "--cores", "2", "--configfile", str(config))
    cpu: dict[str, float] = {}
    with log_path.open("w") as log:
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=workdir)
    try:
        deadline = time.monotonic() + timeout
        while process.poll() is None:
            if time.monotonic() > deadline:
                raise RuntimeError(f"the uninterrupted run did not finish within {timeout:.0f} s")
            tree = process_tree()
            for stage in set(running_rules(log_path.read_text())):
                used = job_cpu_seconds(process.pid, stage, tree)
                if used is not None:
                    cpu[stage] = max(cpu.get(stage, 0.0), used)
            time.sleep(POLL_S)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    output = log_path.read_text()
    if process.returncode != 0:
        raise RuntimeError(f"the uninterrupted run failed:\n{output[-5000:]}")
    (workdir / REFERENCE_CPU_NAME).write_text(json.dumps(cpu, indent=1, sort_keys=True) + "\n")
    return output


def rule_cpu_seconds(workdir: Path) -> dict[str, float]:
    """CPU seconds of each rule's job in the uninterrupted run of :func:`run_reference`."""
    return json.loads((workdir / REFERENCE_CPU_NAME).read_text())


def rule_seconds(workdir: Path) -> dict[str, float]:
    """Wall seconds of each rule's job in a finished run, from Snakemake's benchmark files."""
    out = {}
    for tsv in (workdir / "results" / "benchmarks").glob("*/*.tsv"):
        with tsv.open() as handle:
            row = next(csv.DictReader(handle, delimiter="\t"))
        out[tsv.parent.name] = float(row["s"])
    return out


def _json(path: Path) -> str | None:
    try:
        json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f"{path}: not whole JSON ({exc})"
    return None


def _table(path: Path) -> str | None:
    try:
        with path.open(newline="") as handle:
            rows = [row for row in csv.reader(handle, delimiter="\t" if path.suffix == ".tsv" else ",") if row]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        return f"{path}: not a readable table ({exc})"
    if len(rows) < 2 or len({len(row) for row in rows}) != 1:
        return f"{path}: not a whole table ({len(rows)} rows of {sorted({len(r) for r in rows})} fields)"
    return None


def unfinished_outputs(workdir: Path, reference: Path | None = None) -> list[str]:
    """Files under results/ that look finished and are not (empty when every file present is whole).

    Parameters
    ----------
    workdir : Path
        The workflow's working directory, right after a kill or at the end.
    reference : Path, optional
        An uninterrupted run's working directory: a rendered deck must then
        equal its deck byte for byte (rendering is deterministic).
    """
    from dem_cases.runner import DIAGNOSTICS_NAME
    from drumflow_base.profile_table import ProfileFormatError, read_profile_table

    results = workdir / "results"
    problems = []
    for path in sorted(results.rglob("*")):
        if not path.is_file() or path.name.endswith(".part"):
            continue
        rule = path.relative_to(results).parts[0]
        if path.suffix == ".json":
            problem = _json(path)
        elif path.suffix == ".tsv" or (path.suffix == ".csv" and rule != "coarse_grain_profiles"):
            problem = _table(path)
        elif path.name == "profiles.csv":
            try:
                read_profile_table(path, require_sidecar=True)
                problem = None
            except ProfileFormatError as exc:
                problem = f"{path}: {exc}"
        else:
            continue
        if problem:
            problems.append(problem)
    for diagnostics in results.glob(f"run_liggghts/*/{DIAGNOSTICS_NAME}"):
        data = json.loads(diagnostics.read_text())
        if data.get("steps_done") != data.get("steps_total"):
            problems.append(f"{diagnostics}: {data.get('steps_done')} of {data.get('steps_total')} steps")
        problems += _dumps_problems(diagnostics.parent, data)
    for scene in results.glob("render_deck/*/scene.json"):
        for name in DECK_FILES:
            deck = scene.parent / name
            if not deck.is_file():
                problems.append(f"{scene}: written, but {name} is missing")
            elif reference is not None:
                twin = reference / deck.relative_to(workdir)
                if twin.is_file() and twin.read_bytes() != deck.read_bytes():
                    problems.append(f"{deck}: differs from the uninterrupted run's")
    return problems


def _dumps_problems(rundir: Path, diagnostics: dict) -> list[str]:
    """A finished run's dumps: every frame readable, one per dump interval of the turning phases."""
    from postproc.dumps import expand_dump_paths, scan_dumps
    from postproc.errors import DumpFormatError

    try:
        headers = scan_dumps(expand_dump_paths([rundir / "dumps"]))
    except DumpFormatError as exc:
        return [f"{rundir}: finished, but its dumps do not read: {exc}"]
    steps = [h.step for h in headers]
    if len(set(np.diff(steps))) > 1:
        return [f"{rundir}: finished, but its frames are not evenly spaced: {steps}"]
    return []


def part_files(workdir: Path) -> list[str]:
    """Temporary files of atomic writes that a kill left behind (hidden, ending in .part: nothing reads them)."""
    return sorted(str(p.relative_to(workdir)) for p in (workdir / "results").rglob(".*.part"))


def resumed_from(workdir: Path) -> list[int]:
    """The steps the run was resumed from (empty when it ran from step 0 in one go)."""
    diagnostics = json.loads((workdir / "results" / "run_liggghts" / CASE / "diagnostics.json").read_text())
    return list(diagnostics.get("resumed_from") or [])


def profile(workdir: Path) -> tuple[dict, dict]:
    """The case's profile: columns by z (rounded to 1e-9 d) and its sidecar."""
    from drumflow_base.profile_table import read_profile_table

    table = read_profile_table(workdir / "results" / "coarse_grain_profiles" / CASE / "profiles.csv",
                               ("z", "velocity_rel", "velocity_rel_err", "volume_fraction", "volume_fraction_err"),
                               require_sidecar=True)
    return table, table.sidecar


def same_bytes(a: Path, b: Path) -> bool:
    """The two runs' profile CSVs are identical, byte for byte."""
    path = Path("results") / "coarse_grain_profiles" / CASE / "profiles.csv"
    return (a / path).read_bytes() == (b / path).read_bytes()


def profile_distance(a: Path, b: Path) -> dict:
    """How far apart two runs' profiles are, in units of their combined standard errors.

    Over the depths both profiles hold: the largest and the RMS of
    ``|x_a - x_b| / sqrt(err_a^2 + err_b^2)`` for the bed-frame velocity and
    the volume fraction, and the same for theta.
    """
    (ta, sa), (tb, sb) = profile(a), profile(b)
    za, zb = np.round(ta["z"], 9), np.round(tb["z"], 9)
    common, ia, ib = np.intersect1d(za, zb, return_indices=True)
    out = {"rows": int(common.size), "rows_a": int(za.size), "rows_b": int(zb.size)}
    for name in ("velocity_rel", "volume_fraction"):
        scale = np.hypot(ta[f"{name}_err"][ia], tb[f"{name}_err"][ib])
        pull = np.abs(ta[name][ia] - tb[name][ib]) / np.where(scale > 0, scale, np.inf)
        out[f"{name}_pull_max"] = float(pull.max())
        out[f"{name}_pull_rms"] = float(np.sqrt(np.mean(pull**2)))
    out["theta_pull"] = float(abs(sa["theta_deg"] - sb["theta_deg"]) / np.hypot(sa["theta_err_deg"], sb["theta_err_deg"]))
    return out
