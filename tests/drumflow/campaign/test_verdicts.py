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
PAPER = {"gamma0": 0.63, "lam": 2.8}
IN_DOMAIN_RATES = [{"omega": w, "H": 75.0} for w in (0.008, 0.011, 0.014, 0.018)]  # R/lambda 3-5
NEEDS_DOMAIN = [c for c, claim in CLAIMS.items() if "in_domain" in claim.needs]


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


def test_a_precise_model_true_campaign_of_small_drums_fails_nothing_the_model_says(model_true):
    """R/lambda 1-2: the claims that need lambda << R are not tested; Eq. 14 and Eq. 17 at finite lambda hold.

    surface_shear fails because this truth is Eq. 11, whose shear stays constant up to the surface,
    where the full model has it fall to zero; the rivals need contact stress the profiles lack.
    """
    verdicts, result = model_true
    inside = sorted(c["case"] for c in result["cases"] if c["R_over_lambda"] >= 3.0)
    assert inside == ["case04_omega0.035_H20", "case06_omega0.02_H30"]  # the others have R/lambda 1-2.9
    for claim in NEEDS_DOMAIN:
        assert verdicts[claim]["verdict"] in ("holds", "not tested"), claim
        assert verdicts[claim]["domain"] == "no case" or verdicts[claim]["domain"].startswith("R/lambda 3")
    assert verdicts["theta_linear_in_omega"]["verdict"] == "holds"
    assert verdicts["R_scaling"]["verdict"] == "holds"
    assert verdicts["surface_shear"]["verdict"] == "fails"
    assert verdicts["temperature_constant"]["verdict"] == verdicts["creep_needs_nonlocal"]["verdict"] == "not tested"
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
    assert verdicts["surface_shear"]["verdict"] == "holds"  # the full model's fall of the shear near the surface
    assert verdicts["surface_shear"]["measured"] < -Settings().surface_shear_delta_aic
    assert {c["form_used"] for c in result["cases"]} == {"full"}


def test_gamma0_rising_30_percent_with_omega_at_one_H_is_measured_but_not_given_to_R_or_theta(tmp_path_factory):
    """At one H, R and theta both rise with Omega: the change is seen, and the confounding named."""
    verdicts, _ = _judge(tmp_path_factory, IN_DOMAIN_RATES, Truth(gamma0_rise=0.3, **PAPER, **PRECISE), seed=4)
    for claim in ("gamma0_vs_R", "gamma0_vs_theta"):
        row = verdicts[claim]
        assert row["verdict"] == "inconclusive", row["evidence"]
        # the 0.008 case sits just below R/lambda = 3: the rise over 0.011-0.018 is 0.3 * 0.7 = 0.21
        assert row["measured"] == pytest.approx(0.21, abs=0.08)
        assert "move together" in row["evidence"] and "vary H at one Omega" in row["decide_with"]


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


def test_a_temperature_falling_through_the_layer_is_reported_not_judged(tmp_path_factory):
    """The paper's T is a global effective temperature: the local span is an observation."""
    verdicts, _ = _judge(tmp_path_factory, IN_DOMAIN_RATES[:3], Truth(temperature_log_span=2.0, **PAPER, **PRECISE),
                         seed=7)
    row = verdicts["temperature_constant"]
    assert row["verdict"] == "not tested" and "global effective temperature" in row["evidence"]
    spans = [t["value"] for t in row["details"]["per_case"].values()]
    assert spans and all(v == pytest.approx(2.0, abs=0.3) for v in spans)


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
    cases = [{"omega": 0.014, "H": 75.0, "restitution": e} for e in (0.3, 0.9)]
    cases += [{"omega": 0.014, "H": 75.0}, {"omega": 0.018, "H": 75.0, "restitution": 0.1}]
    verdicts, _ = _judge(tmp_path_factory, cases, Truth(**PAPER, **PRECISE), seed=10)
    row = verdicts["gamma0_vs_restitution"]
    assert row["details"]["x"] == pytest.approx([0.3, 0.9, 0.6])
    assert "3 cases in the domain, 3 values" in row["evidence"]
    assert row["verdict"] == "holds"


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
    shapes = result["cases"][0]["shapes"]
    assert shapes["creep_curvature"]["value"] < -0.3  # the decay rate grows with depth: ln v is concave
    assert shapes["creep_stretch"]["value"] > 1.0  # a stretched exponential steeper than Eq. 11's
    # at R/lambda = 1.9 the claim is outside its domain: measured, not judged
    assert row["verdict"] == "not tested" and "R/lambda" in row["evidence"]


def test_what_would_decide_costs_whole_runs_of_new_seeds():
    """New seeds cost whole runs (the runner's cpu_time_s), sized for 80% power at the measured effect."""
    from drumflow.campaign.statistics import Estimate
    from drumflow.campaign.verdicts import decide_cost

    # 0.05 from the tolerance boundary with a statistical error of 0.05: 80% power needs
    # (1.95996 + 0.84162)^2 = 7.849 times the seeds, 6.849 x (1 + 2) core-hours more.
    cases = [{"cpu_s": 3600.0}, {"cpu_s": 7200.0}]
    text = decide_cost(Estimate(0.15, 0.05, 0.0), 0.0, 0.1, cases)
    assert text.startswith("7.8 times the seeds of the 2 case(s) used")
    assert "about 21 core-hours more" in text
    assert "80% power" in text
    # a systematic error as large as the distance: no number of seeds decides
    assert decide_cost(Estimate(0.15, 0.05, 0.03), 0.0, 0.1, cases).startswith("no number of seeds decides")
