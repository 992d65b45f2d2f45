"""drumflow.campaign.cases: the case table from a config."""

import pytest

from dem_cases.errors import SceneError
from drumflow.campaign.cases import apply_overrides, expand_campaign
from drumflow.campaign.errors import CampaignError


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
