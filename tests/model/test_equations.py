"""Known answers, limits and stability of model.equations (Eqs. 5-17 of the paper)."""

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad

from model import (
    flow_angle,
    flowing_layer_thickness,
    shear_rate,
    velocity_profile,
    viscous_stress_profile,
    volume_fraction_profile,
)
from model.equations import creep_decay_length, driving_force

PROPERTY = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)

PHI_M = math.radians(27.5)


# --- Eq. 11 and Eq. 16: hand-worked values -------------------------------------------


def test_eq11_hand_values():
    # gamma0 = 0.5, lam = 2, R = 5: v(0) = 0.5 (5 + 1) = 3, v(-R) = gamma0 lam / 2 = 0.5,
    # v(-10) = 0.5 exp(2 (-10 + 5) / 2) = 0.5 e^-5.
    v = velocity_profile([0.0, -2.0, -5.0, -10.0], gamma0=0.5, lam=2.0, R=5.0)
    assert_allclose(v, [3.0, 2.0, 0.5, 0.5 * math.exp(-5.0)], rtol=1e-15, atol=0)


def test_eq16_adds_the_rotation_term():
    # -Omega (z^2 + H^2) / (2H) with Omega = 0.01, H = 50: at z = 0, -0.25; at z = -10, -0.26.
    z = np.array([0.0, -10.0])
    v11 = velocity_profile(z, gamma0=0.6, lam=2.0, R=4.0)
    v16 = velocity_profile(z, gamma0=0.6, lam=2.0, R=4.0, omega=0.01, H=50.0)
    assert_allclose(v16 - v11, [-0.25, -0.26], rtol=1e-13, atol=0)


def test_scalar_in_scalar_out():
    v = velocity_profile(-1.0, gamma0=0.5, lam=2.0, R=5.0)
    assert isinstance(v, float)
    assert_allclose(v, 0.5 * 5.0, rtol=1e-15)


# --- the full form: derivation and precision ------------------------------------------


def _full_reference(z, gamma0, lam, R):
    """The issue's closed form of the full profile, in 60-digit decimal arithmetic."""
    getcontext().prec = 60
    z, g, lam, R = Decimal(z), Decimal(gamma0), Decimal(lam), Decimal(R)
    a = 1 - (-R / lam).exp()
    if z < -R:
        return float(g * lam / 2 * a * a * (2 * (z + R) / lam).exp())
    flowing = (z + R) - 2 * lam * ((z / lam).exp() - (-R / lam).exp()) + lam / 2 * ((2 * z / lam).exp() - (-2 * R / lam).exp())
    return float(g * lam / 2 * a * a + g * flowing)


@pytest.mark.parametrize("lam", [1e-6, 1e-3, 0.7, 3.62, 40.0])
@pytest.mark.parametrize("r_over_lam", [1e-9, 1e-3, 0.3, 0.499, 0.501, 1.0, 8.0, 1e3])
@pytest.mark.parametrize("z_over_R", [0.0, -1e-6, -0.5, -0.999999, -1.0, -1.000001, -1.5, -4.0])
def test_full_form_matches_high_precision_closed_form(lam, r_over_lam, z_over_R):
    R = r_over_lam * lam
    z = z_over_R * R
    reference = _full_reference(z, 0.8, lam, R)
    v = velocity_profile(z, gamma0=0.8, lam=lam, R=R, form="full")
    assert_allclose(v, reference, rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize(("lam", "R"), [(2.0, 4.0), (3.62, 4.88), (1.0, 0.2), (0.5, 12.0)])
def test_full_form_integrates_eqs_4_5_8(lam, R):
    # dv/dz = gamma0 s(z)^2 with s the stress shape of Eq. 8, integrated by quadrature from deep in the bed.
    gamma0 = 0.6

    def slope(y):
        s = viscous_stress_profile(y, lam=lam, R=R, F=1.0, nu_c=1.0) / lam
        return gamma0 * s * s

    for z in (-R - 3.0 * lam, -R, -0.5 * R, 0.0):
        expected, _ = quad(slope, -R - 60.0 * lam, z, points=[-R] if z > -R else None, epsabs=1e-15, epsrel=1e-12, limit=200)
        assert_allclose(velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form="full"), expected, rtol=1e-10, atol=1e-15)


def test_full_minus_asymptotic_is_the_derived_difference():
    # In the flowing layer v_full - v_asym = gamma0 lam (e^{-R/lam} - 2 e^{z/lam} + e^{2z/lam} / 2);
    # in the static phase v_full / v_asym = (1 - e^{-R/lam})^2.
    gamma0, lam, R = 0.7, 1.3, 3.0
    z = np.linspace(-R, 0.0, 31)
    diff = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form="full") - velocity_profile(z, gamma0=gamma0, lam=lam, R=R)
    expected = gamma0 * lam * (math.exp(-R / lam) - 2.0 * np.exp(z / lam) + 0.5 * np.exp(2.0 * z / lam))
    assert_allclose(diff, expected, rtol=1e-12, atol=1e-15)
    zs = np.linspace(-12.0, -R - 0.01, 17)
    ratio = velocity_profile(zs, gamma0=gamma0, lam=lam, R=R, form="full") / velocity_profile(zs, gamma0=gamma0, lam=lam, R=R)
    assert_allclose(ratio, math.expm1(-R / lam) ** 2 * np.ones_like(zs), rtol=1e-13)


# --- stability at the extremes --------------------------------------------------------


@pytest.mark.parametrize("form", ["asymptotic", "full"])
@pytest.mark.parametrize(
    ("lam", "R"),
    [(1e-6, 1e-3), (1e-6, 0.0), (1e-6, 1e-12), (1.0, 1e3), (10.0, 1e4), (3.0, 0.0), (3.0, 1e-300)],
)
def test_no_overflow_nan_or_warning_at_extremes(form, lam, R):
    z = np.array([0.0, -1e-12, -R, -R - 1e-9, -1.0, -100.0, -1e4])
    z = z[z <= 0.0]
    v = velocity_profile(z, gamma0=0.63, lam=lam, R=R, form=form)
    assert np.all(np.isfinite(v))
    assert np.all(v >= 0.0)
    # the deepest point against the static branch written out by hand (it underflows to 0 unless R ~ 1e4)
    a2 = math.expm1(-R / lam) ** 2 if form == "full" else 1.0
    deep = 0.63 * lam / 2 * a2 * math.exp(2 * (z[-1] + R) / lam) if z[-1] < -R else 0.63 * (z[-1] + R + lam / 2)
    if form == "asymptotic" or z[-1] < -R:
        assert_allclose(v[-1], deep, rtol=1e-12, atol=1e-300)


def test_deep_creep_is_one_exponent():
    # exp(2R/lam) exp(2z/lam) overflows on its own for R/lam = 1e3; the product is e^{-2} here.
    lam, R = 1.0, 1000.0
    v = velocity_profile(-R - lam, gamma0=1.0, lam=lam, R=R)
    assert_allclose(v, 0.5 * math.exp(-2.0), rtol=1e-14)


def test_thin_layer_full_form_keeps_precision():
    # R << lam: the flowing branch is R^3 - |z|^3 over 3 lam^2 plus the creep, computed without cancellation.
    lam, R = 1.0, 1e-5
    v = velocity_profile(np.array([0.0, -R]), gamma0=1.0, lam=lam, R=R, form="full")
    a = -math.expm1(-R / lam)
    top = 0.5 * lam * a * a
    # G(t) = t^3/3 - t^4/4 + ... for small t
    t = R / lam
    assert_allclose(v, [top + lam * (t**3 / 3 - t**4 / 4 + 7 * t**5 / 60), top], rtol=1e-13)


def test_drum_near_full_layer():
    # R -> H: the static phase shrinks to nothing and the profile stays finite and monotonic.
    z = np.linspace(-30.0, 0.0, 301)
    v = velocity_profile(z, gamma0=0.5, lam=2.0, R=30.0 * (1 - 1e-12), omega=0.01, H=30.0, form="full")
    assert np.all(np.isfinite(v))
    assert np.all(np.diff(v) >= 0.0)


# --- Eq. 8: viscous stress -------------------------------------------------------------


def test_eq8_hand_values_and_eq7():
    lam, R, F, nu_c = 1.5, 4.0, 0.3, 0.64
    scale = nu_c * lam * F
    sigma = viscous_stress_profile(np.array([0.0, -1.5, -4.0, -5.5]), lam=lam, R=R, F=F, nu_c=nu_c)
    expected = scale * np.array([0.0, 1 - math.exp(-1.0), 1 - math.exp(-4 / 1.5), (math.exp(4 / 1.5) - 1) * math.exp(-5.5 / 1.5)])
    assert_allclose(sigma, expected, rtol=1e-14, atol=1e-17)
    # Eq. 7: d sigma/dz - sigma/lam = -nu_c F in the flowing layer and 0 below.
    h = 1e-5
    for z, rhs in ((-2.0, -nu_c * F), (-7.0, 0.0)):
        s_plus, s_mid, s_minus = viscous_stress_profile(np.array([z + h, z, z - h]), lam=lam, R=R, F=F, nu_c=nu_c)
        assert_allclose((s_plus - s_minus) / (2 * h) - s_mid / lam, rhs, atol=1e-9)


# --- Eqs. 5 and 10: volume fraction ----------------------------------------------------


def test_eq10_plateaus_and_eq5():
    lam, zeta, R, F = 1.0, 2.5, 20.0, 0.3
    nu = volume_fraction_profile(np.array([-10.0, -60.0]), lam=lam, zeta=zeta, R=R, F=F, phi_M=PHI_M)
    # Eq. 10 keeps only the plateau; at z = -10 the stress shape is 1 - e^-10, at z = -60 it is e^-40 (1 - e^-20).
    coefficient = (1 - lam / zeta) * F / math.sin(PHI_M)
    plateau = 0.64 * (1 - coefficient * (1 - math.exp(-10.0)))
    assert_allclose(nu, [plateau, 0.64 * (1 - coefficient * math.exp(-40.0) * (1 - math.exp(-20.0)))], rtol=1e-14)
    assert_allclose(nu[0], 0.64 * (1 - coefficient), rtol=1e-4)
    # Eq. 5 with alpha_0 = (zeta/lam - 1) / tan^2 Phi_M and theta = Phi = Phi_M.
    z = np.linspace(-30.0, 0.0, 13)
    alpha0 = (zeta / lam - 1.0) / math.tan(PHI_M) ** 2
    sigma = viscous_stress_profile(z, lam=lam, R=R, F=F)
    eq5 = 0.64 - alpha0 * math.tan(PHI_M) / (zeta * math.cos(PHI_M)) * sigma
    assert_allclose(volume_fraction_profile(z, lam=lam, zeta=zeta, R=R, F=F, phi_M=PHI_M), eq5, rtol=1e-13)


# --- Eq. 12: shear rate -----------------------------------------------------------------


def test_eq12_hand_value_and_generic_law():
    # nu_c^2 F^2 lam (1 - lam/zeta) / (eta0 sin Phi_M) = 0.4096 * 0.09 * 2 * 0.5 / (0.05 sin 27.5 deg)
    expected = 0.4096 * 0.09 * 2.0 * 0.5 / (0.05 * math.sin(PHI_M))
    g = shear_rate(F=0.3, lam=2.0, zeta=4.0, phi_M=PHI_M, eta0=0.05)
    assert_allclose(g, expected, rtol=1e-14)
    # generic law with alpha = 2, beta = 0: (nu_c F lam / eta0)^(1/2)
    g2 = shear_rate(F=0.3, lam=2.0, zeta=4.0, phi_M=PHI_M, eta0=0.05, alpha=2.0, beta=0.0)
    assert_allclose(g2, math.sqrt(0.64 * 0.3 * 2.0 / 0.05), rtol=1e-14)
    assert_allclose(creep_decay_length(2.0, alpha=2.0, beta=0.0), 4.0, rtol=1e-15)
    assert_allclose(creep_decay_length(3.62), 1.81, rtol=1e-15)


def test_eqs_4_5_8_12_agree_with_the_velocity_profile():
    # dv/dz from the full profile equals sigma^v (nu_c - nu) / eta0 (Eq. 4) with gamma0 from Eq. 12.
    lam, zeta, R, F, eta0 = 1.2, 3.0, 5.0, 0.25, 0.02
    gamma0 = shear_rate(F=F, lam=lam, zeta=zeta, phi_M=PHI_M, eta0=eta0)
    z = np.array([-9.0, -6.0, -4.0, -2.0, -0.5])
    h = 1e-6
    dv = (velocity_profile(z + h, gamma0=gamma0, lam=lam, R=R, form="full") - velocity_profile(z - h, gamma0=gamma0, lam=lam, R=R, form="full")) / (2 * h)
    sigma = viscous_stress_profile(z, lam=lam, R=R, F=F)
    nu = volume_fraction_profile(z, lam=lam, zeta=zeta, R=R, F=F, phi_M=PHI_M)
    assert_allclose(dv, sigma * (0.64 - nu) / eta0, rtol=1e-7, atol=1e-12)


def test_driving_force_forms():
    t1, t2 = PHI_M, math.radians(10.0)
    assert_allclose(driving_force(t1, theta2=t2), math.cos(t1) * (math.tan(t1) - math.tan(t2)), rtol=1e-15)
    assert_allclose(driving_force(t1, theta2=t2, form="linearised"), (t1 - t2) / math.cos(t1), rtol=1e-15)
    # the two agree to first order in theta1 - theta2
    near = t1 - 1e-4
    assert_allclose(driving_force(t1, theta2=near), driving_force(t1, theta2=near, form="linearised"), rtol=1e-3)


# --- Eq. 17 and the flux condition ---------------------------------------------------


def test_eq17_hand_value():
    # 75 sqrt(4 * 0.002 / (3 * 0.63)) = 75 sqrt(0.0042328...) = 4.87950...
    assert_allclose(flowing_layer_thickness(H=75.0, omega=0.002, gamma0=0.63), 75.0 * math.sqrt(0.008 / 1.89), rtol=1e-15)
    assert flowing_layer_thickness(H=75.0, omega=0.0, gamma0=0.63) == 0.0


@pytest.mark.parametrize(("omega", "lam"), [(1e-4, 3.62), (2e-3, 3.62), (2e-2, 1.0), (1e-3, 0.2)])
def test_full_flowing_layer_has_zero_flux(omega, lam):
    H, gamma0 = 75.0, 0.63
    R = flowing_layer_thickness(H=H, omega=omega, gamma0=gamma0, lam=lam, form="full")

    def v(z):
        return velocity_profile(z, gamma0=gamma0, lam=lam, R=R, omega=omega, H=H, form="full")

    split = max(-H, -R - 20 * lam)
    pieces = [quad(v, lo, hi, epsabs=1e-13, epsrel=1e-12, limit=200)[0] for lo, hi in ((-H, split), (split, -R), (-R, 0.0))]
    drum_flux = 2.0 * omega * H * H / 3.0
    assert_allclose(sum(pieces), 0.0, atol=1e-9 * drum_flux)


def test_full_flowing_layer_limits():
    H, gamma0 = 75.0, 0.63
    # lam << R: back to Eq. 17 (corrections of order lam / R)
    R17 = flowing_layer_thickness(H=H, omega=0.01, gamma0=gamma0)
    assert_allclose(flowing_layer_thickness(H=H, omega=0.01, gamma0=gamma0, lam=1e-4, form="full"), R17, rtol=1e-4)
    # R << lam: the creep alone carries the flux, gamma0 R^2 / 4, so R = sqrt(2) x Eq. 17
    tiny = 1e-12
    Rf = flowing_layer_thickness(H=H, omega=tiny, gamma0=gamma0, lam=3.62, form="full")
    assert_allclose(Rf / flowing_layer_thickness(H=H, omega=tiny, gamma0=gamma0), math.sqrt(2.0), rtol=1e-4)


def test_flowing_layer_too_thick_raises():
    with pytest.raises(ValueError, match=r"^omega=0\.5 is too large"):
        flowing_layer_thickness(H=75.0, omega=0.5, gamma0=0.63)
    with pytest.raises(ValueError, match=r"^omega=0\.5 is too large"):
        flowing_layer_thickness(H=75.0, omega=0.5, gamma0=0.63, lam=2.0, form="full")


# --- Eq. 14 ------------------------------------------------------------------------------


def test_eq14_hand_value():
    assert_allclose(flow_angle(0.002, phi_M=PHI_M, p=32.6), PHI_M + 0.0652, rtol=1e-15)
    assert_allclose(flow_angle([0.0, 0.001], phi_M=PHI_M, p=32.6), [PHI_M, PHI_M + 0.0326], rtol=1e-15)


# --- bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"lam": 0.0}, r"^lam=0\.0 must be > 0"),
        ({"lam": -1.0}, r"^lam=-1\.0 must be > 0"),
        ({"lam": math.nan}, r"^lam=nan must be finite"),
        ({"gamma0": -0.1}, r"^gamma0=-0\.1 must be >= 0"),
        ({"R": -1.0}, r"^R=-1\.0 must be >= 0"),
        ({"omega": 0.01}, r"^H is required when omega=0\.01"),
        ({"omega": 0.01, "H": 4.0}, r"^H=4\.0 must be > R=4\.0"),
        ({"omega": 0.01, "H": 3.0}, r"^H=3\.0 must be > R=4\.0"),
        ({"omega": -0.01, "H": 30.0}, r"^omega=-0\.01 must be >= 0"),
        ({"form": "exact"}, r"^form='exact' must be one of"),
        ({"z": [-1.0, math.nan]}, r"^z contains nan at index 1"),
        ({"z": [-1.0, -math.inf]}, r"^z contains -inf at index 1"),
        ({"z": [0.5]}, r"^z contains 0\.5 > 0"),
        ({"z": [-40.0], "omega": 0.01, "H": 30.0}, r"^z contains -40\.0 < -H"),
    ],
)
def test_velocity_profile_rejects_bad_input(kwargs, pattern):
    args = {"z": [-1.0], "gamma0": 0.5, "lam": 2.0, "R": 4.0}
    args.update(kwargs)
    z = args.pop("z")
    with pytest.raises(ValueError, match=pattern):
        velocity_profile(z, **args)


@pytest.mark.parametrize(
    ("func", "kwargs", "pattern"),
    [
        (viscous_stress_profile, {"lam": 1.0, "R": 2.0, "F": -0.1}, r"^F=-0\.1 must be >= 0"),
        (viscous_stress_profile, {"lam": 1.0, "R": 2.0, "F": 0.1, "nu_c": 1.2}, r"^nu_c=1\.2 must be <= 1"),
        (volume_fraction_profile, {"lam": 2.0, "zeta": 1.0, "R": 2.0, "F": 0.1, "phi_M": PHI_M}, r"^zeta=1\.0 must be >= lam=2\.0"),
        (volume_fraction_profile, {"lam": 1.0, "zeta": 2.0, "R": 2.0, "F": 0.1, "phi_M": 27.5}, r"^phi_M=27\.5 must be < 1\.57"),
    ],
)
def test_profiles_reject_bad_parameters(func, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        func([-1.0], **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"H": 0.0}, r"^H=0\.0 must be > 0"),
        ({"gamma0": 0.0}, r"^gamma0=0\.0 must be > 0"),
        ({"omega": -1e-3}, r"^omega=-0\.001 must be >= 0"),
        ({"form": "full"}, r"^lam is required for form='full'"),
        ({"lam": 0.0, "form": "full"}, r"^lam=0\.0 must be > 0"),
    ],
)
def test_flowing_layer_thickness_rejects_bad_input(kwargs, pattern):
    args = {"H": 75.0, "omega": 1e-3, "gamma0": 0.6}
    args.update(kwargs)
    with pytest.raises(ValueError, match=pattern):
        flowing_layer_thickness(**args)


def test_shear_rate_and_flow_angle_reject_bad_input():
    with pytest.raises(ValueError, match=r"^eta0=0\.0 must be > 0"):
        shear_rate(F=0.3, lam=2.0, zeta=4.0, phi_M=PHI_M, eta0=0.0)
    with pytest.raises(ValueError, match=r"^omega contains -0\.1 < 0"):
        flow_angle([0.1, -0.1], phi_M=PHI_M, p=30.0)
    with pytest.raises(ValueError, match=r"^p=-1\.0 must be >= 0"):
        flow_angle(0.1, phi_M=PHI_M, p=-1.0)


def test_arguments_after_the_first_are_keyword_only():
    with pytest.raises(TypeError):
        velocity_profile([-1.0], 0.5, 2.0, 4.0)  # type: ignore[misc]


# --- properties ------------------------------------------------------------------------

gammas = st.floats(0.05, 2.0)
lams = st.floats(1e-3, 20.0)
thicknesses = st.floats(0.0, 200.0)
forms = st.sampled_from(["asymptotic", "full"])


@PROPERTY
@given(gamma0=gammas, lam=lams, R=thicknesses, form=forms, omega=st.sampled_from([0.0, 1e-3, 0.05]))
def test_continuous_at_the_interface(gamma0, lam, R, form, omega):
    H = R + 50.0 if omega else None
    eps = 1e-9 * max(R, lam)
    below, at, above = velocity_profile([-R - eps, -R, min(-R + eps, 0.0)], gamma0=gamma0, lam=lam, R=R, omega=omega, H=H, form=form)
    # the slope is at most gamma0 + omega, so a jump larger than that times 2 eps is a discontinuity
    slope = gamma0 + omega
    assert abs(at - below) <= 2 * slope * eps + 1e-14 * abs(at) + 1e-300
    assert abs(above - at) <= 2 * slope * eps + 1e-14 * abs(at) + 1e-300


@PROPERTY
@given(gamma0=gammas, lam=lams, R=thicknesses, form=forms, omega=st.sampled_from([0.0, 1e-3, 0.05]))
def test_monotonic_in_depth(gamma0, lam, R, form, omega):
    H = R + 50.0 if omega else None
    bottom = -(R + 30.0 * lam) if H is None else -H
    z = np.linspace(bottom, 0.0, 2001)
    v = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, omega=omega, H=H, form=form)
    assert np.all(np.diff(v) >= -1e-12 * np.max(np.abs(v)))


@PROPERTY
@given(gamma0=gammas, lam=st.floats(1e-3, 10.0), frac=st.floats(-3.0, 0.0), ratio=st.floats(10.0, 1e3))
def test_full_tends_to_asymptotic(gamma0, lam, frac, ratio):
    # sup |v_full - v_asym| / v_asym(0) <= 1.5 lam / (R + lam/2) < 2 lam / R, which vanishes as R / lam grows.
    R = ratio * lam
    z = np.array([frac * R, -R, 0.0])
    full = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form="full")
    asym = velocity_profile(z, gamma0=gamma0, lam=lam, R=R)
    assert np.all(np.abs(full - asym) <= 2.0 / ratio * asym[-1])
    ten_times = velocity_profile(10.0 * z, gamma0=gamma0, lam=lam, R=10.0 * R, form="full")
    asym10 = velocity_profile(10.0 * z, gamma0=gamma0, lam=lam, R=10.0 * R)
    assert np.max(np.abs(ten_times - asym10) / asym10[-1]) <= np.max(np.abs(full - asym) / asym[-1]) + 1e-15


@PROPERTY
@given(gamma0=gammas, lam=lams, R=st.floats(0.0, 50.0), form=forms, omega=st.floats(1e-12, 1e-2), H=st.floats(60.0, 500.0))
def test_eq16_tends_to_eq11(gamma0, lam, R, form, omega, H):
    # the difference is -Omega (z^2 + H^2)/(2H), at most Omega H in size, and it scales with Omega
    z = np.linspace(-H, 0.0, 101)
    v11 = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form=form)
    v16 = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, omega=omega, H=H, form=form)
    v16_small = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, omega=omega * 1e-3, H=H, form=form)
    scale = max(1.0, float(np.max(v11)))
    assert np.max(np.abs(v16 - v11)) <= omega * H * (1 + 1e-12) + 1e-15 * scale
    assert np.max(np.abs(v16_small - v11)) <= 1e-3 * omega * H * (1 + 1e-9) + 1e-15 * scale
