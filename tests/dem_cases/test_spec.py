"""Scene validation: every bad input gives one line naming the field, exit 2, nothing written."""

import json
import math
import subprocess
import sys

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from dem_cases import physics
from dem_cases.errors import SceneError
from dem_cases.spec import builtin_scene, load_scene, parse_scene
from drumflow_base.errors import DrumflowError
from tests.fuzzing import EXAMPLES, FUZZ, assert_refused, damaged_bytes, retyped_fields, retyped_value, run_in_process


FUZZ_SCENE_TEXT = builtin_scene("smoke").read_bytes()
FUZZ_SCENE_DATA = yaml.safe_load(FUZZ_SCENE_TEXT.decode().replace("5.0e6", "5.0e+6"))
"""The smoke scene as a file and as data: the valid inputs that the fuzz tests damage."""


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "dem_cases", *map(str, args)],
                          capture_output=True, text=True, check=False)


@pytest.mark.parametrize("name", ["smoke", "default"])
def test_bundled_scenes_validate(name):
    scene = load_scene(builtin_scene(name))
    assert scene.drum.end_walls == "rotating"
    assert 0 < scene.drum.fill_fraction < 1


def test_scientific_notation_without_sign_is_a_number(write_scene, smoke_data):
    text = builtin_scene("smoke").read_text()
    assert "5.0e6" in text  # the form PyYAML 1.1 would read as a string
    assert load_scene(write_scene(text)).grains.youngs_modulus_pa == 5.0e6


def _set(data, dotted, value):
    *parents, last = dotted.split(".")
    node = data
    for key in parents:
        node = node[key]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value


_DELETE = object()

BAD_VALUES = [
    # (field, value, words the message must contain)
    ("drum.radius", 0.0, ["drum.radius=0.0", "greater than 0"]),
    ("drum.radius", -3.0, ["drum.radius=-3.0", "greater than 0"]),
    ("drum.fill_fraction", 1.0, ["drum.fill_fraction=1.0", "less than 1"]),
    ("drum.fill_fraction", 0.0, ["drum.fill_fraction=0.0", "greater than 0"]),
    ("drum.omega", "fast", ["drum.omega='fast'", "valid number"]),
    ("drum.end_walls", "glued", ["drum.end_walls='glued'", "rotating", "periodic"]),
    ("friction.particle_particle", -0.1, ["friction.particle_particle=-0.1", "greater than or equal to 0"]),
    ("friction.particle_drum", True, ["friction.particle_drum=True", "valid number"]),
    ("numerics.timestep_fraction", 0.5, ["numerics.timestep_fraction=0.5", "less than or equal to 0.2"]),
    ("numerics.dump_interval", {"seconds": 0.1, "revolutions": 1}, ["numerics.dump_interval", "exactly one"]),
    ("phases.fill", {"minutes": 2}, ["phases.fill.minutes", "unknown key", "seconds, revolutions"]),
    ("phases.average", {"until_error": {"gamma0": 0.03}}, ["phases.average", "needs 'max'"]),
    ("phases.average", {"until_error": {"gama0": 0.03}, "max": {"seconds": 2.0}},
     ["phases.average.until_error", "unknown key 'gama0'", "'gamma0'", "'decay_length'"]),
    ("phases.average", {"until_error": {"gamma0": 1.5}, "max": {"seconds": 2.0}},
     ["phases.average.until_error.gamma0=1.5", "less than 1"]),
    ("phases.average", {"until_error": {}, "max": {"seconds": 2.0}}, ["phases.average", "names no quantity"]),
    ("phases.average", {"seconds": 2.0, "until_error": {"gamma0": 0.1}, "max": {"seconds": 2.0}},
     ["phases.average", "drop 'seconds'"]),
    ("phases.average", {"seconds": 2.0, "max": {"seconds": 4.0}}, ["phases.average", "go with 'until_error'"]),
    ("phases.average", {"until_error": {"gamma0": 0.1}, "max": {"minutes": 2}},
     ["phases.average.max.minutes", "unknown key"]),
    ("seed", 1.5, ["seed=1.5", "valid integer"]),
    ("drum.radiuss", 3.0, ["drum.radiuss", "unknown key", "radius"]),
    ("drum.radius", _DELETE, ["drum.radius", "missing"]),
    ("friction.particle_end_wall", _DELETE, ["friction.particle_end_wall", "required"]),
]


@pytest.mark.parametrize(("field", "value", "words"), BAD_VALUES, ids=[b[0] + "-" + repr(b[1])[:12] for b in BAD_VALUES])
def test_bad_field_names_field_value_and_allowed(smoke_data, field, value, words):
    _set(smoke_data, field, value)
    with pytest.raises(SceneError) as info:
        parse_scene(smoke_data, source="s.yaml")
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_time_step_above_hertz_bound_is_refused(smoke_data):
    # t_H / t_R grows as E^(1/10): soft grains make the Hertz bound the tighter one.
    smoke_data["grains"]["youngs_modulus_pa"] = 1.0e5
    smoke_data["numerics"]["timestep_fraction"] = 0.2
    with pytest.raises(SceneError, match=r"numerics.timestep_fraction=0.2 .*Hertz.*allowed: <="):
        parse_scene(smoke_data)


@pytest.mark.parametrize(("group", "field", "value"), [
    ("grains", "youngs_modulus_pa", math.inf),   # made the Hertz time 0 and the bound divide by it
    ("drum", "omega", math.nan),
    ("friction", "particle_particle", math.inf),
])
def test_a_value_that_is_not_finite_is_refused(smoke_data, group, field, value):
    smoke_data[group][field] = value
    with pytest.raises(SceneError, match=rf"{group}\.{field}=(inf|nan): input should be a finite number"):
        parse_scene(smoke_data)


def test_hooke_is_asked_for_and_left_out_of_scene_json_when_not(smoke_data):
    assert "contact_model" not in parse_scene(smoke_data).to_dict()["grains"]
    smoke_data["grains"]["contact_model"] = "hooke"
    assert parse_scene(smoke_data).to_dict()["grains"]["contact_model"] == "hooke"
    smoke_data["grains"]["contact_model"] = "hooker"
    with pytest.raises(SceneError, match="grains.contact_model='hooker'"):
        parse_scene(smoke_data)


def test_periodic_end_walls_take_no_end_wall_friction(smoke_data):
    smoke_data["drum"]["end_walls"] = "periodic"
    with pytest.raises(SceneError, match="friction.particle_end_wall=0.3 has no wall"):
        parse_scene(smoke_data)
    del smoke_data["friction"]["particle_end_wall"]
    assert parse_scene(smoke_data).friction.particle_end_wall is None


def test_not_a_mapping():
    with pytest.raises(SceneError, match="must be a mapping"):
        parse_scene([1, 2, 3], source="list.yaml")


RAW_BAD = [
    ("drum: {radius: [1, 2\n", ["YAML syntax error", ":"]),
    ("drum:\n  radius: 1\n  radius: 2\n", ["duplicate key 'radius'"]),
    ("", ["must be a mapping"]),
]


@pytest.mark.parametrize(("text", "words"), RAW_BAD, ids=["syntax", "duplicate", "empty"])
def test_unreadable_files(write_scene, text, words):
    path = write_scene(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for word in words:
        assert word in message


def test_missing_file(tmp_path):
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path / "nope.yaml")


@pytest.mark.parametrize(("raw", "words"), [
    (b"\x80drum: {}\n", ["not a text file in UTF-8 (byte 0: invalid start byte)"]),
    (b"drum:\x00 {}\n", ["YAML syntax error: unacceptable character #x0000"]),
    (FUZZ_SCENE_TEXT + b'"\\r": 1\n', ["'\\r': unknown key"]),
], ids=["not-utf8", "nul", "carriage-return-key"])
def test_what_fuzzing_found_is_one_line(tmp_path, raw, words):
    """Found by fuzzing: a UnicodeDecodeError, a YAML error over two lines, a raw line break in a field name."""
    path = tmp_path / "scene.yaml"
    path.write_bytes(raw)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert len(str(info.value).splitlines()) == 1, repr(str(info.value))
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize(
    ("field", "value"),
    [("drum.radius", -1.0), ("numerics.timestep_fraction", 0.9), ("drum.thickness", "wide")],
)
def test_cli_render_bad_scene_exits_2_and_writes_nothing(smoke_data, write_scene, tmp_path, field, value):
    _set(smoke_data, field, value)
    out = tmp_path / "run"
    result = run_cli("render", write_scene(smoke_data), "-o", out)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()


def test_cli_yaml_syntax_error_exits_2(write_scene, tmp_path):
    result = run_cli("render", write_scene("drum: [\n"), "-o", tmp_path / "run")
    assert result.returncode == 2
    assert "YAML syntax error" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("args", [["run"], ["render", "x.yaml"], ["run", "somewhere", "--np", "0"], ["frobnicate"]])
def test_cli_bad_flags_exit_2_with_one_line(args):
    result = run_cli(*args)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "see --help" in result.stderr


def test_cli_check_prints_summary():
    result = run_cli("check", builtin_scene("smoke"))
    assert result.returncode == 0
    assert "valid scene" in result.stdout and "particle_count" not in result.stdout
    result = run_cli("check", builtin_scene("smoke"), "--json")
    assert result.returncode == 0
    assert json.loads(result.stdout)["particle_count"] == 346


def test_a_scene_derives_its_contact_times_from_its_grains():
    scene = load_scene(builtin_scene("smoke"))
    times = scene.contact_times
    assert_allclose(times.timestep_si, 0.06 * 3.24265e-4, rtol=1e-5)
    assert times.timestep_si < physics.HERTZ_BOUND * times.hertz_time_si
    # H = 10 d of 3 mm: a fall of 2H = 0.06 m from rest
    assert_allclose(scene.impact_speed_si, math.sqrt(2 * 9.81 * 0.06), rtol=1e-12)


def test_a_scene_counts_its_grains_with_its_packing():
    scene = load_scene(builtin_scene("default"))
    expected = 0.517 * 2.33 * (0.5 * math.pi * 400 - 0.215 * math.pi * 20) * 6 / math.pi
    assert scene.packing_fraction == physics.PACKING_BETWEEN_WALLS
    assert scene.particle_count == round(expected)


# -- fuzzing: a damaged scene file is read or refused with a SceneError, never anything else -----------------



def _damaged_scene(data) -> bytes:
    """The smoke scene with its bytes damaged, a field re-typed in the text, or a value re-typed in the data."""
    part = data.draw(st.sampled_from(("bytes", "fields", "value")))
    if part == "bytes":
        return data.draw(damaged_bytes(FUZZ_SCENE_TEXT))
    if part == "fields":
        return data.draw(retyped_fields(FUZZ_SCENE_TEXT))
    return yaml.safe_dump(data.draw(retyped_value(FUZZ_SCENE_DATA)), allow_unicode=True).encode("utf-8", "surrogatepass")


@FUZZ
@given(data=st.data())
def test_fuzz_a_damaged_scene_is_loaded_and_planned_or_refused(data):
    import tempfile
    from pathlib import Path

    from dem_cases.schedule import plan_schedule

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scene.yaml"
        path.write_bytes(_damaged_scene(data))
        try:
            scene = load_scene(path)
            schedule = plan_schedule(scene)
        except SceneError as exc:
            assert len(str(exc).splitlines()) == 1, repr(str(exc))
            return
        except DrumflowError as exc:  # plan_schedule's own refusals
            assert len(str(exc).splitlines()) == 1, repr(str(exc))
            return
    assert schedule.total > 0 and scene.particle_count > 0


@settings(FUZZ, max_examples=max(1, EXAMPLES // 2))
@given(data=st.data())
def test_fuzz_python_dash_m_dem_cases_render_renders_or_refuses_in_one_line(data):
    import tempfile
    from pathlib import Path

    from dem_cases.cli import main
    from drumflow_base.cli import run_cli as run_in_cli

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scene.yaml"
        path.write_bytes(_damaged_scene(data))
        out = Path(folder) / "run"
        status, stdout, stderr = run_in_process(lambda argv: run_in_cli(main, argv), ["render", str(path), "-o", str(out)])
        if status == 0:
            assert (out / "scene.json").is_file() and (out / "in.drum").is_file()
        else:
            assert_refused(status, stdout, stderr, outputs=(out,))


def test_an_error_target_averages_for_at_most_its_max_and_checks_on_dump_steps(smoke_data):
    from dem_cases.schedule import plan_schedule

    fixed = plan_schedule(parse_scene(smoke_data))
    smoke_data["phases"]["average"] = {"until_error": {"gamma0": 0.05, "theta": 0.02}, "max": {"seconds": 2.0},
                                       "check_every": {"seconds": 0.3}}
    scene = parse_scene(smoke_data)
    schedule = plan_schedule(scene)
    assert scene.phases.average.stops_early and not load_scene(builtin_scene("smoke")).phases.average.stops_early
    assert_allclose(schedule.average * schedule.timestep_si, 2.0, rtol=0.01)
    assert schedule.fill == fixed.fill and schedule.transient == fixed.transient
    steps = schedule.check_steps()
    assert steps[-1] == schedule.total
    assert all(step % schedule.dump_every == 0 for step in steps)
    assert all(b - a == schedule.check_every for a, b in zip(steps[:-2], steps[1:-1], strict=True))
    assert_allclose(schedule.check_every * schedule.timestep_si, 0.3, rtol=0.1)
    assert steps[0] == schedule.fill + schedule.transient + schedule.check_every
    del smoke_data["phases"]["average"]["check_every"]  # default: a tenth of max
    assert len(plan_schedule(parse_scene(smoke_data)).check_steps()) in (10, 11)


def test_a_fixed_average_keeps_its_scene_json_without_the_target_keys(smoke_data):
    from dem_cases.schedule import plan_schedule

    scene = parse_scene(smoke_data)
    assert set(scene.to_dict()["phases"]["average"]) == {"seconds", "revolutions"}
    assert "check_every" not in plan_schedule(scene).to_dict()
    assert plan_schedule(scene).check_steps() == []
