"""drumflow.campaign.cases: the case table from a config, and the config file checked against its schema."""

import re
import tomllib
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from dem_cases.errors import SceneError
from drumflow.campaign.cases import (
    CONFIG_SCHEMA,
    Case,
    advice_table,
    apply_overrides,
    expand_campaign,
    load_campaign_config,
)
from drumflow.campaign.errors import CampaignError
from tests.fuzzing import FUZZ, damaged_bytes, retyped_fields, retyped_value


def test_a_sweep_gives_one_named_case_per_combination():
    campaign = {"name": "c", "set": {}, "groups": [
        {"scene": "smoke", "label": "h10", "set": {"grains.restitution": 0.5},
         "sweep": {"drum.omega": [0.02, 0.03], "drum.radius": [10.0, 12.0]}},
    ]}
    cases = expand_campaign(campaign)
    assert [c.name for c in cases] == [
        "c_h10_omega0.02_radius10", "c_h10_omega0.02_radius12", "c_h10_omega0.03_radius10", "c_h10_omega0.03_radius12",
    ]
    assert cases[3].scene.drum.omega == 0.03 and cases[3].scene.drum.radius == 12.0
    assert all(c.scene.grains.restitution == 0.5 for c in cases)


def test_cases_that_differ_in_omega_alone_share_a_series():
    campaign = {"name": "c", "groups": [
        {"scene": "smoke", "label": "h10", "sweep": {"drum.omega": [0.02, 0.03], "grains.restitution": [0.3, 0.9]}},
        {"scene": "smoke", "label": "more", "set": {"grains.restitution": 0.3, "seed": 7},
         "sweep": {"drum.omega": [0.04]}},
    ]}
    series = {c.name: c.series for c in expand_campaign(campaign)}
    assert series == {
        "c_h10_omega0.02_restitution0.3": "c_h10_restitution0.3",
        "c_h10_omega0.02_restitution0.9": "c_h10_restitution0.9",
        "c_h10_omega0.03_restitution0.3": "c_h10_restitution0.3",
        "c_h10_omega0.03_restitution0.9": "c_h10_restitution0.9",
        "c_more_omega0.04": "c_h10_restitution0.3",   # the same drum and grains, another seed
    }


def test_campaign_set_applies_to_every_group_and_a_group_overrides_it():
    campaign = {"name": "c", "set": {"grains.restitution": 0.5}, "groups": [
        {"scene": "smoke", "label": "a"},
        {"scene": "smoke", "label": "b", "set": {"grains.restitution": 0.7}},
    ]}
    restitution = {c.name: c.scene.grains.restitution for c in expand_campaign(campaign)}
    assert restitution == {"c_a": 0.5, "c_b": 0.7}


def test_a_campaign_that_asks_for_advice_runs_each_case_at_the_advised_settings(tmp_path):
    columns = ["knob", "value", "cpu_ratio", "n_seeds"] + [
        f"{k}_{q}" for q in ("gamma0", "lam", "theta", "decay") for k in ("rel", "rel_lo", "rel_hi")]
    within = ["0.0", "-0.01", "0.01"] * 4
    (tmp_path / "table.csv").write_text("\n".join([
        ",".join(columns),
        ",".join(["timestep_fraction", "0.12", "0.5", "5", *within]),
        ",".join(["contact_model", "hooke", "0.9", "5", *(["0.2", "0.15", "0.25"] * 4)]),  # beyond: not taken
    ]) + "\n")
    campaign = {"name": "c", "advise": {"tolerance": 0.05, "table": "table.csv"},
                "groups": [{"scene": "smoke", "sweep": {"drum.omega": [0.02, 0.03]}}]}
    cases = expand_campaign(campaign, base_dir=tmp_path)
    assert [c.scene.numerics.timestep_fraction for c in cases] == [0.12, 0.12]
    assert all(c.scene.grains.contact_model is None for c in cases)
    assert cases[0].overrides == {"drum.omega": 0.02, "numerics.timestep_fraction": 0.12}
    # A path under neither the working directory nor the checkout names the working directory's.
    assert advice_table("benchmarks/results/advised/tradeoff_used.csv", tmp_path).is_file()  # the checkout's
    campaign["advise"]["table"] = "missing.csv"
    with pytest.raises(SceneError, match="missing.csv: cannot read the tradeoff table"):
        expand_campaign(campaign, base_dir=tmp_path)


def _branching(**child):
    return {"name": "c", "groups": [
        {"scene": "smoke", "label": "a", "sweep": {"drum.omega": [0.02]}},
        {"scene": "smoke", "label": "b", "branch_from": "c_a_omega0.02", "sweep": {"drum.omega": [0.03, 0.04]}, **child},
    ]}


def test_cases_run_differently_share_their_series_but_other_walls_do_not():
    campaign = {"name": "c", "groups": [
        {"scene": "smoke", "label": "a", "sweep": {"drum.omega": [0.02]}},
        {"scene": "smoke", "label": "b", "branch_from": "c_a_omega0.02",
         "set": {"phases.transient": {"seconds": 0.1}, "output.contacts": True, "numerics.neighbor_skin": 0.5},
         "sweep": {"drum.omega": [0.03]}},
        {"scene": "smoke", "label": "s", "set": {"drum.end_walls": "frictionless", "friction.particle_end_wall": 0.0},
         "sweep": {"drum.omega": [0.02]}},
    ]}
    series = {c.name: c.series for c in expand_campaign(campaign)}
    assert series["c_b_omega0.03"] == series["c_a_omega0.02"] == "c_a"
    assert series["c_s_omega0.02"] == "c_s"


def test_a_branched_group_names_its_parent_in_every_case():
    cases = {c.name: c for c in expand_campaign(_branching(set={"drum.end_walls": "frictionless", "friction.particle_end_wall": 0.0}))}
    assert cases["c_a_omega0.02"].branch_from is None
    assert cases["c_b_omega0.03"].branch_from == cases["c_b_omega0.04"].branch_from == "c_a_omega0.02"


@pytest.mark.parametrize(("child", "message"), [
    ({"branch_from": "c_x"}, r"groups\[1\]\.branch_from: 'c_x' is not a case of this campaign"),
    ({"set": {"drum.radius": 12.0, "phases.fill": {"seconds": 1.2}}},
     r"groups\[1\]\.branch_from: case 'c_b_omega0.03' has drum.radius 12.0 but 'c_a_omega0.02' has 10.0"),
    ({"set": {"drum.fill_fraction": 0.45}}, r"drum.fill_fraction 0.45 but 'c_a_omega0.02' has 0.5"),
])
def test_a_branch_from_no_case_or_another_drum_is_refused_naming_the_group(child, message):
    with pytest.raises(CampaignError, match=message):
        expand_campaign(_branching(**child))


def test_a_chain_of_branches_is_allowed_but_a_loop_is_refused():
    campaign = _branching()
    campaign["groups"].append({"scene": "smoke", "label": "z", "branch_from": "c_b_omega0.03"})
    assert {c.name: c.branch_from for c in expand_campaign(campaign)}["c_z"] == "c_b_omega0.03"
    campaign["groups"][0]["branch_from"] = "c_z"
    with pytest.raises(CampaignError, match=r"come back to .*one must turn its own fill"):
        expand_campaign(campaign)


def test_a_case_branched_from_itself_is_refused():
    campaign = {"name": "c", "groups": [{"scene": "smoke", "label": "a", "branch_from": "c_a"}]}
    with pytest.raises(CampaignError, match="cannot branch from itself|come back to"):
        expand_campaign(campaign)


def test_without_a_sweep_a_group_is_one_case():
    cases = expand_campaign({"name": "c", "groups": [{"scene": "default"}]})
    assert [c.name for c in cases] == ["c_default"]


def test_two_groups_with_the_same_names_are_refused():
    group = {"scene": "smoke", "sweep": {"drum.omega": [0.02]}}
    with pytest.raises(CampaignError, match="c_smoke_omega0.02.*label"):
        expand_campaign({"name": "c", "groups": [group, group]})


def test_a_bad_scene_value_names_the_case_and_the_field():
    with pytest.raises(SceneError, match=r"case c_smoke_omega-1.*drum\.omega=-1"):
        expand_campaign({"name": "c", "groups": [{"scene": "smoke", "sweep": {"drum.omega": [-1]}}]})


def test_overrides_set_nested_fields_and_refuse_to_pass_through_a_value():
    data = {"drum": {"omega": 0.01}, "seed": 1}
    assert apply_overrides(data, {"phases.average": {"seconds": 2.0}})["phases"] == {"average": {"seconds": 2.0}}
    assert data == {"drum": {"omega": 0.01}, "seed": 1}
    with pytest.raises(CampaignError, match="'seed.value' passes through 'seed'"):
        apply_overrides(data, {"seed.value": 3})


# -- load_campaign_config: the config file, its schema and its cases in one call ------------------------------

REPO = Path(__file__).resolve().parents[3]
CONFIGS = sorted((REPO / "config").glob("*.yaml")) + sorted((REPO / "benchmarks").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_every_config_loads_with_its_defaults_and_cases(path):
    checked = load_campaign_config(path, base_dir=REPO)
    raw = yaml.safe_load(path.read_text())
    assert [c.name for c in checked["cases"].values()] == [c.name for c in expand_campaign(raw["campaign"], REPO)]
    assert checked["config"]["dem"]["grains_per_rank"] == raw["dem"].get("grains_per_rank", 3000)  # the schema's default
    assert "grains_per_rank" in checked["config"]["dem"]


def test_the_schema_is_the_workflows_in_a_checkout_and_package_data_when_installed():
    """One schema: the package's file points at config/schemas/config.schema.yaml, which the workflow documents."""
    assert CONFIG_SCHEMA.resolve() == (REPO / "config" / "schemas" / "config.schema.yaml").resolve()
    package_data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert CONFIG_SCHEMA.name in package_data["drumflow.campaign"]


BAD = [
    ({"fit": {"form": "exact", "wall_margin": 1.0}}, "fit.form: 'exact' is not one of ['asymptotic', 'full']"),
    ({"coarse_grain": {"strip_half_width": 3.0, "kernel": "heaviside", "kernel_width": -0.5}},
     "coarse_grain.kernel_width: -0.5 is less than or equal to the minimum of 0"),
    ({"reprot": {}}, "(top level): Additional properties are not allowed ('reprot' was unexpected)"),
    ({"coarse_grain": {"strip_half_width": float("inf"), "kernel": "heaviside", "kernel_width": 0.5}},
     "coarse_grain.strip_half_width: inf is not a finite number"),
    ({"campaign": {"name": "c", "groups": [{"scene": "smoke", "sweep": {"drum.omega": 0.02}}]}},
     "campaign.groups[0].sweep.drum.omega: 0.02 is not of type 'array'"),
    ({"campaign": {"name": "c", "groups": [{"scene": "smoke", "set": {1: 0.02}}]}},
     "campaign.groups[0].set: key 1 is a int; field names are strings"),
    ({"campaign": {"name": "c", "groups": [{"scene": "x" * 300}]}}, "not a usable file name"),
    ({"campaign": {"name": "c", "groups": [{"scene": "smoke", "sweep": {"seed": ["1\r2"]}}]}},
     "campaign.groups[0]: a case would be named 'c_smoke_seed1\\r2', with a character that does not print"),
    ({"campaign": {"name": "c", "groups": [{"scene": "smoke", "sweep": {"drum.omega": [-1]}}]}},
     "case c_smoke_omega-1): drum.omega=-1: input should be greater than 0"),
]


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m[:30] for _, m in BAD])
def test_a_bad_config_is_one_campaign_error_naming_the_field(tmp_path, change, message):
    config = {**yaml.safe_load((REPO / "config" / "smoke.yaml").read_text()), **change}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(CampaignError) as info:
        load_campaign_config(path)
    assert str(info.value).startswith(f"{path}: ") and message in str(info.value), str(info.value)
    assert len(str(info.value).splitlines()) == 1


@pytest.mark.parametrize(("text", "message"), [
    ("campaign: [\n", "bad.yaml:2:1: YAML syntax error: expected the node content, but found '<stream end>'"),
    ("- 1\n", "bad.yaml: a config must be a mapping of blocks (campaign, dem, ...), got list"),
    (b"\xff", "bad.yaml: cannot read the config ('utf-8' codec can't decode byte 0xff"),
])
def test_an_unreadable_config_is_one_campaign_error(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(CampaignError, match=re.escape(message)):
        load_campaign_config(path)


FUZZ_CONFIG_TEXT = (REPO / "config" / "smoke.yaml").read_bytes()
FUZZ_CONFIG_DATA = yaml.safe_load(FUZZ_CONFIG_TEXT)


@FUZZ
@given(data=st.data())
def test_fuzz_a_damaged_config_is_loaded_or_refused_in_one_line(data):
    import tempfile

    part = data.draw(st.sampled_from(("bytes", "fields", "value")))
    if part == "bytes":
        raw = data.draw(damaged_bytes(FUZZ_CONFIG_TEXT))
    elif part == "fields":
        raw = data.draw(retyped_fields(FUZZ_CONFIG_TEXT))
    else:
        raw = yaml.safe_dump(data.draw(retyped_value(FUZZ_CONFIG_DATA)), allow_unicode=True).encode("utf-8", "surrogatepass")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "config.yaml"
        path.write_bytes(raw)
        try:
            checked = load_campaign_config(path, base_dir=folder)
        except CampaignError as exc:
            assert len(str(exc).splitlines()) == 1, repr(str(exc))
            return
    assert checked["cases"] and all(isinstance(c, Case) for c in checked["cases"].values())
