"""Shared fills: the fill key, the fill deck, branching and its refusals, then one real fill and two branched runs.

The fast tests stand a fake LIGGGHTS in for :func:`dem_cases.runner.stream_run`
(it writes the log and the restart a fill leaves); the ``dem`` tests fill the
smoke drum once in LIGGGHTS (about 6 s) and run two cases at two rotation
rates from it (short phases, about 4 s each).
"""

import io
import json
from pathlib import Path

import pytest

from dem_cases import deck, fills
from dem_cases.cli import main
from dem_cases.deck import render_deck
from dem_cases.errors import RunError
from dem_cases.fills import (
    FILL_MARKER,
    FILL_SOURCE,
    branch_from_fill,
    fill_deck,
    fill_key,
    fill_source,
    group_by_fill,
    read_fill,
    run_fill,
)
from dem_cases.logs import LogParser
from dem_cases.runner import deck_fingerprint, read_run_folder, run_case
from dem_cases.schedule import plan_schedule
from drumflow_base.cli import run_cli
from tests.dem_cases.scenes import scene_with, smoke_scene_data


SHARING = {
    "drum.omega": 0.04,
    "phases.transient": {"seconds": 0.4},
    "phases.average": {"seconds": 1.3},
    "output.contacts": True,
}
"""Fields that leave the fill alone: a case that differs from the smoke scene in one of them shares its fill."""

NOT_SHARING = {
    "seed": 7,
    "grains.restitution": 0.3,
    "drum.radius": 9.0,
    "phases.fill": {"seconds": 1.2},
    "numerics.timestep_fraction": 0.05,
    "friction.particle_particle": 0.3,
    "drum.fill_fraction": 0.45,
}
"""Fields that change the fill: a case that differs in one of them fills its own drum."""


@pytest.mark.parametrize(("field", "value"), list(SHARING.items()), ids=list(SHARING))
def test_cases_that_differ_in_rotation_or_later_phases_share_a_fill(smoke_data, field, value):
    assert fill_key(scene_with(smoke_data, **{field: value})) == fill_key(scene_with(smoke_data))


@pytest.mark.parametrize(("field", "value"), list(NOT_SHARING.items()), ids=list(NOT_SHARING))
def test_cases_that_differ_in_what_fills_the_drum_do_not(smoke_data, field, value):
    assert fill_key(scene_with(smoke_data, **{field: value})) != fill_key(scene_with(smoke_data))


def test_the_dump_interval_counts_only_through_the_fill_steps(smoke_data):
    scene = scene_with(smoke_data)
    for interval in (0.04, 0.1, 0.3):
        other = scene_with(smoke_data, **{"numerics.dump_interval": {"seconds": interval}})
        same_steps = plan_schedule(other).fill == plan_schedule(scene).fill
        assert (fill_key(other) == fill_key(scene)) == same_steps, interval


def test_a_branched_case_averages_a_larger_share_of_its_own_steps(smoke_data):
    """The judge prices more averaging from this share of a run's CPU; a branched run's CPU has no fill in it."""
    schedule = plan_schedule(scene_with(smoke_data))
    fill, transient, average = schedule.fill, schedule.transient, schedule.average
    assert fill > 0 and average > 0
    assert schedule.averaging_share() == pytest.approx(average / (fill + transient + average))
    assert schedule.averaging_share(branched=True) == pytest.approx(average / (transient + average))
    assert schedule.averaging_share(branched=True) > schedule.averaging_share()


def test_a_hooke_contact_keys_its_stiffness_on_the_impact_speed(smoke_data):
    hooke = scene_with(smoke_data, **{"grains.contact_model": "hooke"})
    assert fill_key(hooke) != fill_key(scene_with(smoke_data))
    faster = scene_with(smoke_data, **{"grains.contact_model": "hooke", "drum.omega": 0.04})
    assert (fill_key(faster) == fill_key(hooke)) == (faster.impact_speed_si == hooke.impact_speed_si)


def test_another_liggghts_or_drumflow_does_not_share(smoke_data, monkeypatch):
    scene = scene_with(smoke_data)
    key = fill_key(scene)
    monkeypatch.setattr(deck, "liggghts_version", lambda: "0.0-other")  # fill_key is deck's
    assert fill_key(scene) != key


def test_rendering_writes_the_key_into_scene_json(smoke_data, tmp_path):
    scene = scene_with(smoke_data)
    render_deck(scene, tmp_path)
    assert read_run_folder(tmp_path)["derived"]["fill_key"] == fill_key(scene)


def test_groups_hold_two_or_more_cases_named_after_their_first(smoke_data):
    scenes = {
        "c_omega0.04": scene_with(smoke_data, **{"drum.omega": 0.04}),
        "b_omega0.02": scene_with(smoke_data, **{"drum.omega": 0.02}),
        "a_alone": scene_with(smoke_data, seed=9),
        "d_e0.3_omega0.02": scene_with(smoke_data, **{"grains.restitution": 0.3, "drum.omega": 0.02}),
        "e_e0.3_omega0.03": scene_with(smoke_data, **{"grains.restitution": 0.3}),
    }
    assert group_by_fill(scenes) == {"b_omega0.02": ["b_omega0.02", "c_omega0.04"],
                                     "d_e0.3_omega0.02": ["d_e0.3_omega0.02", "e_e0.3_omega0.03"]}


def test_the_fill_deck_is_the_fresh_deck_through_its_restart(smoke_data, tmp_path):
    render_deck(scene_with(smoke_data, **{"output.contacts": True}), tmp_path)
    fresh = (tmp_path / "in.drum").read_text().splitlines()
    deck = fill_deck(tmp_path).splitlines()
    assert deck[0].startswith("#")
    end = fresh.index(next(line for line in fresh if line.startswith("write_restart ")))
    assert deck[1:] == fresh[: end + 1]
    step = read_run_folder(tmp_path)["derived"]["steps"]["fill"]
    assert deck[-1] == f"write_restart restart/drum.{step}.restart"
    assert not any(line.startswith(("include rotate.lmp", "clear", "read_restart")) for line in deck)


def test_a_deck_without_its_restart_has_no_fill(smoke_data, tmp_path):
    render_deck(scene_with(smoke_data), tmp_path)
    deck = tmp_path / "in.drum"
    deck.write_text("\n".join(line for line in deck.read_text().splitlines() if not line.startswith("write_restart")))
    with pytest.raises(Exception, match="no 'write_restart' line"):
        fill_deck(tmp_path)


# A stand-in for LIGGGHTS: the log and restart a fill leaves.

def _thermo_log(path: Path, rows: list[tuple[int, int]], loop_steps: int | None = None) -> None:
    lines = ["LIGGGHTS (Version fake)", "Step Atoms KinEng bed_x bed_y wall_slip"]
    lines += [f"{step} {atoms} 1e-12 0.0 -0.012 0.0" for step, atoms in rows]
    if loop_steps is not None:
        lines.append(f"Loop time of 1.0 on 1 procs for {loop_steps} steps with {rows[-1][1]} atoms")
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def fake_liggghts(monkeypatch):
    """Replace LIGGGHTS in run_fill; `short` makes the next fill lose `short` grains. Counts the runs."""
    state = {"runs": 0, "short": 0}

    def stream_run(command, rundir, ke_limit, progress, log):
        state["runs"] += 1
        assert command[command.index("-in") + 1] == fills.FILL_DECK
        assert (rundir / fills.FILL_DECK).is_file()
        derived = read_run_folder(rundir)["derived"]
        step, count = derived["steps"]["fill"], derived["particle_count"]
        rows = [(0, 0), (step // 2, count), (step, count - state["short"])]
        _thermo_log(rundir / "log.liggghts", rows, loop_steps=step)
        (rundir / "restart" / f"drum.{step}.restart").write_bytes(b"restart of " + rundir.name.encode())
        parser = LogParser()
        for line in (rundir / "log.liggghts").read_text().splitlines():
            parser.feed(line)
        return 0, parser, None

    monkeypatch.setattr(fills, "stream_run", stream_run)
    monkeypatch.setattr(fills, "liggghts_command", lambda nprocs: ["liggghts"])
    return state


@pytest.fixture
def rendered(smoke_data, tmp_path):
    """Render a smoke variant into tmp_path/NAME and return its folder."""

    def render(name: str, **changes) -> Path:
        folder = tmp_path / name
        render_deck(scene_with(smoke_data, **changes), folder)
        return folder

    return render


@pytest.fixture
def filled(rendered, fake_liggghts):
    folder = rendered("fill", **{"drum.omega": 0.02})
    run_fill(folder, progress_stream=io.StringIO())
    return folder


def test_a_fill_writes_its_marker_once_it_finished(filled, fake_liggghts):
    record = json.loads((filled / FILL_MARKER).read_text())
    derived = read_run_folder(filled)["derived"]
    assert record["fill_key"] == derived["fill_key"]
    assert record["step"] == derived["steps"]["fill"]
    assert record["atoms"] == record["particle_count"] == derived["particle_count"]
    assert (filled / record["restart"]).is_file()
    assert record["deck_sha256"] == deck_fingerprint(filled)
    assert 0.0 < record["fill_fraction_settled"] < 1.0
    assert read_fill(filled) == record
    stream = io.StringIO()
    assert run_fill(filled, progress_stream=stream) == record
    assert fake_liggghts["runs"] == 1 and "already complete" in stream.getvalue()


def test_a_fill_that_lost_grains_is_refused_and_leaves_no_marker(rendered, fake_liggghts):
    folder = rendered("fill")
    fake_liggghts["short"] = 3
    with pytest.raises(RunError, match=r"343 of 346 grains in the drum at step \d+"):
        run_fill(folder, progress_stream=io.StringIO())
    assert not (folder / FILL_MARKER).exists()


def _files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
            and p.name != "run.lock"}


def test_a_case_branches_from_the_fill(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    record = branch_from_fill(filled, case)
    fill = read_fill(filled)
    assert (case / "log.liggghts.1").read_bytes() == (filled / "log.liggghts").read_bytes()
    assert (case / fill["restart"]).read_bytes() == (filled / fill["restart"]).read_bytes()
    assert not (case / "log.liggghts").exists()
    assert fill_source(case) == record == json.loads((case / FILL_SOURCE).read_text())
    assert (case / record["fill_dir"]).resolve() == filled.resolve()
    assert record["step"] == fill["step"] and record["fill_cpu_time_s"] == fill["cpu_time_s"]


def test_a_case_run_again_from_step_0_no_longer_says_it_was_branched(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    branch_from_fill(filled, case)
    (case / "log.liggghts.1").unlink()  # what run_case --fresh does with the earlier logs
    assert fill_source(case) is None


def test_a_case_of_another_fill_key_is_refused_naming_both_folders(filled, rendered):
    case = rendered("case", seed=5)
    before = _files(case)
    with pytest.raises(RunError, match=r"case: cannot branch from .*fill: fill key \w+ is not the fill's \w+"):
        branch_from_fill(filled, case)
    assert _files(case) == before


@pytest.mark.parametrize("damage", ["no marker", "restart changed", "log changed"])
def test_an_unfinished_fill_is_refused(filled, rendered, damage):
    record = read_fill(filled)
    if damage == "no marker":
        (filled / FILL_MARKER).unlink()
    elif damage == "restart changed":
        (filled / record["restart"]).write_bytes(b"half a restart")
    else:
        (filled / "log.liggghts").write_text("another log\n")
    case = rendered("case", **{"drum.omega": 0.04})
    before = _files(case)
    with pytest.raises(RunError, match=r"case: cannot branch from .*fill: its fill is unfinished"):
        branch_from_fill(filled, case)
    assert _files(case) == before


def test_a_case_past_its_fill_is_left_alone(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    step = read_run_folder(case)["derived"]["steps"]["fill"]
    (case / "restart").mkdir()
    (case / "restart" / f"drum.{step + 500}.restart").write_bytes(b"its own restart")
    _thermo_log(case / "log.liggghts", [(0, 0), (step, 346), (step + 500, 346)])
    before = _files(case)
    stream = io.StringIO()
    assert branch_from_fill(filled, case, progress_stream=stream) is None
    assert _files(case) == before and "already past its fill" in stream.getvalue()


def test_a_finished_case_is_left_alone(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    derived = read_run_folder(case)["derived"]
    total = derived["steps"]["total"]
    (case / "diagnostics.json").write_text(json.dumps({
        "steps_done": total, "steps_total": total, "atoms": derived["particle_count"], "atoms_constant": True,
        "deck_sha256": deck_fingerprint(case)}))
    before = _files(case)
    assert branch_from_fill(filled, case) is None
    assert _files(case) == before


def test_a_case_whose_own_fill_was_cut_short_branches(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    _thermo_log(case / "log.liggghts", [(0, 0), (300, 346)])  # killed before its fill ended: no restart
    assert branch_from_fill(filled, case) is not None
    assert (case / "log.liggghts.1").read_bytes() == (filled / "log.liggghts").read_bytes()
    assert not (case / "log.liggghts").exists()


def test_branching_twice_does_nothing_the_second_time(filled, rendered):
    case = rendered("case", **{"drum.omega": 0.04})
    branch_from_fill(filled, case)
    before = _files(case)
    assert branch_from_fill(filled, case) is None
    assert _files(case) == before


def test_cli_refuses_another_key_in_one_line_and_touches_nothing(filled, rendered, capsys):
    case = rendered("case", seed=5)
    before = _files(case)
    assert run_cli(main, ["run", str(case), "--from-fill", str(filled)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and str(filled) in err and str(case) in err
    assert _files(case) == before


def test_cli_refuses_fresh_with_a_fill(filled, rendered, capsys):
    case = rendered("case", **{"drum.omega": 0.04})
    with pytest.raises(SystemExit) as exit_info:
        main(["run", str(case), "--from-fill", str(filled), "--fresh"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fresh" in err and "--from-fill" in err


def test_cli_fill_of_an_unrendered_folder_is_one_line(tmp_path, capsys):
    assert run_cli(main, ["fill", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "render the case first" in err
    assert not (tmp_path / "nowhere").exists()


# The real thing: one fill in LIGGGHTS, two rotation rates from it.

@pytest.fixture(scope="module")
def branched(tmp_path_factory):
    data = smoke_scene_data()
    data["phases"]["transient"] = {"seconds": 0.2}
    data["phases"]["average"] = {"seconds": 0.2}
    root = tmp_path_factory.mktemp("fills")
    cases = {}
    for omega in (0.02, 0.04):
        cases[omega] = root / f"omega{omega}"
        render_deck(scene_with(data, **{"drum.omega": omega}), cases[omega])
    filldir = root / "fill"
    render_deck(scene_with(data, **{"drum.omega": 0.02}), filldir)
    stream = io.StringIO()
    fill = run_fill(filldir, nprocs=1, progress_stream=stream)
    diagnostics = {}
    for omega, case in cases.items():
        branch_from_fill(filldir, case, progress_stream=stream)
        diagnostics[omega] = run_case(case, nprocs=1, progress_stream=stream)
    return {"fill": fill, "filldir": filldir, "cases": cases, "diagnostics": diagnostics, "log": stream.getvalue()}


@pytest.mark.dem
def test_the_fill_settles_every_grain(branched):
    fill = branched["fill"]
    assert fill["atoms"] == fill["particle_count"] == 346
    assert fill["cpu_time_s"] > 0.0
    assert abs(fill["fill_fraction_settled"] - 0.5) < 0.05
    assert "100.0%" in branched["log"], "no progress was shown"


@pytest.mark.dem
@pytest.mark.parametrize("omega", [0.02, 0.04])
def test_branched_cases_resume_from_the_fill_step_and_finish(branched, omega):
    diagnostics = branched["diagnostics"][omega]
    step = branched["fill"]["step"]
    assert diagnostics["atoms"] == 346 and diagnostics["atoms_constant"] is True
    assert diagnostics["resumed_from"] == [step]
    assert diagnostics["steps_done"] == diagnostics["steps_total"]
    assert fill_source(branched["cases"][omega])["fill_key"] == branched["fill"]["fill_key"]


@pytest.mark.dem
def test_both_branches_start_from_the_one_settled_bed_and_then_part(branched):
    """The frame of the fill step is the restart's state in both; the rotation rates then differ."""
    step = branched["fill"]["step"]
    every = read_run_folder(branched["cases"][0.02])["derived"]["dump_every_steps"]

    def frame(omega, at):
        return (branched["cases"][omega] / "dumps" / f"drum.{at:010d}.lammpsdump").read_bytes()

    assert frame(0.02, step) == frame(0.04, step)
    assert frame(0.02, step + 4 * every) != frame(0.04, step + 4 * every)
    theta = {omega: d["theta_deg"] for omega, d in branched["diagnostics"].items()}
    assert theta[0.04] > theta[0.02]
