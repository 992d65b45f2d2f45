"""Synthetic campaigns with a known truth, judged as their truth implies (the regimes issue's list).

Each campaign is written by :func:`drumflow.campaign.synthetic.write_synthetic_campaign`
and judged end to end by :func:`drumflow.campaign.judge.judge_campaign_file`, as
``python -m drumflow judge`` would: the verdicts come from the profiles alone.
"""

import pytest

from drumflow.campaign.judge import judge_campaign_file
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign

# The paper's drum inside the domain (R/lambda 3-5) and a second H, as config/paper_domain.yaml.
IN_DOMAIN = [{"omega": w, "H": 75.0} for w in (0.008, 0.011, 0.014, 0.018)] + [{"omega": 0.014, "H": 60.0}]
# The default drum's sizes: R/lambda about 1-2, as every case of the decide campaign.
SMALL = [{"omega": w, "H": 20.0} for w in (0.005, 0.01, 0.015, 0.02)] + [{"omega": 0.02, "H": 15.0}]
PAPER = {"gamma0": 0.63, "lam": 2.8}


def _verdicts(tmp_path, cases, truth, seed=3):
    table = write_synthetic_campaign(tmp_path / "campaign", cases, truth, seed=seed)
    result = judge_campaign_file(table, tmp_path / "out")
    return {v["claim_id"]: v for v in result["verdicts"]}, result


def test_in_domain_model_truth_holds_the_layer_the_creep_and_R_scaling(tmp_path):
    verdicts, result = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER))
    for claim in ("creep_exponential", "layer_linear", "R_scaling", "creep_length", "gamma0_vs_R",
                  "gamma0_vs_theta", "nu_two_plateaus"):
        assert verdicts[claim]["verdict"] == "holds", (claim, verdicts[claim]["evidence"])
    assert verdicts["layer_linear"]["domain"].startswith("R/lambda 3")
    assert all(c["R_over_lambda"] >= 2.9 for c in result["cases"])
    # the paper's T is global: reported, never judged
    assert verdicts["temperature_constant"]["verdict"] == "not tested"


def test_model_truth_outside_the_domain_fails_nothing_and_names_the_campaign_that_would_decide(tmp_path):
    verdicts, result = _verdicts(tmp_path, SMALL, Truth())
    assert max(c["R_over_lambda"] for c in result["cases"]) < 3.0
    assert not [k for k, v in verdicts.items() if v["verdict"] == "fails" and k != "surface_shear"]
    for claim in ("creep_exponential", "layer_linear", "gamma0_vs_R", "gamma0_vs_theta", "creep_length"):
        assert verdicts[claim]["verdict"] == "not tested", claim
        assert "R/lambda" in verdicts[claim]["evidence"] and "H = 75 d" in verdicts[claim]["decide_with"]
    # Eq. 17 at finite lambda needs no lambda << R: it is judged, and the model's truth passes it
    assert verdicts["R_scaling"]["verdict"] in ("holds", "inconclusive")


def test_leading_order_R_fails_R_scaling_at_small_R_over_lambda(tmp_path):
    cases = [{"omega": w, "H": 20.0} for w in (0.015, 0.02, 0.03, 0.04)]
    verdicts, result = _verdicts(tmp_path, cases, Truth(lam=2.0, R_order="leading"))
    assert all(1.4 <= c["R_over_lambda"] <= 3.2 for c in result["cases"])
    assert verdicts["R_scaling"]["verdict"] == "fails", verdicts["R_scaling"]["evidence"]


def test_gamma0_rising_with_R_outside_the_domain_is_neither_held_nor_failed(tmp_path):
    verdicts, _ = _verdicts(tmp_path, SMALL, Truth(gamma0_rise=0.6))
    for claim in ("gamma0_vs_R", "gamma0_vs_theta"):
        assert verdicts[claim]["verdict"] in ("not tested", "inconclusive")
        assert verdicts[claim]["decide_with"]


def test_gamma0_rising_with_omega_is_given_to_theta_not_to_R_when_a_second_H_separates_them(tmp_path):
    # gamma0 rises with Omega (so with theta); at Omega = 0.014 the H = 60 d case has a thinner layer
    # and the same gamma0: the one regression on both variables gives the change to theta
    verdicts, _ = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER, gamma0_rise=0.5))
    theta, R = verdicts["gamma0_vs_theta"], verdicts["gamma0_vs_R"]
    assert theta["verdict"] in ("fails", "inconclusive") and theta["measured"] > 0.2, theta["evidence"]
    assert "one regression on R and theta" in R["evidence"]
    assert R["verdict"] != "fails"


def test_a_layer_whose_shear_falls_by_half_fails(tmp_path):
    verdicts, _ = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER, layer_shear_fall=0.5))
    assert verdicts["layer_linear"]["verdict"] == "fails", verdicts["layer_linear"]["evidence"]
    assert "bagnold" in verdicts["layer_linear"]["evidence"]


def test_a_gaussian_creep_fails(tmp_path):
    verdicts, _ = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER, creep_form="gaussian"))
    assert verdicts["creep_exponential"]["verdict"] == "fails", verdicts["creep_exponential"]["evidence"]
    assert "gaussian" in verdicts["creep_exponential"]["evidence"]


def test_a_confined_bed_passes_nu_on_its_ratio_and_states_the_confinement(tmp_path):
    verdicts, _ = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER, bed_packing=0.519))
    nu = verdicts["nu_two_plateaus"]
    assert nu["verdict"] == "holds", nu["evidence"]
    assert "2.33 d gap" in nu["evidence"] and "0.519" in nu["evidence"]


@pytest.mark.parametrize("seed", [5, 6])
def test_a_seed_component_in_the_noise_does_not_fail_gamma0(tmp_path, seed):
    verdicts, _ = _verdicts(tmp_path, IN_DOMAIN, Truth(**PAPER, seed_scatter=0.03), seed=seed)
    assert verdicts["gamma0_vs_R"]["verdict"] != "fails", verdicts["gamma0_vs_R"]["evidence"]
    assert verdicts["layer_linear"]["verdict"] != "fails"
