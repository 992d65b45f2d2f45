"""Verdicts on the model's claims, from campaign results with a known answer."""

import copy

import pytest

from drumflow.campaign.verdicts import judge_claims


def case(R, slope, theta, *, restitution=0.6, omega=0.02, decades=2.5, r2=0.999, linear_r2=0.999, status="fitted"):
    return {"case": f"c{R}", "status": status, "R": R, "slope": slope, "slope_err": 0.01, "theta_deg": theta,
            "restitution": restitution, "omega": omega, "creep_decades": decades, "creep_r2": r2,
            "decay_length": 1.1, "linear_r2": linear_r2}


def result(cases, *, chi2_angle=1.0, c=1.5, c_eq17=1.5):
    return {
        "cases": cases,
        "shared": {"gamma0": 0.6, "lam": 2.2},
        "flow_angle": {"status": "fitted", "phi_M_deg": 30.0, "phi_M_err_deg": 0.5, "p": 10.0, "p_err": 1.0,
                       "chi2_red": chi2_angle, "series": "all cases",
                       "n_rates": len({c["omega"] for c in cases if c.get("theta_deg") is not None})},
        "thickness_scaling": {"status": "fitted", "slope": c, "slope_err": 0.05, "slope_eq17": c_eq17},
    }


CONSTANT = [case(R, 0.6, th, omega=om) for R, th, om in ((2.0, 36.0, 0.01), (3.0, 40.0, 0.02), (4.0, 44.0, 0.03))]


def verdicts(data):
    return {v["claim"]: v["verdict"] for v in judge_claims(data)}


def test_a_campaign_that_follows_the_model_supports_every_claim_it_tests():
    got = verdicts(result(copy.deepcopy(CONSTANT)))
    assert got["the velocity decays exponentially with depth in the static phase"] == "supported"
    assert got["the velocity is linear in the flowing layer"] == "supported"
    assert got["gamma0 (the slope of the flowing layer) does not depend on the layer thickness R"] == "supported"
    assert got["gamma0 (the slope of the flowing layer) does not depend on the flow angle theta"] == "supported"
    assert got["gamma0 (the slope of the flowing layer) does not depend on the restitution"] == "not tested"
    assert got["theta = Phi_M + p Omega (Eq. 14)"] == "supported"
    assert got["R = H (4 Omega / 3 gamma0)^(1/2) (Eq. 17)"] == "supported"


def test_a_slope_growing_with_R_is_caught():
    cases = [case(R, 0.4 + 0.1 * R, 40.0 + R) for R in (2.0, 3.0, 4.0, 5.0)]  # 10 errors per d
    got = verdicts(result(cases))
    assert got["gamma0 (the slope of the flowing layer) does not depend on the layer thickness R"] == "not supported"


def test_restitution_is_judged_when_the_campaign_varies_it():
    cases = [case(3.0, 0.6 + 0.2 * e, 40.0, restitution=e) for e in (0.3, 0.6, 0.9)]
    judged = {v["claim"]: v for v in judge_claims(result(cases))}
    item = judged["gamma0 (the slope of the flowing layer) does not depend on the restitution"]
    assert item["verdict"] == "not supported" and "3 cases" in item["evidence"]


@pytest.mark.parametrize(("decades", "r2", "expected"), [(2.5, 0.999, "supported"), (1.2, 0.999, "not supported"),
                                                         (3.0, 0.9, "not supported")])
def test_creep_thresholds(decades, r2, expected):
    cases = [case(R, 0.6, 40.0, decades=decades, r2=r2) for R in (2.0, 3.0)]
    assert verdicts(result(cases))["the velocity decays exponentially with depth in the static phase"] == expected


def test_some_cases_without_creep_partly_support_it():
    cases = copy.deepcopy(CONSTANT)
    cases[0]["creep_decades"] = 1.0
    assert verdicts(result(cases))["the velocity decays exponentially with depth in the static phase"] == "partly supported"


def test_eq17_off_by_thirty_percent_is_not_supported_and_a_bent_theta_line_only_partly():
    got = verdicts(result(copy.deepcopy(CONSTANT), chi2_angle=12.0, c=1.05, c_eq17=1.5))
    assert got["R = H (4 Omega / 3 gamma0)^(1/2) (Eq. 17)"] == "not supported"
    assert got["theta = Phi_M + p Omega (Eq. 14)"] == "partly supported"


def test_two_rotation_rates_do_not_test_eq14():
    cases = [case(R, 0.6, 40.0, omega=om) for R, om in ((2.0, 0.01), (3.0, 0.02), (3.5, 0.02))]
    assert verdicts(result(cases))["theta = Phi_M + p Omega (Eq. 14)"] == "not tested"
