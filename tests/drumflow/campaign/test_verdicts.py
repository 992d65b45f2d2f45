"""drumflow.campaign.verdicts: synthetic campaigns with a known truth give the verdicts they must.

Each campaign is written by drumflow.campaign.synthetic and judged by the
same code as python -m drumflow judge. A model-true campaign precise enough
to decide must hold every claim it tests; a campaign that breaks one claim
must fail that claim; an under-powered one must stay inconclusive.
"""

import pytest

from drumflow.campaign.errors import CampaignError
from drumflow.campaign.judge import judge_campaign, read_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS, VERDICT_COLUMNS, Settings

PRECISE = {"relative_error": 0.005, "theta_err_deg": 0.05, "floor": 5e-5}
RATES = [{"omega": w, "H": 20.0} for w in (0.01, 0.015, 0.02, 0.03, 0.035)]  # Froude <= 0.03: flat surface
SIZES = [{"omega": 0.02, "H": h} for h in (15.0, 30.0)]
RESTITUTIONS = [{"omega": 0.02, "H": 20.0, "restitution": e} for e in (0.3, 0.9)]


def _judge(tmp_path_factory, cases, truth, seed=1):
    folder = tmp_path_factory.mktemp("campaign")
    path = write_synthetic_campaign(folder, cases, truth, seed=seed)
    result = judge_campaign(read_case_table(path))
    return {v["claim_id"]: v for v in result["verdicts"]}, result


@pytest.fixture(scope="module")
def model_true(tmp_path_factory):
    return _judge(tmp_path_factory, RATES + SIZES + RESTITUTIONS, Truth(**PRECISE), seed=2)


def test_every_claim_of_the_table_is_judged_with_every_column(model_true):
    verdicts, result = model_true
    assert list(verdicts) == list(CLAIMS) == result["claims"]
    assert set(CLAIMS) >= {"creep_exponential", "creep_length", "layer_linear", "gamma0_vs_R", "gamma0_vs_theta",
                           "gamma0_vs_restitution", "theta_linear_in_omega", "R_scaling", "nu_two_plateaus",
                           "temperature_constant", "surface_shear", "creep_needs_nonlocal"}
    for row in verdicts.values():
        assert set(VERDICT_COLUMNS) <= set(row)
        assert row["verdict"] in ("holds", "fails", "inconclusive", "not tested")


def test_a_precise_model_true_campaign_holds_every_claim(model_true):
    """Every claim holds, but the rivals' comparison, which needs the contact stress the synthetic profiles lack."""
    verdicts, _ = model_true
    expected = {**dict.fromkeys(CLAIMS, "holds"), "creep_needs_nonlocal": "not tested"}
    assert {k: v["verdict"] for k, v in verdicts.items()} == expected
    assert "turn on output.contacts" in verdicts["creep_needs_nonlocal"]["evidence"]


def test_the_committed_stress_profiles_say_the_creep_needs_a_nonlocal_model(tmp_path):
    """benchmarks/results/rivals: local mu(I) stops where the DEM creeps on (issue: rivals)."""
    import shutil
    from pathlib import Path

    rivals = Path(__file__).resolve().parents[3] / "benchmarks" / "results" / "rivals"
    shutil.copy(rivals / "campaign.csv", tmp_path / "campaign.csv")
    shutil.copytree(rivals / "profiles", tmp_path / "profiles")
    row = {v["claim_id"]: v for v in judge_campaign(read_case_table(tmp_path / "campaign.csv"))["verdicts"]}
    assert row["creep_needs_nonlocal"]["verdict"] == "holds"
    assert row["creep_needs_nonlocal"]["measured"] > Settings().creep_nonlocal_delta_chi2


def test_a_model_true_campaign_in_the_full_form_prefers_the_full_form(tmp_path_factory):
    verdicts, result = _judge(tmp_path_factory, RATES, Truth(form="full", lam=1.2, **PRECISE), seed=3)
    assert verdicts["surface_shear"]["verdict"] == "fails"
    assert verdicts["surface_shear"]["measured"] < -Settings().surface_shear_delta_aic
    assert {c["form_used"] for c in result["cases"]} == {"full"}
    assert verdicts["creep_exponential"]["verdict"] == "holds"


def test_gamma0_rising_30_percent_with_omega_fails_its_independence(tmp_path_factory):
    verdicts, _ = _judge(tmp_path_factory, RATES, Truth(gamma0_rise=0.3, **PRECISE), seed=4)
    assert verdicts["gamma0_vs_R"]["verdict"] == "fails"
    assert verdicts["gamma0_vs_theta"]["verdict"] == "fails"
    assert verdicts["gamma0_vs_R"]["measured"] == pytest.approx(0.3, abs=0.1)


def test_theta_curved_in_omega_fails_eq14(tmp_path_factory):
    rates = [{"omega": w, "H": 20.0} for w in (0.005, 0.01, 0.015, 0.02, 0.03, 0.035)]
    verdicts, _ = _judge(tmp_path_factory, rates, Truth(theta_alpha=0.5, **PRECISE), seed=5)
    assert verdicts["theta_linear_in_omega"]["verdict"] == "fails"
    assert verdicts["theta_linear_in_omega"]["measured"] == pytest.approx(0.5, abs=0.2)


def test_R_as_omega_to_the_quarter_fails_eq17(tmp_path_factory):
    rates = [{"omega": 0.005, "H": 20.0}, *RATES]  # a factor 7 in Omega, for the exponent's leverage
    verdicts, _ = _judge(tmp_path_factory, rates, Truth(R_omega_exponent=0.25, **PRECISE), seed=6)
    row = verdicts["R_scaling"]
    assert row["verdict"] == "fails"
    assert row["details"]["parts"]["exponent of Omega"]["verdict"] == "fails"
    assert "not tested: exponent of H" in row["evidence"]


def test_a_temperature_falling_through_the_layer_fails_its_constancy(tmp_path_factory):
    verdicts, _ = _judge(tmp_path_factory, RATES[:3], Truth(temperature_log_span=2.0, **PRECISE), seed=7)
    assert verdicts["temperature_constant"]["verdict"] == "fails"


def test_a_case_whose_surface_is_not_flat_is_left_out_with_its_froude_number(tmp_path_factory):
    verdicts, result = _judge(tmp_path_factory, RATES[:3] + [{"omega": 0.05, "H": 20.0}], Truth(**PRECISE), seed=12)
    steep = result["cases"][-1]["preconditions"]["rolling"]
    assert not steep["ok"] and steep["froude"] == pytest.approx(0.05)
    assert "Froude number Omega^2 H = 0.05: cascading" in verdicts["layer_linear"]["evidence"]


def test_two_noisy_cases_decide_nothing_and_say_what_would(tmp_path_factory):
    noisy = Truth(relative_error=0.15, theta_err_deg=2.0, floor=2e-3)
    verdicts, _ = _judge(tmp_path_factory, [{"omega": 0.02, "H": 20.0}, {"omega": 0.03, "H": 20.0}], noisy, seed=8)
    assert not any(v["verdict"] == "holds" for v in verdicts.values())
    for claim in ("theta_linear_in_omega", "gamma0_vs_restitution"):
        assert verdicts[claim]["verdict"] == "not tested"
        assert verdicts[claim]["decide_with"]
    for row in verdicts.values():
        if row["verdict"] == "inconclusive":
            assert row["decide_with"], row["claim_id"]


def test_a_case_without_a_theta_error_is_left_out_of_eq14_and_the_rest_still_weigh(tmp_path_factory):
    cases = [dict(c) for c in RATES]
    cases[2]["theta_err"] = False
    verdicts, _ = _judge(tmp_path_factory, cases, Truth(**PRECISE), seed=9)
    row = verdicts["theta_linear_in_omega"]
    assert row["verdict"] == "holds"
    assert "no theta error" in row["evidence"] and "4 cases at 4 rates" in row["evidence"]


def test_restitution_is_judged_only_at_one_omega_and_one_H(tmp_path_factory):
    """Cases at other rates do not enter the restitution test, whatever their restitution."""
    cases = RESTITUTIONS + [{"omega": 0.02, "H": 20.0}, {"omega": 0.035, "H": 20.0, "restitution": 0.1}]
    verdicts, _ = _judge(tmp_path_factory, cases, Truth(**PRECISE), seed=10)
    row = verdicts["gamma0_vs_restitution"]
    assert row["details"]["x"] == pytest.approx([0.3, 0.9, 0.6])
    assert "3 cases, 3 values" in row["evidence"]


def test_settings_come_from_a_config_block_and_bad_names_are_refused():
    assert Settings.from_config({"gamma0_change": 0.2}).gamma0_change == 0.2
    assert Settings.from_config(None) == Settings()
    with pytest.raises(CampaignError, match=r"verdicts\.gamma0: unknown tolerance"):
        Settings.from_config({"gamma0": 0.2})
    with pytest.raises(CampaignError, match=r"verdicts\.creep_length=-1: allowed: a finite number > 0"):
        Settings.from_config({"creep_length": -1})


def test_the_concave_creep_of_the_committed_paper_scale_profile_is_seen(tmp_path):
    """benchmarks/results/paper_check: the creep steepens from 1e-2 down to 1e-5 on the log plot."""
    from pathlib import Path

    profile = Path(__file__).resolve().parents[3] / "benchmarks" / "results" / "paper_check" / "profiles.csv"
    table = tmp_path / "cases.csv"
    table.write_text(f"case,profiles,omega,H\npaper_check,{profile},0.004,75\n")
    result = judge_campaign(read_case_table(table))
    row = {v["claim_id"]: v for v in result["verdicts"]}["creep_exponential"]
    assert row["verdict"] == "fails"
    assert row["measured"] < -0.3  # the decay rate grows with depth: ln v is concave


def test_what_would_decide_costs_whole_runs_of_new_seeds():
    """New seeds cost whole runs (fill and transient included), not the averaging share of the cases used."""
    from drumflow.campaign.statistics import Estimate
    from drumflow.campaign.verdicts import _decide

    # 0.05 from the tolerance boundary with a statistical error of 0.05: the variance must fall by
    # 0.05**2 / (0.05 / 1.96)**2 = 3.84, so k rounds to 3.8 and the cost is 2.84 x 3 core-hours.
    cases = [{"cpu_s": 3600.0, "average_fraction": 0.5}, {"cpu_s": 7200.0, "average_fraction": 0.5}]
    text = _decide(Estimate(0.15, 0.05, 0.0), 0.0, 0.1, cases)
    assert text.startswith("3.8 times the seeds of the 2 case(s) used")
    assert "about 8.5 core-hours more" in text
    assert "averaging longer shrinks only the time-averaging part" in text
