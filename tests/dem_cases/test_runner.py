"""dem_cases.runner: its bookkeeping without LIGGGHTS (logs, restarts, progress, time-step checks, when a run is done,
one run at a time), then real LIGGGHTS runs of the smoke drum (marked dem): physics checks, kill and resume on two
MPI processes, loud failures, a full disk."""

import fcntl
import io
import json
import os
import signal
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dem_cases import runner
from dem_cases.deck import render_deck
from dem_cases.errors import RenderError, RunError
from dem_cases.logs import LogParser, parse_log
from dem_cases.runner import (
    Progress,
    broken_dumps,
    check_timestep,
    deck_fingerprint,
    fill_advice,
    merged_rows,
    newest_complete_restart,
    read_run_folder,
    restart_files,
    run_case,
    run_lock,
    unlogged_steps,
)
from dem_cases.spec import builtin_scene, load_scene

LOG = """\
LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26)
    Step    Atoms         KinEng          bed_x          bed_y       wall_sli
       0        0              0              0              0              0
insertion: proc 0 at 50 %
INFO: Particle insertion fill: inserted 96 particle templates
WARNING: Particle insertion: Less insertions than requested (./src/fix_insert.cpp:814)
     450       96   0.0018680849   0.0007877689  -0.0052031384     -7.2942362
     900       96   0.0010000000   0.0007000000  -0.0050000000      0.5
Loop time of 2.5 on 1 procs for 900 steps with 96 atoms, finish time Sun Dec 13 01:50:59 2026
    Step    Atoms         KinEng          bed_x          bed_y       wall_sli
     900       96   0.0010000000   0.0007000000  -0.0050000000      0.5
    1350       96   0.0020000000   0.0008000000  -0.0040000000      0.9
ERROR: Lost atoms: original 96 current 95 (./src/thermo.cpp:398)
"""


def test_log_parser_reads_rows_loops_warnings_and_errors():
    parser = LogParser()
    for line in LOG.splitlines(keepends=True):
        parser.feed(line)
    assert [row.step for row in parser.rows] == [0, 450, 900, 900, 1350]
    assert parser.rows[1].atoms == 96 and parser.rows[1].wall_slip == pytest.approx(-7.2942362)
    assert len(parser.loops) == 1 and parser.loops[0].steps == 900 and parser.loops[0].seconds == 2.5
    assert parser.warnings == ["WARNING: Particle insertion: Less insertions than requested (./src/fix_insert.cpp:814)"]
    assert parser.errors == ["ERROR: Lost atoms: original 96 current 95 (./src/thermo.cpp:398)"]


def test_a_later_attempt_replaces_the_steps_it_reran(tmp_path):
    first = tmp_path / "log.liggghts.1"
    second = tmp_path / "log.liggghts"
    header = "Step Atoms KinEng bed_x bed_y wall_slip\n"
    first.write_text(header + "".join(f"{s} 10 1.0 0.1 -0.1 0.9\n" for s in (0, 100, 200, 300)))
    second.write_text(header + "".join(f"{s} 10 2.0 0.1 -0.1 0.9\n" for s in (200, 300, 400)))
    rows, loops, starts = merged_rows([first, second])
    assert [row.step for row in rows] == [0, 100, 200, 300, 400]
    assert [row.ke for row in rows] == [1.0, 1.0, 2.0, 2.0, 2.0]
    assert starts == [0, 200] and loops == []


def test_restart_written_after_the_last_logged_step_is_not_trusted(tmp_path):
    (tmp_path / "restart").mkdir()
    for step in (100, 200, 300):
        (tmp_path / "restart" / f"drum.{step}.restart").write_bytes(b"x")
    step, path = newest_complete_restart(tmp_path, last_logged_step=250)
    assert step == 200 and path.name == "drum.200.restart"
    assert newest_complete_restart(tmp_path, last_logged_step=50) is None


def test_progress_in_a_log_prints_a_line_every_few_percent():
    stream = io.StringIO()
    progress = Progress("case", 1000, stream, every_percent=25.0)
    for step in range(0, 1001, 50):
        progress.update(step)
    lines = stream.getvalue().splitlines()
    assert [line.split()[1] for line in lines] == ["0.0%", "25.0%", "50.0%", "75.0%", "100.0%"]
    assert all("s left" in line for line in lines)


@pytest.fixture
def smoke_rundir(tmp_path):
    render_deck(load_scene(builtin_scene("smoke")), tmp_path)
    return tmp_path


def _set_timestep(rundir, factor):
    physics = rundir / "physics.lmp"
    derived = read_run_folder(rundir)["derived"]
    new = factor * derived["rayleigh_time_si"]
    lines = [f"timestep {new!r}" if line.startswith("timestep") else line
             for line in physics.read_text().splitlines()]
    physics.write_text("\n".join(lines) + "\n")


def test_timestep_above_rayleigh_bound_is_refused(smoke_rundir):
    _set_timestep(smoke_rundir, 0.3)
    with pytest.raises(RunError, match=r"0.300 of the Rayleigh time .* allowed: <= 0.2 \(use --force"):
        check_timestep(smoke_rundir, read_run_folder(smoke_rundir)["derived"])


def test_rendered_timestep_passes_the_check(smoke_rundir):
    check_timestep(smoke_rundir, read_run_folder(smoke_rundir)["derived"])


def test_cli_run_refuses_large_timestep_with_exit_2(smoke_rundir):
    _set_timestep(smoke_rundir, 0.5)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(smoke_rundir)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2
    assert "Rayleigh" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (smoke_rundir / "diagnostics.json").exists() and not (smoke_rundir / "dumps").exists()


def test_run_folder_without_scene_json(tmp_path):
    with pytest.raises(RenderError, match="scene.json: not found; render the case first"):
        read_run_folder(tmp_path)
    (tmp_path / "scene.json").write_text("{not json")
    with pytest.raises(RenderError, match=r"scene.json: not JSON \(Expecting property name"):
        read_run_folder(tmp_path)
    (tmp_path / "scene.json").write_text('{"derived": {"steps": {"fill": 1, "transient": 1, "average": 1}}}')
    with pytest.raises(RenderError, match="scene.json: derived.steps.total is missing$"):
        read_run_folder(tmp_path)


class _Ran(Exception):
    """Raised instead of starting LIGGGHTS: the runner decided to run."""


@pytest.fixture
def no_liggghts(monkeypatch):
    """Make an attempt to run LIGGGHTS raise _Ran, recording the deck it was given."""
    decks = []

    def attempt(rundir, deck, *args, **kwargs):
        decks.append(deck)
        raise _Ran

    monkeypatch.setattr(runner, "_attempt", attempt)
    return decks


def _finished(rundir, **changes) -> dict:
    derived = read_run_folder(rundir)["derived"]
    diagnostics = {"steps_done": derived["steps"]["total"], "steps_total": derived["steps"]["total"],
                   "atoms": derived["particle_count"], "atoms_constant": True,
                   "deck_sha256": deck_fingerprint(rundir), "theta_deg": 35.0}
    diagnostics.update(changes)
    (rundir / "diagnostics.json").write_text(json.dumps(diagnostics))
    return diagnostics


def test_a_finished_run_is_not_rerun(smoke_rundir, no_liggghts):
    diagnostics = _finished(smoke_rundir)
    stream = io.StringIO()
    assert run_case(smoke_rundir, progress_stream=stream) == diagnostics
    assert "already complete" in stream.getvalue() and no_liggghts == []


def test_finished_diagnostics_without_a_fingerprint_still_count(smoke_rundir, no_liggghts):
    diagnostics = _finished(smoke_rundir)
    del diagnostics["deck_sha256"]
    (smoke_rundir / "diagnostics.json").write_text(json.dumps(diagnostics))
    assert run_case(smoke_rundir, progress_stream=io.StringIO()) == diagnostics


@pytest.mark.parametrize(("text", "why"), [
    ('{"steps_done": 1, "atoms": 1}', "diagnostics.json is unreadable (steps_total is missing)"),
    ("{not json", "diagnostics.json is unreadable (not JSON (Expecting property name"),
    ("[]", "diagnostics.json is unreadable (not a drumflow diagnostics.json (a JSON list, not an object))"),
    ('{"steps_done": "all"}', "diagnostics.json is unreadable (steps_done is 'all'; expected a whole number)"),
    (None, "diagnostics.json says step 450 of"),
])
def test_diagnostics_short_of_the_last_step_are_not_taken_on_trust(smoke_rundir, no_liggghts, text, why):
    if text is None:
        _finished(smoke_rundir, steps_done=450)
    else:
        (smoke_rundir / "diagnostics.json").write_text(text)
    stream = io.StringIO()
    with pytest.raises(_Ran):
        run_case(smoke_rundir, progress_stream=stream)
    assert f"not finished: {why}" in stream.getvalue() and "; resuming" in stream.getvalue()
    assert no_liggghts == [["-in", "in.drum"]]  # no restart here: from step 0
    assert not (smoke_rundir / "diagnostics.json").exists()


def test_diagnostics_short_of_the_last_step_resume_from_the_newest_restart(smoke_rundir, no_liggghts):
    total = read_run_folder(smoke_rundir)["derived"]["steps"]["total"]
    _finished(smoke_rundir, steps_done=total // 2)
    header = "Step Atoms KinEng bed_x bed_y wall_slip\n"
    (smoke_rundir / "log.liggghts").write_text(header + "".join(f"{s} 10 1.0 0.1 -0.1 0.9\n" for s in (0, 100, 200)))
    (smoke_rundir / "restart").mkdir()
    (smoke_rundir / "restart" / "drum.200.restart").write_bytes(b"x")
    with pytest.raises(_Ran):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert no_liggghts == [["-in", "in.resume", "-var", "restart_file", "restart/drum.200.restart"]]


@pytest.mark.parametrize(("changes", "message"), [
    ({"steps_total": 900, "steps_done": 900}, r"written for a deck of 900 steps; this one has \d+; render the case again"),
    ({"deck_sha256": "0" * 64}, r"written for another deck: its deck_sha256 is not this deck's"),
    ({"atoms_constant": False}, r"that run lost grains \(\d+ of the \d+ inserted, atoms_constant False\)"),
    ({"atoms": 7}, r"that run lost grains \(7 of the \d+ inserted"),
])
def test_diagnostics_of_another_deck_or_with_grains_lost_are_refused(smoke_rundir, no_liggghts, changes, message):
    diagnostics = _finished(smoke_rundir, **changes)
    with pytest.raises(RunError, match=message + ".*--fresh"):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert json.loads((smoke_rundir / "diagnostics.json").read_text()) == diagnostics  # left as it was
    assert no_liggghts == []


def test_a_changed_deck_changes_the_fingerprint(smoke_rundir):
    before = deck_fingerprint(smoke_rundir)
    with open(smoke_rundir / "physics.lmp", "a") as handle:
        handle.write("# edited\n")
    assert deck_fingerprint(smoke_rundir) != before


def test_cli_refuses_another_decks_diagnostics_in_one_line(smoke_rundir):
    _finished(smoke_rundir, steps_total=900, steps_done=900)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(smoke_rundir)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "written for a deck of 900 steps" in result.stderr
    assert not (smoke_rundir / "dumps").exists()


def test_fresh_runs_over_another_decks_diagnostics(smoke_rundir, no_liggghts):
    _finished(smoke_rundir, steps_total=900, steps_done=900)
    with pytest.raises(_Ran):
        run_case(smoke_rundir, fresh=True, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


@pytest.fixture
def held_lock():
    """Take a run folder's lock from this process, as a running ``dem_cases run`` holds it."""
    fds = []

    def hold(rundir, pid="4242"):
        fd = os.open(rundir / "run.lock", os.O_RDWR | os.O_CREAT, 0o644)
        fds.append(fd)
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.pwrite(fd, f"{pid}\n".encode(), 0)

    yield hold
    for fd in fds:
        os.close(fd)


def test_a_second_run_of_a_running_folder_is_refused_in_one_line(smoke_rundir, held_lock):
    held_lock(smoke_rundir)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(smoke_rundir)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2
    assert result.stderr == (f"error: {smoke_rundir}: already running (process 4242 holds run.lock);"
                             " wait for it to end, or stop it, before running this folder again\n")
    assert not (smoke_rundir / "dumps").exists() and not (smoke_rundir / "log.liggghts").exists()


def test_a_running_workdir_is_not_staged_over(smoke_rundir, tmp_path, held_lock):
    workdir = tmp_path / "work"
    workdir.mkdir()
    held_lock(workdir)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(smoke_rundir), "--workdir", str(workdir)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "already running" in result.stderr
    assert sorted(p.name for p in workdir.iterdir()) == ["run.lock"]


def test_the_lock_dies_with_its_holder_even_by_sigkill(smoke_rundir):
    code = ("import sys, time; from dem_cases.runner import run_lock\n"
            "with run_lock(sys.argv[1]):\n    print('locked', flush=True); time.sleep(60)\n")
    holder = subprocess.Popen([sys.executable, "-c", code, str(smoke_rundir)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "locked\n"
        with pytest.raises(RunError, match=rf"already running \(process {holder.pid} holds run.lock\)"), \
                run_lock(smoke_rundir):
            pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
        holder.stdout.close()
    with run_lock(smoke_rundir):  # no stale lock
        assert (smoke_rundir / "run.lock").read_text() == f"{os.getpid()}\n"


def test_the_lock_is_taken_once_per_process(smoke_rundir):
    """Nested in one process the lock is held once: the inner block neither blocks nor releases the outer's."""
    code = ("import sys; from dem_cases.runner import run_lock\n"
            "try:\n    with run_lock(sys.argv[1]):\n        print('took it')\n"
            "except Exception as exc:\n    print(type(exc).__name__)\n")

    def other_process():
        return subprocess.run([sys.executable, "-c", code, str(smoke_rundir)], capture_output=True, text=True,
                              check=True).stdout.strip()

    with run_lock(smoke_rundir):
        with run_lock(smoke_rundir):
            assert (smoke_rundir / "run.lock").read_text() == f"{os.getpid()}\n"
        assert other_process() == "RunError"  # still held after the inner block
    assert other_process() == "took it"  # released with the outer block


def test_thermo_lines_that_never_reached_the_log_are_found(tmp_path):
    header = "Step Atoms KinEng bed_x bed_y wall_slip\n"
    (tmp_path / "log.liggghts").write_text(header + "0 10 1.0 0.1 -0.1 0.9\n100 10 1.0 0.1 -0.1 0.9\n")
    parser = LogParser()
    for line in (header + "".join(f"{s} 10 1.0 0.1 -0.1 0.9\n" for s in (0, 100, 200, 300))).splitlines(True):
        parser.feed(line)
    assert unlogged_steps(tmp_path, parser.rows) == [200, 300]
    assert unlogged_steps(tmp_path, parser.rows[:2]) == []


def test_an_empty_restart_is_never_whole(tmp_path):
    (tmp_path / "restart").mkdir()
    (tmp_path / "restart" / "drum.100.restart").write_bytes(b"x")
    (tmp_path / "restart" / "drum.200.restart").write_bytes(b"")  # what a full disk leaves
    assert newest_complete_restart(tmp_path, last_logged_step=300)[0] == 100


def _frames(rundir, kind, steps=(100, 200, 300), natoms=5):
    from postproc.dumps import write_binary_dump, write_text_dump

    rng = np.random.default_rng(7)
    (rundir / "dumps").mkdir()
    for step in steps:
        writer, name = (write_binary_dump, f"drum.{step:010d}.bin") if kind == "binary" else \
            (write_text_dump, f"drum.{step:010d}.lammpsdump")
        extra = {"nchunk": 2} if kind == "binary" else {}
        writer(rundir / "dumps" / name, step, np.arange(1, natoms + 1), rng.random((natoms, 3)),
               rng.random((natoms, 3)), np.full(natoms, 0.0015), (0, 0, 0), (1, 1, 1), **extra)
    pattern = "dumps/drum.*.bin" if kind == "binary" else "dumps/drum.*.lammpsdump"
    return {"steps": {"fill": 100, "total": 300}, "dump_every_steps": 100, "particle_count": natoms,
            "dump_pattern": pattern}


@pytest.mark.parametrize("kind", ["text", "binary"])
def test_dump_frames_cut_short_or_missing_are_found(tmp_path, kind):
    derived = _frames(tmp_path, kind)
    assert broken_dumps(tmp_path, derived) == []
    frames = sorted((tmp_path / "dumps").iterdir())
    whole = frames[1].read_bytes()
    for cut in (1, len(whole) // 2, len(whole)):
        frames[1].write_bytes(whole[:-cut])  # what a full disk leaves, down to an empty file
        assert broken_dumps(tmp_path, derived) == [frames[1].name], cut
    frames[1].write_bytes(whole)
    frames[2].unlink()
    assert broken_dumps(tmp_path, derived) == ["the frame of step 300 (missing)"]


def test_a_frame_with_another_grain_count_is_not_whole(tmp_path):
    derived = _frames(tmp_path, "binary")
    assert broken_dumps(tmp_path, {**derived, "particle_count": 4}) == [
        p.name for p in sorted((tmp_path / "dumps").iterdir())]


def test_a_fill_within_tolerance_gets_no_advice():
    assert fill_advice({"fill_fraction_settled": 0.48, "fill_fraction_requested": 0.5,
                        "packing_fraction_used": 0.517, "packing_fraction_for_fill": 0.54}) is None


def test_a_missed_fill_says_by_how_much_and_which_packing_to_set():
    advice = fill_advice({"fill_fraction_settled": 0.461, "fill_fraction_requested": 0.5,
                          "packing_fraction_used": 0.517, "packing_fraction_for_fill": 0.5614})
    assert "0.461" in advice and "-7.8%" in advice
    assert "set numerics.packing_fraction to 0.561" in advice


# --- real LIGGGHTS runs of the smoke drum ------------------------------------------------------


def _logged_step(rundir: Path) -> int:
    log = rundir / "log.liggghts"
    if not log.exists():
        return -1
    rows = parse_log(log).rows
    return rows[-1].step if rows else -1


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    rundir = tmp_path_factory.mktemp("smoke")
    render_deck(load_scene(builtin_scene("smoke")), rundir)
    derived = read_run_folder(rundir)["derived"]
    total, fill = derived["steps"]["total"], derived["steps"]["fill"]
    process = subprocess.Popen([sys.executable, "-m", "dem_cases", "run", str(rundir)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    second = None
    try:
        while _logged_step(rundir) < total // 2 or not [s for s, _ in restart_files(rundir) if s > fill]:
            assert process.poll() is None, "the run ended before it could be killed"
            if second is None and _logged_step(rundir) > 0:  # LIGGGHTS is running: a second run must be refused
                second = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(rundir)],
                                        capture_output=True, text=True, timeout=60, check=False)
            assert time.monotonic() < deadline, "the run did not reach half way in 120 s"
            time.sleep(0.1)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    killed_at = _logged_step(rundir)
    assert not (rundir / "diagnostics.json").exists()
    stream = io.StringIO()
    diagnostics = run_case(rundir, nprocs=2, progress_stream=stream)  # the kernel dropped the killed run's lock
    return rundir, derived, diagnostics, killed_at, stream.getvalue(), second


@pytest.mark.dem
def test_resumed_run_finishes_every_step(killed_and_resumed):
    rundir, derived, diagnostics, killed_at, output, _ = killed_and_resumed
    total = derived["steps"]["total"]
    assert diagnostics["steps_done"] == total == diagnostics["steps_total"]
    [resumed] = diagnostics["resumed_from"]
    assert derived["steps"]["fill"] < resumed <= killed_at < total
    assert f"resuming from step {resumed}" in output
    assert diagnostics["nprocs"] == 2
    assert json.loads((rundir / "diagnostics.json").read_text())["steps_done"] == total


@pytest.mark.dem
def test_every_frame_holds_every_grain(killed_and_resumed):
    rundir, derived, diagnostics, *_ = killed_and_resumed
    frames = sorted((rundir / "dumps").glob("drum.*.lammpsdump"))
    steps = derived["steps"]
    expected = range(steps["fill"], steps["total"] + 1, derived["dump_every_steps"])
    assert [int(f.name.split(".")[1]) for f in frames] == list(expected)
    counts = {f.read_text().split("ITEM: NUMBER OF ATOMS\n")[1].split("\n")[0] for f in frames}
    assert counts == {str(derived["particle_count"])}
    assert diagnostics["atoms"] == derived["particle_count"] <= 400
    assert diagnostics["atoms_constant"]


@pytest.mark.dem
def test_wall_drives_the_bed_and_fill_is_as_asked(killed_and_resumed):
    _, _, diagnostics, *_ = killed_and_resumed
    assert diagnostics["wall_slip_ratio"] >= 0.8
    assert diagnostics["fill_fraction"] == pytest.approx(diagnostics["fill_fraction_requested"], rel=0.05)
    assert 25.0 < diagnostics["theta_deg"] < 50.0
    assert diagnostics["kinetic_energy_settled"] < 1e-3  # at rest before the drum turns
    assert diagnostics["particle_steps_per_second"] > 0
    # LIGGGHTS' own CPU seconds: some, and no more than its ranks could use in the attempt's wall time.
    assert 0.0 < diagnostics["cpu_time_s"] <= 1.05 * diagnostics["wall_time_s"] * diagnostics["nprocs"] + 0.5


@pytest.mark.dem
def test_diagnostics_series_cover_the_run(killed_and_resumed):
    _, derived, diagnostics, *_ = killed_and_resumed
    series = diagnostics["series"]
    lengths = {len(values) for values in series.values()}
    assert len(lengths) == 1
    assert series["time"] == sorted(series["time"]) and series["time"][0] < 0 < series["time"][-1]


@pytest.mark.dem
def test_old_restarts_are_pruned(killed_and_resumed):
    rundir, *_ = killed_and_resumed
    assert len(restart_files(rundir)) <= runner.KEEP_RESTARTS


@pytest.mark.dem
def test_a_second_run_while_the_first_runs_is_refused_in_one_line(killed_and_resumed):
    rundir, *_, second = killed_and_resumed
    assert second is not None, "the run was killed before a second one could be tried"
    assert second.returncode == 2
    assert second.stderr.count("\n") == 1 and f"{rundir}: already running (process " in second.stderr
    assert second.stdout == ""


@pytest.mark.dem
def test_diagnostics_name_their_deck(killed_and_resumed):
    rundir, _, diagnostics, *_ = killed_and_resumed
    assert diagnostics["deck_sha256"] == runner.deck_fingerprint(rundir)


@pytest.mark.dem
def test_diagnostics_short_of_the_last_step_are_rebuilt_not_trusted(killed_and_resumed, tmp_path):
    rundir, derived, diagnostics, *_ = killed_and_resumed
    copy = tmp_path / "copy"
    shutil.copytree(rundir, copy)
    total = derived["steps"]["total"]
    short = {**diagnostics, "steps_done": total // 2}
    (copy / "diagnostics.json").write_text(json.dumps(short))
    stream = io.StringIO()
    rebuilt = run_case(copy, progress_stream=stream)
    assert f"diagnostics.json says step {total // 2} of {total} was the last; resuming" in stream.getvalue()
    assert rebuilt["steps_done"] == total and rebuilt["atoms_constant"]
    assert rebuilt["theta_deg"] == pytest.approx(diagnostics["theta_deg"], abs=1e-9)
    assert json.loads((copy / "diagnostics.json").read_text())["steps_done"] == total


@pytest.mark.dem
def test_forced_huge_timestep_fails_loudly(smoke_rundir):
    _set_timestep(smoke_rundir, 10.0)
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR|kinetic energy blew up|lost grains|grains in the drum"):
        run_case(smoke_rundir, force=True, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


@pytest.mark.dem
def test_in_run_check_stops_a_step_above_the_rayleigh_bound(smoke_rundir, monkeypatch):
    # Skip the runner's own check, so that LIGGGHTS' check/timestep/gran has to catch it.
    monkeypatch.setattr(runner, "check_timestep", lambda *args: None)
    _set_timestep(smoke_rundir, 0.3)
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR.*"):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


@pytest.mark.dem
def test_deck_error_line_reaches_the_message(smoke_rundir):
    with open(smoke_rundir / "physics.lmp", "a") as handle:
        handle.write("fix broken all no_such_style\n")
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR: .*no_such_style|Invalid fix style"):
        run_case(smoke_rundir, progress_stream=io.StringIO())


@pytest.mark.dem
def test_kinetic_energy_blowup_stops_the_run(smoke_rundir, monkeypatch):
    monkeypatch.setattr(runner, "BLOWUP_FACTOR", 1e-30)
    with pytest.raises(RunError, match=r"kinetic energy blew up at step \d+"):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


@pytest.mark.dem
def test_same_seed_reproduces_the_frames(killed_and_resumed, tmp_path):
    # The killed attempt ran on one process from step 0; a fresh run of the
    # same scene and seed on one process must write the same frames up to
    # the step the resumed attempt restarted from.
    rundir, derived, diagnostics, *_ = killed_and_resumed
    [resumed] = diagnostics["resumed_from"]
    render_deck(load_scene(builtin_scene("smoke")), tmp_path)
    run_case(tmp_path, progress_stream=io.StringIO())
    frames = [f for f in sorted((rundir / "dumps").glob("drum.*.lammpsdump"))
              if int(f.name.split(".")[1]) <= resumed]
    assert len(frames) >= 2
    for frame in frames:
        assert (tmp_path / "dumps" / frame.name).read_text() == frame.read_text(), frame.name


@pytest.mark.dem
def test_a_full_disk_is_one_line_and_leaves_no_restart_to_resume_from(small_tmpfs):
    # 300 KiB: the smoke run needs some 1.3 MB of dumps, and LIGGGHTS writes on, exiting 0, when they do not fit;
    # with these shorter phases, some 0.6 MB.
    rundir = _until_error_rundir(small_tmpfs(300 * 1024) / "run", {"seconds": 0.3}, transient=0.2)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(rundir)],
                            capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 2
    [line] = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert result.stderr.endswith(line + "\n")
    assert "LIGGGHTS could not write its output from step" in line and "a full disk?" in line
    assert not (rundir / "diagnostics.json").exists()
    assert restart_files(rundir) == []  # short restarts are never resumed from


def _until_error_rundir(root: Path, average: dict, transient: float = 0.3) -> Path:
    scene = load_scene(builtin_scene("smoke")).model_dump(mode="json")
    scene["phases"]["transient"] = {"seconds": transient}
    scene["phases"]["average"] = average
    from dem_cases.spec import parse_scene

    render_deck(parse_scene(scene), root)
    return root


class _ScriptedCheck:
    """A stop check that says stop at its `stop_at`-th call, and notes what was on disk at each."""

    def __init__(self, stop_at: int | None):
        self.stop_at = stop_at
        self.calls = []

    def __call__(self, rundir, step):
        derived = read_run_folder(rundir)["derived"]
        whole = not broken_dumps(rundir, derived, step)
        self.calls.append((step, whole))
        stop = self.stop_at is not None and len(self.calls) >= self.stop_at
        return runner.StopDecision(stop, "scripted", {"call": len(self.calls)})


@pytest.fixture(scope="module")
def stopped_early(tmp_path_factory):
    rundir = _until_error_rundir(tmp_path_factory.mktemp("until"), {
        "until_error": {"gamma0": 0.05}, "max": {"seconds": 0.6}, "check_every": {"seconds": 0.1}})
    check = _ScriptedCheck(stop_at=2)
    stream = io.StringIO()
    diagnostics = run_case(rundir, stop_check=check, progress_stream=stream)
    return rundir, read_run_folder(rundir)["derived"], diagnostics, check, stream.getvalue()


@pytest.mark.dem
def test_a_run_stops_averaging_at_the_check_that_says_stop(stopped_early):
    rundir, derived, diagnostics, check, _ = stopped_early
    stop_check = derived["stop_check"]
    first, every = stop_check["first_step"], stop_check["every_steps"]
    # met from the second check on: stopped at the third, the second in a row; checked in order, none after
    assert runner.CONFIRM_CHECKS == 2
    assert [step for step, _ in check.calls] == [first, first + every, first + 2 * every]
    assert all(whole for _, whole in check.calls)  # every frame up to a checked step was on disk, whole
    end = first + 2 * every
    assert diagnostics["steps_done"] == end < diagnostics["steps_total"] == derived["steps"]["total"]
    stop = diagnostics["average_stop"]
    assert stop["stopped"] and stop["met"] and stop["step"] == end
    assert [(c["call"], c["stop"]) for c in stop["checks"]] == [(1, False), (2, True), (3, True)]
    frames = sorted(int(p.name.split(".")[1]) for p in (rundir / "dumps").glob("drum.*"))
    assert frames[-1] == end and frames[0] == derived["steps"]["fill"]
    assert not broken_dumps(rundir, derived, end)
    assert all(step <= end for step, _ in restart_files(rundir))
    assert diagnostics["atoms"] == derived["particle_count"] and diagnostics["atoms_constant"]


@pytest.mark.dem
def test_a_run_stopped_at_its_errors_counts_as_finished(stopped_early):
    rundir, _, diagnostics, _, _ = stopped_early
    stream = io.StringIO()
    again = run_case(rundir, stop_check=_ScriptedCheck(stop_at=None), progress_stream=stream)
    assert "already complete" in stream.getvalue()
    assert again == json.loads((rundir / "diagnostics.json").read_text()) == diagnostics


@pytest.mark.dem
def test_a_run_that_never_meets_its_errors_averages_for_max_and_says_so(tmp_path):
    rundir = _until_error_rundir(tmp_path, {"until_error": {"theta": 0.01}, "max": {"seconds": 0.3},
                                            "check_every": {"seconds": 0.1}}, transient=0.2)
    check = _ScriptedCheck(stop_at=None)
    stream = io.StringIO()
    diagnostics = run_case(rundir, stop_check=check, progress_stream=stream)
    total = read_run_folder(rundir)["derived"]["steps"]["total"]
    assert diagnostics["steps_done"] == total and check.calls[-1][0] == total
    assert not diagnostics["average_stop"]["met"] and not diagnostics["average_stop"]["stopped"]
    assert "averaged for the maximum without meeting the errors asked for (scripted)" in stream.getvalue()


def test_a_run_stops_only_when_its_errors_are_met_at_two_checks_in_a_row():
    answers = iter([True, False, True, True, True])
    checks = runner._Checks([10, 20, 30, 40, 50], lambda rundir, step: runner.StopDecision(next(answers), "x"), 50)
    said = []
    results = [checks.run(Path("case"), step, said.append) for step in (10, 20, 30, 40)]
    assert results == [False, False, False, True] and checks.stopped_at == 40
    assert [entry["stop"] for entry in checks.done] == [True, False, True, True]
    assert said[0] == "case: check at step 10: x"


def test_a_coarse_thermo_interval_makes_only_the_newest_check_due():
    checks = runner._Checks([10, 20, 30, 40], None, 40)
    assert checks.due(35) is None  # no check given: none is ever due
    checks = runner._Checks([10, 20, 30, 40], lambda rundir, step: None, 40)
    assert checks.due(5) is None
    assert checks.due(25) == 20 and checks.steps == [30, 40]
    assert checks.due(40) == 40 and checks.steps == []


def test_the_cpu_of_a_process_group_is_read_from_proc():
    # two busy processes in one group, as mpirun's ranks: their CPU, which their parent never reaps when the
    # runner ends the run at its errors, is counted from /proc before they are ended
    busy = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.6: pass\ntime.sleep(30)"
    lead = subprocess.Popen([sys.executable, "-c", busy], process_group=0)
    other = subprocess.Popen([sys.executable, "-c", busy], process_group=lead.pid)
    try:
        deadline = time.monotonic() + 60
        while (runner._process_group_cpu_s(lead.pid) or 0.0) < 1.2 and time.monotonic() < deadline:
            time.sleep(0.1)
        cpu = runner._process_group_cpu_s(lead.pid)
        assert 1.2 <= cpu < 3.0  # both processes' 0.6 s (and their start-up), not one
        assert runner._process_group_cpu_s(2**22 + 12345) == 0.0  # no such group
    finally:
        for process in (lead, other):
            process.kill()
            process.wait()
