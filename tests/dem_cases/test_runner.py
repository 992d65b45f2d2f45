"""The runner's bookkeeping, without LIGGGHTS: logs, restarts, progress, time-step checks, when a run is done, one run at a time."""

import fcntl
import io
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from dem_cases import runner
from dem_cases.deck import render_deck
from dem_cases.errors import RenderError, RunError
from dem_cases.logs import LogParser
from dem_cases.runner import (
    Progress,
    broken_dumps,
    check_timestep,
    deck_fingerprint,
    fill_advice,
    merged_rows,
    newest_complete_restart,
    read_run_folder,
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
    with pytest.raises(RenderError, match="not a drumflow scene.json"):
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
    ('{"steps_done": 1, "atoms": 1}', "diagnostics.json is unreadable (no 'steps_total')"),
    ("{not json", "diagnostics.json is unreadable (Expecting property name"),
    ("[]", "diagnostics.json is unreadable (list indices"),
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
    with run_lock(smoke_rundir), run_lock(smoke_rundir):
        pass
    with run_lock(smoke_rundir):
        pass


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
