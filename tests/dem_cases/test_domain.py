"""dem_cases.domain: the finite-lambda R of a drum, the claims it cannot test, and the Omega or H that bring it in.

Every number is worked by hand from R^2 + lambda R + lambda^2/2 = R_17^2,
R_17 = H (4 Omega / 3 gamma0)^(1/2), with gamma0 = 0.65 and lambda = 2.85 d.
"""

import math

import pytest
from numpy.testing import assert_allclose

import model.equations
from dem_cases import domain, regimes
from dem_cases.domain import (
    CLAIMS_NEEDING_H_OVER_R,
    CLAIMS_NEEDING_R_OVER_LAMBDA,
    claims_outside,
    layer_thickness,
    omega_reaching,
    radius_reaching,
)
from drumflow.campaign.verdicts import CLAIMS

GAMMA0, LAM = 0.65, 2.85
# R = 3 lambda: R_17^2 = (9 + 3 + 1/2) lambda^2 = 12.5 lambda^2
R17_AT_3 = math.sqrt(12.5) * LAM


def test_the_constants_are_the_paper_scale_drum_s():
    assert (domain.SHEAR_RATE, domain.SCREENING_LENGTH) == (GAMMA0, LAM)
    assert domain.R_OVER_LAMBDA_MIN == 3.0 and math.exp(-3.0) == pytest.approx(0.05, abs=0.001)
    assert regimes.SHEAR_RATE is domain.SHEAR_RATE and regimes.SCALE_SEPARATION is domain.SCALE_SEPARATION


def test_the_claim_ids_are_the_campaign_s():
    assert set(CLAIMS_NEEDING_R_OVER_LAMBDA) | set(CLAIMS_NEEDING_H_OVER_R) <= set(CLAIMS)
    assert CLAIMS_NEEDING_R_OVER_LAMBDA == ("creep_exponential", "creep_length", "layer_linear", "gamma0_vs_R",
                                            "gamma0_vs_theta", "gamma0_vs_restitution", "nu_two_plateaus")
    assert CLAIMS_NEEDING_H_OVER_R == ("R_scaling",)


def test_the_relations_are_the_model_s():
    # one Eq. 17 and one finite-lambda relation in the tree: dem_cases uses model.equations'
    assert domain.flowing_layer_thickness is model.equations.flowing_layer_thickness
    assert domain.finite_lambda_thickness is model.equations.finite_lambda_thickness


def test_the_30_d_drum_at_omega_0_015():
    layer = layer_thickness(0.015, 30.0)
    r17 = 30.0 * math.sqrt(4 * 0.015 / (3 * 0.65))            # 5.2623 d
    assert_allclose(layer.R_17, r17, rtol=1e-12)
    assert round(r17 / LAM, 2) == 1.85                         # the leading order's R/lambda
    R = (-LAM + math.sqrt(4 * r17**2 - LAM**2)) / 2            # 3.6407 d
    assert_allclose(layer.R, R, rtol=1e-12)
    assert_allclose(R**2 + LAM * R + LAM**2 / 2, r17**2, rtol=1e-12)
    assert_allclose(layer.R_over_lambda, 1.27745, rtol=1e-5)
    assert_allclose(layer.H_over_R, 30.0 / R, rtol=1e-12)
    outside = claims_outside(layer)
    assert list(outside) == list(CLAIMS_NEEDING_R_OVER_LAMBDA)  # R_scaling: H/R = 8.24 >= 3
    assert all(why.startswith("R/lambda = 1.28 < 3") for why in outside.values())


def test_the_omega_that_brings_the_30_d_drum_to_r_over_lambda_3():
    # R_17^2 = 12.5 lambda^2 = H^2 4 Omega / (3 gamma0): Omega = 3 gamma0 12.5 lambda^2 / (4 H^2) = 0.0549961
    omega = 3 * GAMMA0 * 12.5 * LAM**2 / (4 * 30.0**2)
    assert_allclose(omega, 0.0549961, rtol=1e-6)
    assert_allclose(omega_reaching(30.0), omega, rtol=1e-10)
    assert_allclose(layer_thickness(omega, 30.0).R, 3 * LAM, rtol=1e-9)
    # it scales as 1/H^2
    assert_allclose(omega_reaching(60.0), omega / 4, rtol=1e-10)


def test_the_h_that_brings_omega_0_015_to_r_over_lambda_3():
    # H = R_17 / (4 Omega / (3 gamma0))^(1/2) = 12.5^(1/2) 2.85 / (0.06 / 1.95)^(1/2) = 57.4436 d
    H = R17_AT_3 / math.sqrt(4 * 0.015 / (3 * GAMMA0))
    assert_allclose(H, 57.4436, rtol=1e-6)
    assert_allclose(radius_reaching(0.015), H, rtol=1e-10)
    assert_allclose(layer_thickness(0.015, H).R_over_lambda, 3.0, rtol=1e-9)


def test_the_30_d_drum_is_brought_in_by_h_alone_kept_rolling():
    d = regimes.scene_domain(0.015, 30.0)
    assert d["claims_outside_domain"] == list(CLAIMS_NEEDING_R_OVER_LAMBDA)
    # Omega = 0.055 at H = 30 d has Froude number 0.055^2 30 = 0.0907 >= 0.03: past rolling
    assert d["domain_omega_min"] is None
    assert "no rolling Omega (Omega >= 0.055 would, at a Froude number 0.0907 >= 0.03: cascading)" in \
        d["domain_omega_min_reason"]
    # H = 57.44 d at Omega = 0.015: Froude number 0.015^2 57.44 = 0.0129, rolling
    assert_allclose(d["domain_H_min"], 57.4436, rtol=1e-5)
    assert d["domain_H_min_reason"] == "at Omega = 0.015, H >= 57.4 d (Froude number 0.0129, rolling)"


def test_a_drum_already_in_the_domain_lists_no_claim():
    # H = 60 d, Omega = 0.015: R_17^2 = 110.77 d^2, R = 9.003 d, R/lambda = 3.159, H/R = 6.66
    layer = layer_thickness(0.015, 60.0)
    assert_allclose(layer.R_over_lambda, (-LAM + math.sqrt(4 * 3600 * 0.06 / 1.95 - LAM**2)) / 2 / LAM, rtol=1e-12)
    assert layer.R_over_lambda > 3.0 and layer.H_over_R > 3.0
    assert claims_outside(layer) == {}
    d = regimes.scene_domain(0.015, 60.0)
    assert d["claims_outside_domain"] == [] and d["claims_outside_domain_why"] == {}
    assert_allclose(d["domain_omega_min"], 0.0549961 / 4, rtol=1e-5)   # below its own 0.015
    assert_allclose(d["domain_H_min"], 57.4436, rtol=1e-5)             # below its own 60 d


def test_a_layer_thick_against_the_drum_cannot_test_r_scaling():
    # H = 100 d, Omega = 0.1: R_17 = 100 (0.4 / 1.95)^(1/2) = 45.29 d, R = 43.87 d: R/lambda = 15.4 but H/R = 2.28
    layer = layer_thickness(0.1, 100.0)
    r17 = 100 * math.sqrt(0.4 / 1.95)
    assert_allclose(layer.H_over_R, 100 / ((-LAM + math.sqrt(4 * r17**2 - LAM**2)) / 2), rtol=1e-12)
    assert list(claims_outside(layer)) == ["R_scaling"]
    assert claims_outside(layer)["R_scaling"] == "H/R = 2.28 < 3: Eq. 17 needs H >> R"


def test_a_layer_the_creep_alone_carries_and_one_that_fills_the_drum():
    # H = 5 d, Omega = 0.02: R_17 = 5 (0.08 / 1.95)^(1/2) = 1.01 d < lambda / 2^(1/2) = 2.02 d: no R > 0
    creep = layer_thickness(0.02, 5.0)
    assert creep.R == 0.0 and creep.R_over_lambda == 0.0 and creep.H_over_R is None
    assert set(claims_outside(creep)) == set(CLAIMS_NEEDING_R_OVER_LAMBDA) | {"R_scaling"}
    # Omega = 0.5 >= 3 gamma0 / 4 = 0.4875: Eq. 17's R_17 >= H
    full = layer_thickness(0.5, 10.0)
    assert full.R is None and full.R_17 is None and full.R_over_lambda is None
    assert set(claims_outside(full)) == set(CLAIMS_NEEDING_R_OVER_LAMBDA) | {"R_scaling"}
    assert radius_reaching(0.5) is None


def test_a_drum_too_small_for_any_omega():
    # H = 10 d: even R_17 -> H gives R = (-2.85 + (400 - 8.12)^(1/2)) / 2 = 8.47 d, R/lambda = 2.97 < 3
    assert omega_reaching(10.0) is None
    # H = 11 d: R_17 = 12.5^(1/2) 2.85 = 10.08 d < 11 d, at Omega = 0.4875 (10.08 / 11)^2 = 0.409
    assert_allclose(omega_reaching(11.0), 0.75 * GAMMA0 * (R17_AT_3 / 11.0) ** 2, rtol=1e-10)
    d = regimes.scene_domain(0.03, 10.0)
    assert d["domain_omega_min"] is None
    assert d["domain_omega_min_reason"] == "at H = 10 d, no Omega (even a layer as thick as the drum has R/lambda < 3)"


def test_steady_rolling_bounds_the_domain_from_below():
    # H = 2000 d: R/lambda = 3 from Omega = 0.0549961 (30/2000)^2 = 1.24e-5, but the drum avalanches below
    # 0.0014 20 / 2000 = 1.4e-5 and rolls steadily only from 1.75 times that, 2.45e-5
    d = regimes.scene_domain(1e-4, 2000.0)
    assert_allclose(d["domain_omega_min"], 1.75 * 0.0014 * 20 / 2000, rtol=1e-12)
    assert "but steady rolling only from 1.75 times the avalanching boundary" in d["domain_omega_min_reason"]
    # Omega = 1e-5: R/lambda = 3 from H = 10.08 / (4e-5 / 1.95)^(1/2) = 2225 d, but steady rolling at this
    # Omega needs 1.75 0.0014 20 / H <= 1e-5: H >= 4900 d
    assert_allclose(radius_reaching(1e-5), R17_AT_3 / math.sqrt(4e-5 / 1.95), rtol=1e-10)
    d = regimes.scene_domain(1e-5, 100.0)
    assert_allclose(d["domain_H_min"], 1.75 * 0.0014 * 20 / 1e-5, rtol=1e-9)


def test_the_root_finder_finds_a_bracketed_root_and_says_when_there_is_none():
    assert_allclose(domain.increasing_root(lambda x: x**3 - 8.0, 1e-6, 1e6), 2.0, rtol=1e-12)
    assert domain.increasing_root(lambda x: x - 5.0, 6.0, 10.0) == 6.0
    assert domain.increasing_root(lambda x: x - 50.0, 1.0, 10.0) is None
    assert domain.increasing_root(lambda x: None if x > 4 else x - 50.0, 1.0, 100.0) is None


def test_the_examples_run():
    import doctest

    assert doctest.testmod(domain).failed == 0
    assert doctest.testmod(regimes).failed == 0
