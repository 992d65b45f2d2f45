"""Branched transients: a case started from the flowing bed of a finished case, in LIGGGHTS.

The smoke drum (346 grains) turns at Omega = 0.02 from its fill (short
phases, a few seconds); a case at 0.04 then starts from its newest restart,
and one with another drum is refused. The branch deck itself is checked on
its text.
"""

import io
from pathlib import Path

import numpy as np
import pytest

from dem_cases.branches import BRANCH_DECK, branch_deck, branch_from_case, branch_source
from dem_cases.deck import render_deck
from dem_cases.errors import RunError
from dem_cases.runner import read_run_folder, restart_files, run_case
from tests.dem_cases.scenes import scene_with, smoke_scene_data


def _smoke(**changes):
    """The smoke scene with 0.2 s of transient and of averaging, and dotted fields changed."""
    data = smoke_scene_data()
    data["phases"]["transient"] = {"seconds": 0.2}
    data["phases"]["average"] = {"seconds": 0.2}
    return scene_with(data, **changes)


def test_the_branch_deck_is_the_resume_deck_up_to_the_rotation_then_a_restart_at_the_fill_step(tmp_path):
    render_deck(_smoke(), tmp_path / "case")
    deck = branch_deck(tmp_path / "case", "/elsewhere/drum.9000.restart", 1234).splitlines()
    resume = (tmp_path / "case" / "in.resume").read_text().splitlines()
    assert "read_restart /elsewhere/drum.9000.restart" in deck
    assert "include physics.lmp" in deck and "include rotate.lmp" not in deck
    assert deck[-3:] == ["reset_timestep 1234", "run 0", "write_restart restart/drum.1234.restart"]
    assert [line for line in resume if line.startswith(("atom_style", "neighbor", "units"))] == \
        [line for line in deck if line.startswith(("atom_style", "neighbor", "units"))]


def test_a_folder_without_a_resume_deck_is_refused_by_name(tmp_path):
    with pytest.raises(RunError, match="in.resume"):
        branch_deck(tmp_path, "x.restart", 10)


@pytest.fixture(scope="module")
def branched(tmp_path_factory):
    root = tmp_path_factory.mktemp("branches")
    parent, child = root / "omega0.02", root / "omega0.04"
    render_deck(_smoke(**{"drum.omega": 0.02}), parent)
    render_deck(_smoke(**{"drum.omega": 0.04, "phases.transient": {"seconds": 0.1}}), child)
    stream = io.StringIO()
    parent_diagnostics = run_case(parent, nprocs=1, progress_stream=stream)
    record = branch_from_case(parent, child, progress_stream=stream)
    again = branch_from_case(parent, child, progress_stream=stream)
    diagnostics = run_case(child, nprocs=1, progress_stream=stream)
    return {"root": root, "parent": parent, "child": child, "record": record, "again": again,
            "parent_diagnostics": parent_diagnostics, "diagnostics": diagnostics, "log": stream.getvalue()}


def _frame(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS")) + 1
    return np.array([[float(v) for v in line.split()] for line in lines[start:]])


@pytest.mark.dem
def test_the_child_starts_at_its_fill_step_from_the_parents_newest_restart(branched):
    record, child = branched["record"], branched["child"]
    fill_step = read_run_folder(child)["derived"]["steps"]["fill"]
    parent_restarts = [step for step, _ in restart_files(branched["parent"])]
    assert record["step"] == fill_step
    assert record["parent_step"] == parent_restarts[-1] > read_run_folder(branched["parent"])["derived"]["steps"]["fill"]
    assert record["parent_case"] == "omega0.02" and record["parent_omega"] == 0.02
    assert (child / BRANCH_DECK).is_file()
    assert branch_source(child) == record
    assert branched["again"] is None, "a second branch call must leave the started case alone"
    diagnostics = branched["diagnostics"]
    assert diagnostics["resumed_from"] == [fill_step]
    assert diagnostics["steps_done"] == diagnostics["steps_total"]
    assert diagnostics["atoms"] == 346 and diagnostics["atoms_constant"] is True
    assert "settled to fill" not in branched["log"], "a branched run's bed is its parent's, not a fill to advise on"


@pytest.mark.dem
def test_the_childs_first_frame_is_the_parents_bed_at_the_restart(branched):
    """Positions and velocities carry over exactly; the faster drum then drives the bed apart from the parent's."""
    every = read_run_folder(branched["child"])["derived"]["dump_every_steps"]
    step, parent_step = branched["record"]["step"], branched["record"]["parent_step"]
    first = _frame(branched["child"] / "dumps" / f"drum.{step:010d}.lammpsdump")
    there = _frame(branched["parent"] / "dumps" / f"drum.{parent_step:010d}.lammpsdump")
    np.testing.assert_array_equal(first, there)
    speed = np.hypot(there[:, 5], there[:, 6]).mean()
    assert speed > 0.01, "the parent's bed was not flowing where the child started"
    later = _frame(branched["child"] / "dumps" / f"drum.{step + 2 * every:010d}.lammpsdump")
    assert not np.array_equal(later, first)


@pytest.mark.dem
def test_an_unfinished_parent_is_refused(branched, tmp_path):
    unfinished = tmp_path / "unfinished"
    render_deck(_smoke(**{"drum.omega": 0.02}), unfinished)
    with pytest.raises(RunError, match="unfinished"):
        branch_from_case(unfinished, branched["child"])


@pytest.mark.dem
def test_a_child_with_another_drum_is_refused_naming_the_field(branched, tmp_path):
    other = tmp_path / "bigger"
    render_deck(_smoke(**{"drum.radius": 12.0, "phases.fill": {"seconds": 1.2}}), other)
    with pytest.raises(RunError, match="particle_count|drum_radius") as info:
        branch_from_case(branched["parent"], other)
    assert str(other) in str(info.value) and str(branched["parent"]) in str(info.value)
    assert not restart_files(other)


@pytest.mark.dem
def test_the_cli_runs_a_case_from_another_cases_bed(branched, tmp_path, capsys):
    from dem_cases.cli import main

    child = tmp_path / "omega0.03"
    render_deck(_smoke(**{"drum.omega": 0.03, "phases.transient": {"seconds": 0.1}}), child)
    assert main(["run", str(child), "--from-case", str(branched["parent"])]) == 0
    assert branch_source(child)["parent_case"] == "omega0.02"
    assert "branched from omega0.02" in capsys.readouterr().err
    assert read_run_folder(child) and (child / "diagnostics.json").is_file()


def test_the_cli_refuses_from_case_with_fresh_in_one_line(tmp_path, capsys):
    from dem_cases.cli import main

    with pytest.raises(SystemExit) as info:
        main(["run", str(tmp_path), "--from-case", str(tmp_path), "--fresh"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--from-case" in err and "--fresh" in err
