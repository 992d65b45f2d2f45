r"""The equations of Bonamy & Mills (EPL 2003), one function per equation.

This module owns the closed forms of the diphasic non-local model: the viscous
stress (Eq. 8), the volume fraction (Eqs. 5 and 10), the velocity profile on
an infinite bed (Eq. 11) and in a slowly rotating drum (Eq. 16), the velocity
gradient (Eq. 12), the flowing-layer thickness (Eq. 17) and the flow angle
(Eq. 14), together with the driving term F of Eq. 6.

Units are those of the paper: lengths in grain diameters d, times in
sqrt(d/g), velocities in sqrt(g d), stresses in rho_0 g d and rotation rates
in sqrt(g/d). Angles are in radians. The depth z is 0 at the free surface and
negative into the bed; e_x is tangent to the surface and points downhill, so
the velocity of the flowing layer is positive.

Numerical care
--------------
Every exponential that the paper writes as a product, such as
``exp(2R/lam) * exp(2z/lam)``, is evaluated as one exponent of a quantity
that is never positive, so nothing overflows for R/lam up to 1e3 and more;
``1 - exp(-x)`` is ``-expm1(-x)``; and the integrals of the full profile,
which cancel to third order when the flowing layer is thinner than lam, are
summed from their Taylor series there.
"""

import math

import numpy as np
from scipy.optimize import brentq

from model._validate import check_array, check_depth, check_drum, check_form, check_scalar
from model.errors import ParameterError

__all__ = [
    "creep_decay_length",
    "driving_force",
    "finite_lambda_thickness",
    "flow_angle",
    "flowing_layer_thickness",
    "shear_rate",
    "velocity_profile",
    "viscous_stress_profile",
    "volume_fraction_profile",
]

#: Below this value of t = R/lam (or -z/lam) the integrals of the full profile
#: are summed from their Taylor series instead of the closed forms, which lose
#: about 3 eps / t**2 (G) and 8 eps / t**4 (K) of relative accuracy.
_SERIES_T = 0.5
_SERIES_TERMS = 24


def _series_coefficients():
    """Power-series coefficients of G(t) and K(t) (index = power of t).

    (1 - exp(-t))**2 = sum_{n>=2} (-1)**n (2**n - 2) t**n / n!, so
    G(t) = int_0^t (1 - e^-s)^2 ds   = sum (-1)^n (2^n - 2) t^(n+1) / (n+1)!
    K(t) = int_0^t s (1 - e^-s)^2 ds = sum (-1)^n (2^n - 2) t^(n+2) / (n! (n+2)).
    """
    g = np.zeros(_SERIES_TERMS + 3)
    k = np.zeros(_SERIES_TERMS + 4)
    for n in range(2, _SERIES_TERMS + 2):
        c = (-1.0) ** n * (2.0**n - 2.0)
        g[n + 1] = c / math.factorial(n + 1)
        k[n + 2] = c / (math.factorial(n) * (n + 2))
    return g, k


_G_COEF, _K_COEF = _series_coefficients()


def _G(t):
    """G(t) = int_0^t (1 - exp(-s))**2 ds for t >= 0, accurate for all t."""
    t = np.asarray(t, dtype=np.float64)
    small = t < _SERIES_T
    ts = np.where(small, t, 0.0)
    tl = np.where(small, 1.0, t)
    series = np.polynomial.polynomial.polyval(ts, _G_COEF)
    closed = tl + 2.0 * np.expm1(-tl) - 0.5 * np.expm1(-2.0 * tl)
    return np.where(small, series, closed)


def _K(t):
    """K(t) = int_0^t s (1 - exp(-s))**2 ds for t >= 0, accurate for all t."""
    t = float(t)
    if t < _SERIES_T:
        return float(np.polynomial.polynomial.polyval(t, _K_COEF))
    return 0.5 * t * t - 1.75 + 2.0 * (1.0 + t) * math.exp(-t) - 0.25 * (1.0 + 2.0 * t) * math.exp(-2.0 * t)


def _one_minus_exp(x):
    """1 - exp(-x) for x >= 0 without cancellation."""
    return -np.expm1(-x)


def _out(arr):
    """Return a 0-d result as a Python float and anything else as an ndarray."""
    arr = np.asarray(arr, dtype=np.float64)
    return float(arr) if arr.ndim == 0 else arr


def _check_layer(lam, R):
    lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    R = check_scalar("R", R, ge=0.0, unit="grain diameters")
    return lam, R


def driving_force(theta1, *, theta2, form="exact"):
    r"""Driving term F(theta1, theta2) of Eq. 6.

    Parameters
    ----------
    theta1 : float
        Flow angle (or Phi_M in Eqs. 7-12), in radians, in (0, pi/2).
    theta2 : float
        Friction angle, in radians, in (0, pi/2); Phi_m in Eqs. 7-12.
    form : {"exact", "linearised"}
        ``"exact"`` is F = cos(theta1) (tan(theta1) - tan(theta2));
        ``"linearised"`` is the paper's expansion about Phi_M,
        F ~= (theta1 - theta2) / cos(theta1).

    Returns
    -------
    float
        F, dimensionless.

    Raises
    ------
    ValueError
        If an angle is outside (0, pi/2) or `form` is unknown.

    Notes
    -----
    Eq. 6 reads d sigma^v/dz - sigma^v/lambda = -nu_c F(theta, Phi). The
    paper uses the linearised form.

    Examples
    --------
    >>> from math import radians
    >>> round(driving_force(radians(27.5), theta2=radians(10.0)), 4)
    0.3053
    """
    theta1 = check_scalar("theta1", theta1, gt=0.0, lt=math.pi / 2, unit="radians")
    theta2 = check_scalar("theta2", theta2, gt=0.0, lt=math.pi / 2, unit="radians")
    if form == "exact":
        return math.cos(theta1) * (math.tan(theta1) - math.tan(theta2))
    if form == "linearised":
        return (theta1 - theta2) / math.cos(theta1)
    msg = f"form={form!r} must be 'exact' or 'linearised'"
    raise ParameterError(msg)


def _stress_shape(z, lam, R):
    """sigma^v / (nu_c lam F): 1 - exp(z/lam) above -R, continuous exponential below."""
    flowing = z >= -R
    zf = np.where(flowing, z, 0.0)
    zs = np.where(flowing, -R, z)
    above = _one_minus_exp(-zf / lam)
    below = _one_minus_exp(R / lam) * np.exp((zs + R) / lam)
    return np.where(flowing, above, below)


def viscous_stress_profile(z, *, lam, R, F, nu_c=0.64):
    r"""Viscous shear stress sigma^v(z) on an infinite bed (Eq. 8).

    Parameters
    ----------
    z : array_like
        Depth below the free surface, in grain diameters (z <= 0).
    lam : float
        Screening length lambda of Eq. 6, in grain diameters (> 0).
    R : float
        Flowing-layer thickness, in grain diameters (>= 0).
    F : float
        Driving term F(Phi_M, Phi_m) of Eq. 6 (>= 0), see :func:`driving_force`.
    nu_c : float, default 0.64
        Random close packing volume fraction nu*_c, in (0, 1].

    Returns
    -------
    float or ndarray
        sigma^v(z) in units of rho_0 g d, same shape as `z` (a float for scalar z).

    Raises
    ------
    ValueError
        If a parameter is out of range or `z` holds NaN, inf or positive values.

    Notes
    -----
    Eq. 8, with sigma^v(0) = 0 and sigma^v continuous at z = -R:

    .. math::

        \sigma^v = \nu_c \lambda F (1 - e^{z/\lambda}),\quad -R \le z \le 0;\qquad
        \sigma^v = \nu_c \lambda F (1 - e^{-R/\lambda}) e^{(z+R)/\lambda},\quad z < -R.

    The paper writes the second line as (e^{R/lambda} - 1) e^{z/lambda}; the
    form above is the same number with a non-positive exponent.

    Examples
    --------
    >>> round(viscous_stress_profile(-10.0, lam=1.0, R=5.0, F=0.3, nu_c=0.64), 6)
    0.001285
    """
    lam, R = _check_layer(lam, R)
    F = check_scalar("F", F, ge=0.0)
    nu_c = check_scalar("nu_c", nu_c, gt=0.0, le=1.0)
    z = check_depth(z)
    return _out(nu_c * lam * F * _stress_shape(z, lam, R))


def volume_fraction_profile(z, *, lam, zeta, R, F, phi_M, nu_c=0.64):
    r"""Volume fraction nu(z) on an infinite bed (Eq. 5 with Eq. 8's stress).

    Parameters
    ----------
    z : array_like
        Depth below the free surface, in grain diameters (z <= 0).
    lam : float
        Screening length lambda, in grain diameters (> 0).
    zeta : float
        Correlation length zeta of the chain network, in grain diameters
        (>= lam, since lambda = zeta / (1 + alpha_0 tan^2 Phi_M) with alpha_0 >= 0).
    R : float
        Flowing-layer thickness, in grain diameters (>= 0).
    F : float
        Driving term F(Phi_M, Phi_m) (>= 0).
    phi_M : float
        Maximum internal friction angle (angle of repose), in radians, in (0, pi/2).
    nu_c : float, default 0.64
        Random close packing volume fraction nu*_c, in (0, 1].

    Returns
    -------
    float or ndarray
        nu(z), dimensionless, same shape as `z` (a float for scalar z).

    Raises
    ------
    ValueError
        If a parameter is out of range or `z` holds NaN, inf or positive values.

    Notes
    -----
    Eq. 5 is nu = nu_c - alpha_0 tan(Phi) sigma^v / (zeta cos theta). With
    theta ~ Phi ~ Phi_M and alpha_0 = (zeta/lambda - 1) / tan^2 Phi_M (the
    definition of lambda under Eq. 6) the coefficient is
    (1 - lambda/zeta) / (lambda sin Phi_M), and with Eq. 8's stress

    .. math::

        \nu(z) = \nu_c \left[1 - \left(1 - \frac{\lambda}{\zeta}\right)
        \frac{F}{\sin\Phi_M}\, s(z)\right],

    where s = 1 - e^{z/lambda} in the flowing layer and
    s = (1 - e^{-R/lambda}) e^{(z+R)/lambda} below it. For lambda << R and
    z < -lambda this is Eq. 10: two constant values joined by an exponential
    of length lambda. As in Eq. 10, Phi_M is used in both phases.

    Examples
    --------
    >>> from math import radians
    >>> nu = volume_fraction_profile([-30.0, -5.0], lam=1.0, zeta=2.0, R=10.0, F=0.32, phi_M=radians(27.5))
    >>> nu.round(4).tolist()
    [0.64, 0.4197]
    """
    lam, R = _check_layer(lam, R)
    zeta = check_scalar("zeta", zeta, gt=0.0, unit="grain diameters")
    if zeta < lam:
        msg = f"zeta={zeta!r} must be >= lam={lam!r} (alpha_0 >= 0 in lambda = zeta/(1 + alpha_0 tan^2 Phi_M))"
        raise ParameterError(msg)
    F = check_scalar("F", F, ge=0.0)
    phi_M = check_scalar("phi_M", phi_M, gt=0.0, lt=math.pi / 2, unit="radians")
    nu_c = check_scalar("nu_c", nu_c, gt=0.0, le=1.0)
    z = check_depth(z)
    coefficient = (1.0 - lam / zeta) * F / math.sin(phi_M)
    return _out(nu_c * (1.0 - coefficient * _stress_shape(z, lam, R)))


def shear_rate(*, F, lam, zeta, phi_M, eta0, nu_c=0.64, alpha=1.0, beta=1.0):
    r"""Velocity gradient gamma0 of the flowing layer (Eq. 12).

    Parameters
    ----------
    F : float
        Driving term F(Phi_M, Phi_m) (>= 0).
    lam : float
        Screening length lambda, in grain diameters (> 0).
    zeta : float
        Correlation length zeta, in grain diameters (>= lam).
    phi_M : float
        Maximum internal friction angle, in radians, in (0, pi/2).
    eta0 : float
        Viscosity prefactor eta_0 of Eq. 4 (> 0), dimensionless (stress
        rho_0 g d, time sqrt(d/g)).
    nu_c : float, default 0.64
        Random close packing volume fraction, in (0, 1].
    alpha, beta : float, default 1.0
        Exponents of the generic viscous law of section 3,
        sigma^v = eta_0 (dv/dz)^alpha / (nu_c - nu)^beta (alpha > 0, beta >= 0).
        alpha = beta = 1 is Eq. 4.

    Returns
    -------
    float
        gamma0, in sqrt(g/d).

    Raises
    ------
    ValueError
        If a parameter is out of range.

    Notes
    -----
    Eq. 12 (alpha = beta = 1):

    .. math::

        \dot\gamma_0 = \frac{\nu_c^2}{\eta_0}\frac{F^2}{\sin\Phi_M}\lambda\left(1-\frac{\lambda}{\zeta}\right).

    For the generic law, end of section 3:

    .. math::

        \dot\gamma_0 = \left\{\frac{\nu_c^{\beta+1} F^{\beta+1} \lambda (1-\lambda/\zeta)^\beta}
        {\eta_0 \sin^\beta\Phi_M}\right\}^{1/\alpha},

    and the decay length of the creep becomes alpha lambda / (beta + 1), see
    :func:`creep_decay_length`.

    Examples
    --------
    >>> from math import radians
    >>> round(shear_rate(F=0.32, lam=1.0, zeta=2.0, phi_M=radians(27.5), eta0=0.01), 3)
    4.542
    """
    F = check_scalar("F", F, ge=0.0)
    lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    zeta = check_scalar("zeta", zeta, gt=0.0, unit="grain diameters")
    if zeta < lam:
        msg = f"zeta={zeta!r} must be >= lam={lam!r}"
        raise ParameterError(msg)
    phi_M = check_scalar("phi_M", phi_M, gt=0.0, lt=math.pi / 2, unit="radians")
    eta0 = check_scalar("eta0", eta0, gt=0.0)
    nu_c = check_scalar("nu_c", nu_c, gt=0.0, le=1.0)
    alpha = check_scalar("alpha", alpha, gt=0.0)
    beta = check_scalar("beta", beta, ge=0.0)
    base = nu_c ** (beta + 1.0) * F ** (beta + 1.0) * lam * (1.0 - lam / zeta) ** beta
    base /= eta0 * math.sin(phi_M) ** beta
    return base ** (1.0 / alpha)


def creep_decay_length(lam, *, alpha=1.0, beta=1.0):
    r"""Decay length of the creep velocity in the static phase (Eq. 11, section 3).

    Parameters
    ----------
    lam : float
        Screening length lambda, in grain diameters (> 0).
    alpha, beta : float, default 1.0
        Exponents of the generic viscous law (alpha > 0, beta >= 0).

    Returns
    -------
    float
        alpha lambda / (beta + 1), in grain diameters; lambda / 2 for Eq. 4.

    Notes
    -----
    In the static phase dv/dz = gamma0 s^((beta+1)/alpha) with s ~ e^{z/lambda},
    so v ~ exp(z (beta+1) / (alpha lambda)): Eq. 11's e^{2z/lambda} for
    alpha = beta = 1.

    Examples
    --------
    >>> creep_decay_length(3.62)
    1.81
    """
    lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    alpha = check_scalar("alpha", alpha, gt=0.0)
    beta = check_scalar("beta", beta, ge=0.0)
    return alpha * lam / (beta + 1.0)


def velocity_shape(z, lam, R, form):
    r"""The velocity profile per unit shear rate, v / gamma0, without the drum term (Eq. 11 or its full form).

    Unchecked, for the fits' inner loops: :func:`velocity_profile` is the
    checked form.

    Parameters
    ----------
    z, lam, R : array_like
        Depth (d, z <= 0), screening length and layer thickness (d), already
        checked and broadcast against each other, so that a grid of
        (lam, R) is evaluated at once.
    form : {"asymptotic", "full"}

    Returns
    -------
    ndarray
        v / gamma0, in grain diameters.
    """
    z, lam, R = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (z, lam, R)))
    flowing = z >= -R
    zf = np.where(flowing, z, -R)  # flowing-layer branch, clamped into [-R, 0]
    zs = np.where(flowing, -R, z)  # static branch, clamped into (-inf, -R]
    static_exp = np.exp(2.0 * (zs + R) / lam)  # one exponent, never positive
    if form == "asymptotic":
        static = 0.5 * lam * static_exp
        flow = zf + R + 0.5 * lam
        return np.where(flowing, flow, static)
    a = _one_minus_exp(R / lam)
    top = 0.5 * lam * a * a
    static = top * static_exp
    t0 = R / lam
    thin = t0 < _SERIES_T
    # thin layer (R < lam/2): difference of G summed from its series; thick layer: expm1 form in w = (z+R)/lam
    series = lam * (_G(np.where(thin, t0, 0.0)) - _G(np.where(thin, -zf / lam, 0.0)))
    w = np.where(thin, 0.0, (zf + R) / lam)
    e1 = np.exp(np.where(thin, 0.0, zf / lam))
    closed = lam * (w + 2.0 * e1 * np.expm1(-w) - 0.5 * e1 * e1 * np.expm1(-2.0 * w))
    flow = top + np.where(thin, series, closed)
    return np.where(flowing, flow, static)


def drum_rotation_term(z, omega, H):
    r"""The solid-rotation term of Eq. 16, -Omega (z^2 + H^2) / (2H).

    What the lab-frame velocity of a drum adds to Eq. 11 (Eq. 16).

    Parameters
    ----------
    z : array_like
        Depth below the free surface, in grain diameters.
    omega : float
        Drum rotation rate, in sqrt(g/d).
    H : float
        Drum radius, in grain diameters.

    Returns
    -------
    ndarray or float
        The term, in sqrt(g d).

    Examples
    --------
    >>> drum_rotation_term(0.0, 0.01, 20.0)
    -0.1
    """
    return -omega * (z * z + H * H) / (2.0 * H)


def velocity_profile(z, *, gamma0, lam, R, omega=0.0, H=None, form="asymptotic"):
    r"""Streamwise velocity v_x(z): Eq. 11 on an infinite bed, Eq. 16 in a drum.

    Parameters
    ----------
    z : array_like
        Depth below the free surface, in grain diameters (z <= 0; z >= -H in a drum).
    gamma0 : float
        Velocity gradient of the flowing layer (Eq. 12), in sqrt(g/d) (>= 0).
    lam : float
        Screening length lambda, in grain diameters (> 0).
    R : float
        Flowing-layer thickness, in grain diameters (>= 0, < H in a drum).
    omega : float, default 0.0
        Drum rotation rate Omega, in sqrt(g/d) (>= 0). 0 gives Eq. 11; > 0
        adds Eq. 16's solid-rotation term and needs `H`.
    H : float, optional
        Drum radius, in grain diameters (> R). Required when ``omega > 0``.
    form : {"asymptotic", "full"}
        ``"asymptotic"`` is the paper's Eq. 11 (lambda << R); ``"full"`` is
        Eqs. 4, 5 and 8 integrated without that step (see Notes).

    Returns
    -------
    float or ndarray
        v_x(z) in sqrt(g d), same shape as `z` (a float for scalar z);
        positive (downhill) in the flowing layer.

    Raises
    ------
    ValueError
        If ``lam <= 0``, ``gamma0 < 0``, ``R < 0``, ``omega < 0``, ``H <= R``,
        `H` is missing with ``omega > 0``, `form` is unknown, or `z` holds NaN,
        inf, values > 0 or values < -H.

    Notes
    -----
    **Eq. 11** (asymptotic, omega = 0):

    .. math::

        v = \frac{\lambda}{2}\dot\gamma_0 e^{2(z+R)/\lambda},\quad z < -R;\qquad
        v = \dot\gamma_0 (z + R + \lambda/2),\quad -R \le z \le 0.

    The paper states the linear branch for -R <= z <= -lambda; it is evaluated
    here up to the surface.

    **Full form.** Eq. 4 gives dv/dz = sigma^v (nu_c - nu) / eta_0 and Eq. 5
    gives nu_c - nu = (1 - lambda/zeta) sigma^v / (lambda sin Phi_M), so
    dv/dz = (1 - lambda/zeta) sigma^v^2 / (eta_0 lambda sin Phi_M). With Eq. 8,
    sigma^v = nu_c lambda F s(z), this is dv/dz = gamma0 s(z)^2 with gamma0
    of Eq. 12 and, writing a = 1 - e^{-R/lambda},

    - s = a e^{(z+R)/lambda} for z < -R: integrating from v(-inf) = 0,
      v = gamma0 (lambda/2) a^2 e^{2(z+R)/lambda};
    - s = 1 - e^{z/lambda} for -R <= z <= 0: (1 - e^{y/lambda})^2 =
      1 - 2 e^{y/lambda} + e^{2y/lambda} integrated from -R, and continuity at
      -R, give v = gamma0 (lambda/2) a^2 + gamma0 [(z + R)
      - 2 lambda (e^{z/lambda} - e^{-R/lambda})
      + (lambda/2) (e^{2z/lambda} - e^{-2R/lambda})].

    This checks the form stated in issue 4. For R/lambda -> inf, a -> 1 and,
    for z << -lambda, the flowing branch tends to gamma0 (z + R + lambda/2):
    Eq. 11. Their exact difference in the flowing layer is
    gamma0 lambda (e^{-R/lambda} - 2 e^{z/lambda} + e^{2z/lambda}/2), so the
    two forms differ by at most 1.5 gamma0 lambda, near the surface. The
    velocity is continuous and has a continuous slope at z = -R in both forms,
    and is non-decreasing in z.

    **Eq. 16** (omega > 0) adds the solid rotation, -Omega (z^2 + H^2) / (2H),
    to either form.

    Numerically, the flowing branch of the full form is evaluated as
    (z + R) + 2 lambda e^{z/lambda} expm1(-(z+R)/lambda)
    - (lambda/2) e^{2z/lambda} expm1(-2(z+R)/lambda), and, when R < lambda/2,
    as lambda (G(R/lambda) - G(-z/lambda)) with G(t) = int_0^t (1 - e^{-s})^2 ds
    summed from its Taylor series, because the closed form cancels to third
    order there.

    Examples
    --------
    >>> velocity_profile([-10.0, -5.0, 0.0], gamma0=0.5, lam=2.0, R=5.0).round(6).tolist()
    [0.003369, 0.5, 3.0]
    """
    form = check_form(form)
    gamma0 = check_scalar("gamma0", gamma0, ge=0.0, unit="sqrt(g/d)")
    lam, R = _check_layer(lam, R)
    omega, H = check_drum(omega, H, R)
    z = check_depth(z, H=H)
    v = gamma0 * velocity_shape(z, lam, R, form)
    if omega > 0.0:
        v = v + drum_rotation_term(z, omega, H)
    return _out(v)


def _flux_shape(R, lam, H, form):
    """int_{-H}^{0} v dz / gamma0 for the profile without drum term."""
    t0 = R / lam
    tail = -np.expm1(-2.0 * (H - R) / lam)  # 1 - exp(-2(H-R)/lam)
    if form == "asymptotic":
        return 0.25 * lam * lam * tail + 0.5 * R * R + 0.5 * lam * R
    a = float(_one_minus_exp(t0))
    return lam * lam * (0.25 * a * a * tail + 0.5 * a * a * t0 + _K(t0))


def flowing_layer_thickness(*, H, omega, gamma0, lam=None, form="asymptotic"):
    r"""Flowing-layer thickness R in a half-filled drum (Eq. 17).

    Parameters
    ----------
    H : float
        Drum radius, in grain diameters (> 0).
    omega : float
        Drum rotation rate Omega, in sqrt(g/d) (>= 0).
    gamma0 : float
        Velocity gradient of the flowing layer, in sqrt(g/d) (> 0).
    lam : float, optional
        Screening length lambda, in grain diameters (> 0); required for
        ``form="full"``.
    form : {"asymptotic", "full"}
        ``"asymptotic"`` is Eq. 17, R = H (4 Omega / (3 gamma0))^(1/2).
        ``"full"`` is the root in (0, H) of the flux condition
        Q = int_{-H}^{0} v_x dz = 0 with the full profile of
        :func:`velocity_profile` plus Eq. 16's rotation term.

    Returns
    -------
    float
        R, in grain diameters (0 when ``omega == 0``).

    Raises
    ------
    ValueError
        If a parameter is out of range, `lam` is missing for the full form, or
        no flowing layer thinner than the drum satisfies the flux condition
        (omega too large for this gamma0).

    Notes
    -----
    The rotation term integrates to int_{-H}^0 -Omega (z^2 + H^2)/(2H) dz
    = -2 Omega H^2 / 3. The shear part of Eq. 16 integrates to
    gamma0 R^2 / 2 when lambda << R << H, which gives Eq. 17:

    .. math::

        R \simeq H \left(\frac{4\Omega}{3\dot\gamma_0}\right)^{1/2}.

    For the full form the shear flux is, with t = R/lambda and
    a = 1 - e^{-t}, gamma0 lambda^2 [a^2 (1 - e^{-2(H-R)/lambda})/4 + a^2 t/2
    + K(t)], K(t) = int_0^t s (1 - e^{-s})^2 ds. It tends to gamma0 R^2/2 for
    R >> lambda, and to gamma0 R^2/4 (the creep alone) for R << lambda, so the
    full-form R exceeds Eq. 17's at small Omega, by up to sqrt(2).

    Examples
    --------
    >>> round(flowing_layer_thickness(H=75.0, omega=0.002, gamma0=0.63), 4)
    4.8795
    """
    form = check_form(form)
    H = check_scalar("H", H, gt=0.0, unit="grain diameters")
    omega = check_scalar("omega", omega, ge=0.0, unit="sqrt(g/d)")
    gamma0 = check_scalar("gamma0", gamma0, gt=0.0, unit="sqrt(g/d)")
    if form == "full":
        if lam is None:
            msg = "lam is required for form='full' (the flux of the full profile depends on lambda)"
            raise ParameterError(msg)
        lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    elif lam is not None:
        lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    if omega == 0.0:
        return 0.0
    if form == "asymptotic":
        R = H * math.sqrt(4.0 * omega / (3.0 * gamma0))
        if not R < H:
            msg = f"omega={omega!r} is too large for gamma0={gamma0!r}: Eq. 17 gives R={R!r} >= H={H!r}"
            raise ParameterError(msg)
        return R
    target = 2.0 * omega * H * H / (3.0 * gamma0)

    def excess(r):
        return _flux_shape(r, lam, H, "full") - target

    if excess(H) <= 0.0:
        msg = f"omega={omega!r} is too large for gamma0={gamma0!r}: no flowing layer with R < H={H!r} carries the flux"
        raise ParameterError(msg)
    # The root lies between the R >> lam and R << lam limits (sqrt(2) apart); bracket it geometrically.
    hi = min(H, 2.0 * H * math.sqrt(8.0 * omega / (3.0 * gamma0)))
    lo = 0.25 * H * math.sqrt(4.0 * omega / (3.0 * gamma0))
    while excess(lo) > 0.0:
        lo *= 0.25
    while excess(hi) < 0.0:
        hi = min(H, 2.0 * hi)
    return brentq(excess, lo, hi, xtol=1e-300, rtol=4.0 * np.finfo(float).eps, maxiter=400)


def finite_lambda_thickness(R_17, lam):
    r"""R from the flux condition Q = 0 with the Eq. 11 profile, without the lambda << R step.

    The Eq. 11 profile (linear above -R, creeping with decay length lambda/2
    below it) carries the shear flux gamma0 (R^2 + lambda R + lambda^2/2) / 2
    in a deep drum (H - R >> lambda). Setting it equal to the flux the
    rotation carries back, gamma0 R_17^2 / 2 with R_17 Eq. 17's leading
    order, gives

    .. math::

        R^2 + \lambda R + \lambda^2/2 = R_{17}^2, \qquad
        R = \frac{-\lambda + \sqrt{4 R_{17}^2 - \lambda^2}}{2},

    which tends to R_17 - lambda/2 for R_17 >> lambda.

    Parameters
    ----------
    R_17 : float
        Eq. 17's leading order, H (4 Omega / 3 gamma0)^(1/2), in grain diameters (> 0).
    lam : float
        The screening length lambda, in grain diameters (> 0).

    Returns
    -------
    float
        R, in grain diameters.

    Raises
    ------
    ParameterError
        If a parameter is out of range, or R_17 <= lambda / sqrt(2), where the
        creep alone carries more than the whole flux and no R > 0 satisfies it.

    Examples
    --------
    At R_17 = 10 d and lambda = 2 d, R = (-2 + sqrt(396)) / 2:

    >>> round(finite_lambda_thickness(10.0, 2.0), 4)
    8.9499
    >>> R = finite_lambda_thickness(10.0, 2.0)
    >>> round(R * R + 2.0 * R + 2.0, 9)
    100.0
    """
    R_17 = check_scalar("R_17", R_17, gt=0.0, unit="grain diameters")
    lam = check_scalar("lam", lam, gt=0.0, unit="grain diameters")
    if not R_17 > lam / math.sqrt(2.0):
        msg = (f"R_17={R_17!r} <= lambda/sqrt(2) = {lam / math.sqrt(2.0)!r}: the creep alone carries the flux,"
               " so no flowing layer satisfies R^2 + lambda R + lambda^2/2 = R_17^2")
        raise ParameterError(msg)
    return 0.5 * (-lam + math.sqrt(4.0 * R_17 * R_17 - lam * lam))


def flow_angle(omega, *, phi_M, p):
    r"""Mean flow angle theta as a function of the rotation rate (Eq. 14).

    Parameters
    ----------
    omega : float or array_like
        Drum rotation rate Omega, in sqrt(g/d) (>= 0).
    phi_M : float
        Angle of repose Phi_M, in radians, in (0, pi/2).
    p : float
        Slope of Eq. 14, in radians per sqrt(g/d) (>= 0).

    Returns
    -------
    float or ndarray
        theta, in radians.

    Raises
    ------
    ValueError
        If a parameter is out of range or `omega` holds NaN, inf or negative values.

    Notes
    -----
    Eq. 14: theta = Phi_M + p Omega, with
    p = eta_nu(nu_c) cos(Phi_M) |f'(-H)| / nu_c, to first order in Omega.

    Examples
    --------
    >>> from math import radians
    >>> round(flow_angle(0.002, phi_M=radians(27.5), p=32.6), 5)
    0.54517
    """
    phi_M = check_scalar("phi_M", phi_M, gt=0.0, lt=math.pi / 2, unit="radians")
    p = check_scalar("p", p, ge=0.0, unit="radians per sqrt(g/d)")
    omega = check_array("omega", omega)
    if omega.size and omega.min() < 0.0:
        msg = f"omega contains {float(omega.min())!r} < 0; the rotation rate is >= 0 (sqrt(g/d))"
        raise ParameterError(msg)
    return _out(phi_M + p * omega)
