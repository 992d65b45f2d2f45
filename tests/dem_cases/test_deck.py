"""Rendered decks: golden files, and only the physics a scene asks for.

To accept an intended change to the decks, regenerate the golden files with
``DRUMFLOW_UPDATE_GOLDEN=1 pytest tests/dem_cases/test_deck.py``: it writes
the new golden files and fails, naming each one that changed, so that their
diff is reviewed like code before it is committed. Run again without the
variable to see the decks pass.
"""

import json
import os
import shutil
from pathlib import Path

import pytest

from dem_cases.deck import DUMP_COLUMNS, render_deck
from dem_cases.errors import SceneError
from dem_cases.spec import parse_scene

GOLDEN = Path(__file__).parent.parent / "data" / "dem_cases" / "golden"
DECK_FILES = ("in.drum", "in.resume", "physics.lmp", "rotate.lmp")


def variant(smoke_data: dict, name: str) -> dict:
    """The smoke scene with the end walls or contact model of `name`."""
    if name == "frictionless":
        smoke_data["drum"]["end_walls"] = "frictionless"
        del smoke_data["friction"]["particle_end_wall"]
    elif name == "periodic":
        smoke_data["drum"]["end_walls"] = "periodic"
        del smoke_data["friction"]["particle_end_wall"]
    elif name == "rolling":
        smoke_data["friction"]["rolling"] = 0.05
    elif name == "hooke":
        smoke_data["grains"]["contact_model"] = "hooke"
    return smoke_data


VARIANTS = ["rotating", "frictionless", "periodic", "rolling", "hooke"]


@pytest.fixture(params=VARIANTS)
def rendered(request, smoke_data, tmp_path):
    scene = parse_scene(variant(smoke_data, request.param))
    render_deck(scene, tmp_path / request.param)
    return request.param, tmp_path / request.param


UPDATE_GOLDEN = "DRUMFLOW_UPDATE_GOLDEN"


def compare_with_golden(rundir: Path, golden_dir: Path, update: bool) -> list[str]:
    """How the decks rendered in `rundir` differ from the golden files in `golden_dir`.

    With `update`, a golden file that differs or is missing is written from the
    rendered one, and one that is no longer rendered is removed; the
    differences found are returned all the same, so the caller fails and the
    new golden files are reviewed before they are committed.

    Returns
    -------
    list of str
        One line per file that differs, is missing, or is no longer rendered.
    """
    files = list(DECK_FILES) + sorted(str(p.relative_to(rundir)) for p in rundir.glob("meshes/*.stl"))
    problems = []
    for filename in files:
        golden = golden_dir / filename
        text = (rundir / filename).read_text()
        if not golden.exists():
            problems.append(f"{golden}: no golden file")
        elif golden.read_text() != text:
            problems.append(f"{golden}: differs from the rendered {filename}")
        else:
            continue
        if update:
            golden.parent.mkdir(parents=True, exist_ok=True)
            golden.write_text(text)
    rendered = {Path(f) for f in files}
    for stale in sorted(p for p in golden_dir.rglob("*") if p.is_file()):
        if stale.relative_to(golden_dir) not in rendered:
            problems.append(f"{stale}: golden file no longer rendered")
            if update:
                stale.unlink()
    return problems


def test_decks_match_golden_files(rendered):
    name, rundir = rendered
    update = bool(os.environ.get(UPDATE_GOLDEN))
    problems = compare_with_golden(rundir, GOLDEN / name, update)
    if problems and update:
        pytest.fail(f"rewrote the golden files of {name}; review their diff (git diff {GOLDEN}) and commit it, then"
                    f" run again without {UPDATE_GOLDEN}:\n" + "\n".join(problems))
    assert not problems, (f"the {name} decks differ from their golden files (to accept an intended change:"
                          f" {UPDATE_GOLDEN}=1, then review the diff):\n" + "\n".join(problems))


def test_updating_the_golden_files_writes_them_and_still_reports_the_change(smoke_data, tmp_path):
    """The update path once overwrote the golden file and then compared it with itself, so it always passed."""
    render_deck(parse_scene(smoke_data), tmp_path / "deck")
    golden = tmp_path / "golden"
    shutil.copytree(GOLDEN / "rotating", golden)
    assert compare_with_golden(tmp_path / "deck", golden, update=False) == []
    (golden / "in.drum").write_text("an outdated deck\n")
    (golden / "physics.lmp").unlink()
    (golden / "meshes" / "old.stl").write_text("solid old\n")
    expected = [f"{golden / 'in.drum'}: differs from the rendered in.drum",
                f"{golden / 'physics.lmp'}: no golden file",
                f"{golden / 'meshes' / 'old.stl'}: golden file no longer rendered"]
    assert compare_with_golden(tmp_path / "deck", golden, update=False) == expected
    assert (golden / "in.drum").read_text() == "an outdated deck\n"  # only an update writes
    assert compare_with_golden(tmp_path / "deck", golden, update=True) == expected
    assert compare_with_golden(tmp_path / "deck", golden, update=False) == []


def deck_text(rundir: Path) -> str:
    return "\n".join((rundir / f).read_text() for f in DECK_FILES)


def test_only_requested_physics(rendered):
    name, rundir = rendered
    text = deck_text(rundir)
    meshes = ("rotating", "rolling", "hooke")
    assert ("rolling_friction" in text) == (name == "rolling")
    assert ("coefficientRollingFriction" in text) == (name == "rolling")
    assert ("model hooke" in text) == (name == "hooke")
    assert ("model hertz" in text) == (name != "hooke")
    assert ("characteristicVelocity" in text) == (name == "hooke")
    assert ("end_lo" in text) == (name != "periodic")
    assert ("mesh/surface" in text) == (name in meshes)
    assert ("surface_ang_vel" in text) == (name in meshes)
    assert ("boundary f f p" in text) == (name == "periodic")
    assert (rundir / "meshes").exists() == (name in meshes)


def test_dumps_hold_only_the_columns_postproc_reads(rendered):
    _, rundir = rendered
    dump_lines = [line for line in deck_text(rundir).splitlines() if line.startswith("dump ")]
    assert len(dump_lines) == 1
    assert dump_lines[0].split()[6:] == list(DUMP_COLUMNS)


@pytest.mark.parametrize(("youngs_modulus_pa", "line"), [(5.0e5, "soft_particles yes"), (5.0e6, None),
                                                        (1.0e9, None), (2.0e11, "hard_particles yes")])
def test_grains_outside_liggghts_stiffness_range_get_its_override_and_no_others(smoke_data, tmp_path,
                                                                                 youngs_modulus_pa, line):
    # LIGGGHTS 3.8 stops on E < 5e6 or E > 1e9 Pa in SI units without these (measured).
    smoke_data["grains"]["youngs_modulus_pa"] = youngs_modulus_pa
    render_deck(parse_scene(smoke_data), tmp_path / "deck")
    text = deck_text(tmp_path / "deck")
    for override in ("soft_particles yes", "hard_particles yes"):
        assert (override in text) == (override == line)


def test_scene_json_holds_resolved_scene_and_derived_values(rendered, smoke_data):
    name, rundir = rendered
    data = json.loads((rundir / "scene.json").read_text())
    assert data["scene"]["drum"]["end_walls"] == ("rotating" if name in ("rolling", "hooke") else name)
    assert data["scene"]["grains"].get("contact_model") == ("hooke" if name == "hooke" else None)
    derived = data["derived"]
    for key in ("rayleigh_time_si", "hertz_time_si", "particle_count", "steps", "liggghts_version",
                "timestep_si", "dump_every_steps", "omega_si", "drum_radius_si"):
        assert key in derived
    steps = derived["steps"]
    assert steps["total"] == steps["fill"] + steps["transient"] + steps["average"]
    for phase in ("fill", "transient", "average"):
        assert steps[phase] % derived["dump_every_steps"] == 0
    assert derived["timestep_si"] == pytest.approx(0.06 * derived["rayleigh_time_si"], rel=1e-12)


def test_revolutions_convert_with_the_drum_rate(smoke_data, tmp_path):
    smoke_data["phases"]["average"] = {"revolutions": 1.0}
    scene = parse_scene(smoke_data)
    render_deck(scene, tmp_path)
    derived = json.loads((tmp_path / "scene.json").read_text())["derived"]
    period = 2 * 3.141592653589793 / derived["omega_si"]
    got = derived["steps"]["average"] * derived["timestep_si"]
    assert period <= got < period + derived["dump_every_steps"] * derived["timestep_si"]


def test_seed_changes_only_the_insertion_seeds(smoke_data, tmp_path):
    first = parse_scene(smoke_data)
    smoke_data["seed"] = 2
    second = parse_scene(smoke_data)
    render_deck(first, tmp_path / "a")
    render_deck(second, tmp_path / "b")
    a = (tmp_path / "a" / "in.drum").read_text().splitlines()
    b = (tmp_path / "b" / "in.drum").read_text().splitlines()
    differing = [x for x, y in zip(a, b, strict=True) if x != y]
    assert len(differing) == 3 and all("seed" in line or "sphere" in line or "discrete" in line for line in differing)


def test_fill_phase_too_short_is_refused_before_writing(smoke_data, tmp_path):
    smoke_data["phases"]["fill"] = {"seconds": 0.05}
    scene = parse_scene(smoke_data)
    with pytest.raises(SceneError, match=r"phases.fill lasts .* too short .* allowed: >= "):
        render_deck(scene, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_rendering_again_clears_the_old_run(smoke_data, tmp_path):
    scene = parse_scene(smoke_data)
    render_deck(scene, tmp_path)
    (tmp_path / "dumps").mkdir()
    (tmp_path / "dumps" / "drum.0000000001.lammpsdump").write_text("old")
    (tmp_path / "log.liggghts").write_text("old")
    render_deck(scene, tmp_path)
    assert not (tmp_path / "dumps").exists() and not (tmp_path / "log.liggghts").exists()


def test_staging_copies_once_and_keeps_a_resumable_run(smoke_data, tmp_path):
    from dem_cases.deck import stage_run_folder

    source, target = tmp_path / "render", tmp_path / "run"
    render_deck(parse_scene(smoke_data), source)
    stage_run_folder(source, target)
    assert (target / "scene.json").read_bytes() == (source / "scene.json").read_bytes()
    assert (target / "meshes" / "end_lo.stl").exists()
    (target / "restart").mkdir()
    (target / "restart" / "drum.100.restart").write_bytes(b"state")
    stage_run_folder(source, target)  # same deck: the run state stays
    assert (target / "restart" / "drum.100.restart").exists()
    smoke_data["drum"]["omega"] = 0.02
    render_deck(parse_scene(smoke_data), source)
    stage_run_folder(source, target)  # a new deck: the old run goes
    assert not (target / "restart").exists()
    assert "shear x 1.143" in (target / "rotate.lmp").read_text()


def test_contacts_off_renders_the_same_deck_and_scene_json(smoke_data, tmp_path):
    render_deck(parse_scene(smoke_data), tmp_path / "absent")
    smoke_data["output"] = {"contacts": False}
    render_deck(parse_scene(smoke_data), tmp_path / "off")
    for name in DECK_FILES:
        if name != "scene.json":
            assert (tmp_path / "off" / name).read_text() == (tmp_path / "absent" / name).read_text()
    assert "output" not in json.loads((tmp_path / "absent" / "scene.json").read_text())["scene"]
    assert "contact_dumps" not in json.loads((tmp_path / "off" / "scene.json").read_text())["derived"]


@pytest.mark.parametrize("walls", ["rotating", "frictionless"])
def test_contacts_on_dumps_the_contact_lists_over_the_averaging_phase(smoke_data, tmp_path, walls):
    from dem_cases.deck import CONTACT_DUMPS

    smoke_data = variant(smoke_data, walls)
    smoke_data["output"] = {"contacts": True}
    render_deck(parse_scene(smoke_data), tmp_path)
    derived = json.loads((tmp_path / "scene.json").read_text())["derived"]
    steps = derived["steps"]
    kinds = ["pair", "wall"] if walls == "rotating" else ["pair"]  # wall/gran/local needs mesh walls
    assert sorted(k for k in derived["contact_dumps"] if k in CONTACT_DUMPS) == sorted(kinds)
    assert derived["contact_dumps"]["start_step"] == steps["fill"] + steps["transient"]
    rotate = (tmp_path / "rotate.lmp").read_text().splitlines()
    computes = [i for i, line in enumerate(rotate) if line.startswith("compute ")]
    dumps = [line.split() for line in rotate if line.startswith("dump ") and " local " in line]
    first_run = next(i for i, line in enumerate(rotate) if " then \"run " in line)
    assert len(computes) == len(kinds) and max(computes) < first_run  # computes before any run
    assert f'then "run {derived["contact_dumps"]["start_step"]} upto"' in rotate[first_run]
    for kind, dump in zip(kinds, dumps, strict=True):
        assert dump[4] == str(derived["dump_every_steps"]) and dump[5] == CONTACT_DUMPS[kind].pattern
        assert len(dump[6:]) == len(CONTACT_DUMPS[kind].columns)
    fresh = (tmp_path / "in.drum").read_text()
    assert fresh.index("write_restart") < fresh.index("\nclear\n") < fresh.index("\nread_restart ") < fresh.index(
        "include rotate.lmp")


def test_a_scene_sets_its_own_neighbour_skin(tmp_path):
    from dem_cases.deck import render_deck
    from dem_cases.fills import fill_key
    from dem_cases.spec import SCENES_DIR, load_scene

    scene = load_scene(SCENES_DIR / "default.yaml")
    wider = scene.model_copy(update={"numerics": scene.numerics.model_copy(update={"neighbor_skin": 0.5})})
    render_deck(scene, tmp_path / "default")
    render_deck(wider, tmp_path / "wider")
    d = scene.grains.diameter_m
    for name in ("in.drum", "in.resume"):
        assert f"neighbor {0.25 * d:.6g} bin" in (tmp_path / "default" / name).read_text()
        assert f"neighbor {0.5 * d:.6g} bin" in (tmp_path / "wider" / name).read_text()
    # The skin moves no wall and no fill region, only when the lists are rebuilt.
    strip = lambda text: "\n".join(l for l in text.splitlines() if not l.startswith("neighbor "))  # noqa: E731
    assert strip((tmp_path / "default" / "in.drum").read_text()) == strip((tmp_path / "wider" / "in.drum").read_text())
    # A scene without the field keeps its fill key; one with it is another fill.
    assert fill_key(scene) != fill_key(wider)
    assert scene.numerics.skin == 0.25 and wider.numerics.skin == 0.5
