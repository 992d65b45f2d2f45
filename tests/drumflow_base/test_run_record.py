"""drumflow_base.run_record: a run folder's scene.json and diagnostics.json, read typed, or one clear error."""

import doctest
import json

import pytest

import drumflow_base.run_record
from dem_cases.deck import render_deck
from dem_cases.spec import builtin_scene, load_scene
from drumflow_base.errors import DrumflowError
from drumflow_base.run_record import (
    DiagnosticsRecord,
    RunRecordError,
    SceneRecord,
    Steps,
    children_cpu_s,
    read_diagnostics,
    read_scene,
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """The smoke scene rendered (no LIGGGHTS needed): its folder and its scene.json as plain JSON."""
    rundir = tmp_path_factory.mktemp("smoke")
    render_deck(load_scene(builtin_scene("smoke")), rundir)
    return rundir, json.loads((rundir / "scene.json").read_text())


def test_a_rendered_scene_reads_back_field_for_field(rendered):
    rundir, data = rendered
    record = read_scene(rundir, require=tuple(f for f in SceneRecord.__dataclass_fields__
                                              if f not in ("path", "scene", "derived", "stop_check",
                                                           "contact_dumps", "wall_friction")))
    assert record.path == rundir / "scene.json"
    assert read_scene(rundir / "scene.json") == record  # the folder or the file
    assert record.as_dict() == data  # nothing dropped, nothing changed
    derived = data["derived"]
    assert record.grain_diameter_si == derived["grain_diameter_si"] == 0.003
    assert record.steps == Steps(**derived["steps"])
    assert record.steps.total == record.steps.fill + record.steps.transient + record.steps.average
    assert record.average_start == derived["steps"]["fill"] + derived["steps"]["transient"]
    assert record.drum_center_si == (0.0, 0.0, 0.0) and record.gravity_direction == (0.0, -1.0, 0.0)
    assert record.dump_columns == tuple(derived["dump_columns"]) and record.dump_columns[-1] == "radius"
    assert (record.particle_count, record.dump_every_steps, record.fill_key) == (
        derived["particle_count"], derived["dump_every_steps"], derived["fill_key"])
    assert record.pair_friction == data["scene"]["friction"]["particle_particle"]
    assert record.seed == data["scene"]["seed"]
    # The smoke scene averages for a fixed span and dumps no contacts: those blocks are absent.
    assert record.stop_check is None and record.contact_dumps is None


def test_a_diagnostics_file_gives_its_cpu_seconds(tmp_path):
    diagnostics = {"steps_done": 900, "steps_total": 900, "atoms": 351, "atoms_constant": True,
                   "cpu_time_s": 123.25, "wall_time_s": 130.0, "nprocs": 2, "resumed_from": [450],
                   "flow_regime": "rolling", "flow_regime_flags": [], "steady_window": [1.5, 30.0],
                   "series": {"time": [0.0, 1.0]}}
    (tmp_path / "diagnostics.json").write_text(json.dumps(diagnostics))
    record = read_diagnostics(tmp_path, require=("cpu_time_s", "steps_done"))
    assert record == DiagnosticsRecord(path=tmp_path / "diagnostics.json", data=diagnostics, steps_done=900,
                                       steps_total=900, atoms=351, atoms_constant=True, resumed_from=(450,),
                                       cpu_time_s=123.25, wall_time_s=130.0, nprocs=2, flow_regime="rolling",
                                       flow_regime_flags=(), steady_window=(1.5, 30.0),
                                       series={"time": [0.0, 1.0]})
    assert isinstance(record.cpu_time_s, float) and record.cpu_time_s == 123.25


def test_an_unmeasured_run_has_no_cpu_seconds(tmp_path):
    (tmp_path / "diagnostics.json").write_text('{"cpu_time_s": null}')
    assert read_diagnostics(tmp_path).cpu_time_s is None
    with pytest.raises(RunRecordError, match=r"diagnostics.json: cpu_time_s is missing$"):
        read_diagnostics(tmp_path, require=("cpu_time_s",))


def _error(reader, path, **kwargs) -> RunRecordError:
    with pytest.raises(RunRecordError) as info:
        reader(path, **kwargs)
    return info.value


@pytest.mark.parametrize("reader", [read_scene, read_diagnostics])
def test_a_missing_file_is_one_line_naming_it(tmp_path, reader):
    exc = _error(reader, tmp_path)
    name = "scene.json" if reader is read_scene else "diagnostics.json"
    assert exc.path == tmp_path / name and exc.field is None
    assert str(exc).startswith(f"{tmp_path / name}: not found; ") and "\n" not in str(exc)
    assert isinstance(exc, DrumflowError)  # a command line prints it in one line, no traceback


@pytest.mark.parametrize(("text", "reason"), [
    ("{not json", "not JSON (Expecting property name enclosed in double quotes: line 1 column 2 (char 1))"),
    ("", "not JSON (Expecting value: line 1 column 1 (char 0))"),
    ("[1, 2]", "not a drumflow diagnostics.json (a JSON list, not an object)"),
])
def test_a_malformed_file_is_one_line_naming_it(tmp_path, text, reason):
    (tmp_path / "diagnostics.json").write_text(text)
    exc = _error(read_diagnostics, tmp_path)
    assert str(exc) == f"{tmp_path / 'diagnostics.json'}: {reason}"
    assert exc.reason == reason and exc.field is None


def test_bytes_that_are_not_text_are_not_json(tmp_path):
    (tmp_path / "scene.json").write_bytes(b"\xff\xfe{")
    assert _error(read_scene, tmp_path).reason == "not JSON (not UTF-8 text)"


@pytest.mark.parametrize(("content", "require", "field", "reason"), [
    ({"scene": {}}, (), "derived", "no 'derived' block; not the scene.json of a drumflow run"),
    ({"derived": {}}, ("grain_diameter_si",), "derived.grain_diameter_si", "derived.grain_diameter_si is missing"),
    ({"derived": {"grain_diameter_si": None}}, ("grain_diameter_si",), "derived.grain_diameter_si",
     "derived.grain_diameter_si is missing"),
    ({"derived": {"steps": {"fill": 1, "transient": 2, "average": 3}}}, (), "derived.steps.total",
     "derived.steps.total is missing"),
    ({"derived": {"steps": {"fill": 1, "transient": 2, "average": 3, "total": "6"}}}, (), "derived.steps.total",
     "derived.steps.total is '6'; expected a whole number"),
    ({"derived": {"timestep_si": "1e-5"}}, (), "derived.timestep_si", "derived.timestep_si is '1e-5'; expected a number"),
    ({"derived": {"particle_count": 350.5}}, (), "derived.particle_count",
     "derived.particle_count is 350.5; expected a whole number"),
    ({"derived": {"drum_center_si": [0, 0]}}, (), "derived.drum_center_si",
     "derived.drum_center_si is [0, 0]; expected a list of 3 numbers"),
    ({"derived": {}, "scene": {"friction": {"particle_particle": True}}}, (), "scene.friction.particle_particle",
     "scene.friction.particle_particle is True; expected a number"),
    ({"derived": {}, "scene": {}}, ("pair_friction",), "scene.friction.particle_particle",
     "scene.friction.particle_particle is missing"),
])
def test_a_bad_or_missing_scene_field_is_named(tmp_path, content, require, field, reason):
    (tmp_path / "scene.json").write_text(json.dumps(content))
    exc = _error(read_scene, tmp_path, require=require)
    assert (exc.field, exc.reason) == (field, reason)
    assert str(exc) == f"{tmp_path / 'scene.json'}: {reason}"


@pytest.mark.parametrize(("content", "require", "reason"), [
    ({"steps_done": 10}, ("steps_total",), "steps_total is missing"),
    ({"atoms_constant": 1}, (), "atoms_constant is 1; expected true or false"),
    ({"cpu_time_s": [1.0]}, (), "cpu_time_s is [1.0]; expected a number"),
    ({"resumed_from": [450, "900"]}, (), "resumed_from is [450, '900']; expected a list of whole numbers"),
    # A long value is cut to 60 characters in the message.
    ({"series": list(range(100))}, (), "series is [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16...;"
                                       " expected an object"),
])
def test_a_bad_or_missing_diagnostics_field_is_named(tmp_path, content, require, reason):
    (tmp_path / "diagnostics.json").write_text(json.dumps(content))
    exc = _error(read_diagnostics, tmp_path, require=require)
    assert str(exc) == f"{tmp_path / 'diagnostics.json'}: {reason}"


def test_asking_for_a_field_no_record_has_is_a_bug_not_a_bad_file(tmp_path):
    (tmp_path / "diagnostics.json").write_text("{}")
    with pytest.raises(ValueError, match="require='cpu_s': not a field of DiagnosticsRecord"):
        read_diagnostics(tmp_path, require=("cpu_s",))


def test_records_are_frozen(tmp_path):
    (tmp_path / "diagnostics.json").write_text('{"cpu_time_s": 1.0}')
    record = read_diagnostics(tmp_path)
    with pytest.raises(AttributeError):
        record.cpu_time_s = 2.0


def test_children_cpu_seconds_grow_by_a_child_that_burns_cpu():
    import subprocess
    import sys

    before = children_cpu_s()
    subprocess.run([sys.executable, "-c", "import time\nend = time.process_time() + 0.3\n"
                    "while time.process_time() < end: pass"], check=True)
    assert 0.3 <= children_cpu_s() - before < 30.0


def test_docstring_examples():
    result = doctest.testmod(drumflow_base.run_record, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0
