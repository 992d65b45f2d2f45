"""The joint fit of a set of profiles gives back their shared gamma0 and lambda, and each R."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from model import (
    JointProfile,
    fit_profiles_jointly,
    flowing_layer_thickness,
    velocity_profile,
)
from model.synthetic import depth_grid, synthetic_profile

H = 75.0


def _campaign(omegas, *, frame, seed, rel_noise=0.03):
    rng = np.random.default_rng(seed)
    runs = []
    for omega in omegas:
        R = flowing_layer_thickness(H=H, omega=omega, gamma0=0.63)
        z = depth_grid(gamma0=0.63, lam=3.62, R=R)
        drum = {"omega": omega, "H": H} if frame == "lab" else {}
        v, v_err = synthetic_profile(z, gamma0=0.63, lam=3.62, R=R, rel_noise=rel_noise, rng=rng, **drum)
        runs.append({"z": z, "v": v, "v_err": v_err, "omega": omega, "H": H, "frame": frame, "label": f"omega={omega}"})
    return runs


@pytest.mark.parametrize("frame", ["lab", "bed"])
@pytest.mark.parametrize("thickness", ["eq17", "free"])
def test_campaign_gives_back_the_shared_parameters(frame, thickness):
    omegas = (0.001, 0.002, 0.004)
    fit = fit_profiles_jointly(_campaign(omegas, frame=frame, seed=9), thickness=thickness)
    assert fit.converged
    assert abs(fit.gamma0 - 0.63) <= 4 * fit.gamma0_err
    assert abs(fit.lam - 3.62) <= 4 * fit.lam_err
    R_true = [flowing_layer_thickness(H=H, omega=o, gamma0=0.63) for o in omegas]
    assert np.all(np.abs(fit.R - R_true) <= 4 * fit.R_err + 1e-12)
    assert fit.labels == tuple(f"omega={o}" for o in omegas)
    json.dumps(fit.to_dict(), allow_nan=False)


def test_campaign_noise_free_is_exact():
    runs = []
    for omega in (0.001, 0.003):
        R = flowing_layer_thickness(H=H, omega=omega, gamma0=0.63)
        z = depth_grid(gamma0=0.63, lam=3.62, R=R)
        v = velocity_profile(z, gamma0=0.63, lam=3.62, R=R, omega=omega, H=H)
        runs.append(JointProfile(z=z, v=v, v_err=np.full_like(z, 1e-3), omega=omega, H=H, frame="lab"))
    fit = fit_profiles_jointly(runs, thickness="eq17")
    assert_allclose([fit.gamma0, fit.lam], [0.63, 3.62], rtol=1e-8)
    assert fit.chi2_red < 1e-12


def test_campaign_rejects_bad_input():
    runs = _campaign((0.001, 0.002), frame="bed", seed=2)
    with pytest.raises(ValueError, match=r"^thickness='tied' must be"):
        fit_profiles_jointly(runs, thickness="tied")
    with pytest.raises(ValueError, match=r"^profiles\[1\] needs omega > 0 and H"):
        fit_profiles_jointly([runs[0], {**runs[1], "omega": 0.0}], thickness="eq17")
    with pytest.raises(ValueError, match=r"^profiles\[0\] needs the key 'v_err'"):
        fit_profiles_jointly([{k: v for k, v in runs[0].items() if k != "v_err"}])
    with pytest.raises(ValueError, match=r"^profiles\[0\] has unknown keys \['velocity'\]"):
        fit_profiles_jointly([{**runs[0], "velocity": 1.0}])
    with pytest.raises(ValueError, match=r"^profiles\[0\]: v contains nan"):
        fit_profiles_jointly([{**runs[0], "v": np.full_like(runs[0]["v"], np.nan)}])
