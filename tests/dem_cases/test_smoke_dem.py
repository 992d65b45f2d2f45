"""Real LIGGGHTS runs of the smoke drum: physics checks, kill and resume, loud failures.

The module renders ``smoke.yaml``, starts a run, tries a second run of the
same folder while it runs, kills the first halfway with SIGKILL, and resumes
it on two MPI processes; the tests then check the
finished run. The failure tests each run LIGGGHTS for a few steps.
"""

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dem_cases import runner
from dem_cases.deck import render_deck
from dem_cases.errors import RunError
from dem_cases.logs import parse_log
from dem_cases.runner import read_run_folder, restart_files, run_case
from dem_cases.spec import builtin_scene, load_scene

pytestmark = pytest.mark.dem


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


def test_resumed_run_finishes_every_step(killed_and_resumed):
    rundir, derived, diagnostics, killed_at, output, _ = killed_and_resumed
    total = derived["steps"]["total"]
    assert diagnostics["steps_done"] == total == diagnostics["steps_total"]
    [resumed] = diagnostics["resumed_from"]
    assert derived["steps"]["fill"] < resumed <= killed_at < total
    assert f"resuming from step {resumed}" in output
    assert diagnostics["nprocs"] == 2
    assert json.loads((rundir / "diagnostics.json").read_text())["steps_done"] == total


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


def test_wall_drives_the_bed_and_fill_is_as_asked(killed_and_resumed):
    _, _, diagnostics, *_ = killed_and_resumed
    assert diagnostics["wall_slip_ratio"] >= 0.8
    assert diagnostics["fill_fraction"] == pytest.approx(diagnostics["fill_fraction_requested"], rel=0.05)
    assert 25.0 < diagnostics["theta_deg"] < 50.0
    assert diagnostics["kinetic_energy_settled"] < 1e-3  # at rest before the drum turns
    assert diagnostics["particle_steps_per_second"] > 0


def test_diagnostics_series_cover_the_run(killed_and_resumed):
    _, derived, diagnostics, *_ = killed_and_resumed
    series = diagnostics["series"]
    lengths = {len(values) for values in series.values()}
    assert len(lengths) == 1
    assert series["time"] == sorted(series["time"]) and series["time"][0] < 0 < series["time"][-1]


def test_old_restarts_are_pruned(killed_and_resumed):
    rundir, *_ = killed_and_resumed
    assert len(restart_files(rundir)) <= runner.KEEP_RESTARTS


def test_a_second_run_while_the_first_runs_is_refused_in_one_line(killed_and_resumed):
    rundir, *_, second = killed_and_resumed
    assert second is not None, "the run was killed before a second one could be tried"
    assert second.returncode == 2
    assert second.stderr.count("\n") == 1 and f"{rundir}: already running (process " in second.stderr
    assert second.stdout == ""


def test_diagnostics_name_their_deck(killed_and_resumed):
    rundir, _, diagnostics, *_ = killed_and_resumed
    assert diagnostics["deck_sha256"] == runner.deck_fingerprint(rundir)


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


@pytest.fixture
def smoke_rundir(tmp_path):
    render_deck(load_scene(builtin_scene("smoke")), tmp_path)
    return tmp_path


def _set_timestep(rundir: Path, factor: float) -> None:
    physics = rundir / "physics.lmp"
    derived = read_run_folder(rundir)["derived"]
    text = "\n".join(
        f"timestep {factor * derived['rayleigh_time_si']!r}" if line.startswith("timestep") else line
        for line in physics.read_text().splitlines()
    )
    physics.write_text(text + "\n")


def test_forced_huge_timestep_fails_loudly(smoke_rundir):
    _set_timestep(smoke_rundir, 10.0)
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR|kinetic energy blew up|lost grains|grains in the drum"):
        run_case(smoke_rundir, force=True, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


def test_in_run_check_stops_a_step_above_the_rayleigh_bound(smoke_rundir, monkeypatch):
    # Skip the runner's own check, so that LIGGGHTS' check/timestep/gran has to catch it.
    monkeypatch.setattr(runner, "check_timestep", lambda *args: None)
    _set_timestep(smoke_rundir, 0.3)
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR.*"):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


def test_deck_error_line_reaches_the_message(smoke_rundir):
    with open(smoke_rundir / "physics.lmp", "a") as handle:
        handle.write("fix broken all no_such_style\n")
    with pytest.raises(RunError, match=r"LIGGGHTS failed: ERROR: .*no_such_style|Invalid fix style"):
        run_case(smoke_rundir, progress_stream=io.StringIO())


def test_kinetic_energy_blowup_stops_the_run(smoke_rundir, monkeypatch):
    monkeypatch.setattr(runner, "BLOWUP_FACTOR", 1e-30)
    with pytest.raises(RunError, match=r"kinetic energy blew up at step \d+"):
        run_case(smoke_rundir, progress_stream=io.StringIO())
    assert not (smoke_rundir / "diagnostics.json").exists()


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


def test_a_full_disk_is_one_line_and_leaves_no_restart_to_resume_from(small_tmpfs):
    # 300 KiB: the smoke run needs some 1.3 MB of dumps, and LIGGGHTS writes on, exiting 0, when they do not fit.
    rundir = small_tmpfs(300 * 1024) / "run"
    render_deck(load_scene(builtin_scene("smoke")), rundir)
    result = subprocess.run([sys.executable, "-m", "dem_cases", "run", str(rundir)],
                            capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 2
    [line] = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert result.stderr.endswith(line + "\n")
    assert "LIGGGHTS could not write its output from step" in line and "a full disk?" in line
    assert not (rundir / "diagnostics.json").exists()
    assert restart_files(rundir) == []  # short restarts are never resumed from
