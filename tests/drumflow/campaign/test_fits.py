"""drumflow.campaign.fits: the per-case and campaign fits on profiles with known answers."""

import json
import math

import numpy as np
import pandas as pd
from numpy.testing import assert_allclose

from drumflow.campaign.fits import fit_across_cases
from model import fit_profile_file, flowing_layer_thickness, velocity_profile

GAMMA0, LAM, H = 0.5, 2.0, 20.0
PHI_M, P = math.radians(30.0), 5.0
OMEGAS = (0.01, 0.02, 0.03)


def _write_case(folder, omega, phi_M=PHI_M, p=P):
    """A profile CSV and sidecar of Eq. 11 with R from Eq. 17, and theta on Eq. 14."""
    z = np.arange(-H + 0.25, 0.0, 0.5)
    R = flowing_layer_thickness(H=H, omega=omega, gamma0=GAMMA0)
    v = velocity_profile(z, gamma0=GAMMA0, lam=LAM, R=R)
    folder.mkdir(parents=True)
    table = pd.DataFrame({"z": z, "velocity": v, "velocity_err": 0.02 * v + 1e-4, "volume_fraction": 0.6 + 0 * z,
                          "volume_fraction_err": 0.01 + 0 * z, "temperature": 1e-3 + 0 * z, "n_samples": 100,
                          "velocity_rel": v, "velocity_rel_err": 0.02 * v + 1e-4})
    table.to_csv(folder / "profiles.csv", index=False)
    sidecar = {"drum_radius": H, "theta_deg": math.degrees(phi_M + p * omega), "theta_err_deg": 0.2,
               "bed_omega": omega, "noise_floor": 1e-4}
    (folder / "profiles.json").write_text(json.dumps(sidecar))
    return folder / "profiles.csv", R


def test_the_campaign_fit_recovers_gamma0_lambda_eq14_and_eq17(tmp_path):
    records = []
    for omega in OMEGAS:
        name = f"c_omega{omega:g}"
        csv, _ = _write_case(tmp_path / name, omega)
        records.append({**fit_profile_file(csv, omega=omega, wall_margin=1.0), "case": name})
    result = fit_across_cases(records)
    shared = result["shared"]
    assert shared["status"] == "fitted", shared["reason"]
    assert_allclose([shared["gamma0"], shared["lam"]], [GAMMA0, LAM], rtol=1e-3)
    angle = result["flow_angle"]
    assert_allclose([angle["phi_M"], angle["p"]], [PHI_M, P], rtol=1e-6)
    scaling = result["thickness_scaling"]
    assert_allclose(scaling["slope"], math.sqrt(4.0 / (3.0 * GAMMA0)), rtol=1e-3)
    assert_allclose(scaling["gamma0_from_slope"], GAMMA0, rtol=2e-3)
    for row in result["cases"]:
        assert_allclose(row["R_shared"], row["R_eq17_shared"], rtol=2e-3)


def test_eq14_is_fitted_to_each_series_apart(tmp_path):
    """Four rates of one material and three of another: each series gets its own line."""
    phi_other, p_other = math.radians(25.0), 9.0
    records = []
    for series, omegas, phi_M, p in (("soft", OMEGAS, phi_other, p_other), ("main", (*OMEGAS, 0.04), PHI_M, P)):
        for omega in omegas:
            name = f"{series}_omega{omega:g}"
            csv, _ = _write_case(tmp_path / name, omega, phi_M, p)
            records.append({**fit_profile_file(csv, omega=omega, wall_margin=1.0), "case": name, "series": series})
    result = fit_across_cases(records)
    angle = result["flow_angle"]
    assert angle["series"] == "main"
    assert_allclose([angle["phi_M"], angle["p"]], [PHI_M, P], rtol=1e-6)
    assert_allclose([angle["by_series"]["soft"]["phi_M"], angle["by_series"]["soft"]["p"]], [phi_other, p_other],
                    rtol=1e-6)
    assert {row["case"]: row["series"] for row in result["cases"]}["soft_omega0.01"] == "soft"


def test_a_campaign_too_small_for_eq14_says_why_instead_of_failing(tmp_path):
    csv, _ = _write_case(tmp_path / "one", 0.02)
    result = fit_across_cases([{**fit_profile_file(csv, omega=0.02), "case": "one"}])
    assert result["flow_angle"]["status"] == "failed"
    assert "at least 3 points" in result["flow_angle"]["reason"]
    assert result["thickness_scaling"]["status"] == "failed"
