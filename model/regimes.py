r"""The two regimes of a measured profile, fitted without the model's equations.

This module owns the model-free half of a profile fit: a log-linear fit of the
creep in the static phase (the model says its decay length is lambda/2) and a
straight-line fit of the flowing layer (the model says its slope is gamma0),
and the tests that decide that a regime is absent: "no flowing layer", "no
exponential regime", or both for a profile that is noise only.

The boundary between the phases is the R of the model fit, with a margin of
min(lambda/2, R/4) on either side; everything else here uses only the data and their
error bars.
"""

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from drumflow_base.stats import birge_scale, birge_variance, weighted_line

__all__ = [
    "ExponentialRegime",
    "LinearRegime",
    "Regimes",
    "classify_regimes",
    "fit_exponential_regime",
    "fit_linear_regime",
    "resolved_depths",
]

#: A point is above the noise when v > SIGNIFICANCE * v_err.
SIGNIFICANCE = 3.0
#: Fewest points for a line (2 parameters and one degree of freedom).
MIN_LINEAR_POINTS = 3
#: Fewest points above the noise for the creep fit.
MIN_EXPONENTIAL_POINTS = 4
#: The creep must span at least this many decades of v.
MIN_DECADES = 1.0
#: A two-phase fit must beat a one-phase alternative by this much chi^2
#: (in units of the reduced chi^2 when that exceeds 1): 3 sigma for one parameter.
DELTA_CHI2 = 9.0


@dataclass(frozen=True)
class ExponentialRegime:
    """Log-linear fit v = A exp(z / decay_length) of the creep below z = -R - margin (see classify_regimes).

    Attributes
    ----------
    decay_length, decay_length_err : float
        Decay length of v and its standard error, in grain diameters. The model
        says lambda / 2 (Eq. 11).
    r2 : float
        Squared correlation of ln v and z over the points used.
    z_min, z_max : float
        Depth range of the points used, in grain diameters.
    decades : float
        Decades of v that the fitted exponential spans over [z_min, z_max].
    n_points : int
        Number of points used (those above the noise).
    """

    decay_length: float
    decay_length_err: float
    r2: float
    z_min: float
    z_max: float
    decades: float
    n_points: int


@dataclass(frozen=True)
class LinearRegime:
    """Straight-line fit v = intercept + slope z of the flowing layer above z = -R + margin (see classify_regimes).

    Attributes
    ----------
    slope, slope_err : float
        Velocity gradient and its standard error, in sqrt(g/d). The model says
        gamma0 (Eq. 11).
    intercept : float
        Velocity extrapolated to z = 0, in sqrt(g d).
    r2 : float
        Squared correlation of v and z over the points used.
    z_min, z_max : float
        Depth range of the points used, in grain diameters.
    n_points : int
        Number of points used.
    """

    slope: float
    slope_err: float
    intercept: float
    r2: float
    z_min: float
    z_max: float
    n_points: int


@dataclass(frozen=True)
class Regimes:
    """The regimes found in a profile; a regime not found is ``None`` with a reason."""

    exponential: ExponentialRegime | None
    exponential_reason: str | None
    linear: LinearRegime | None
    linear_reason: str | None

    def to_dict(self):
        """JSON-ready layout: ``exponential``, ``exponential_reason``, ``linear``, ``linear_reason``."""
        return {
            "exponential": None if self.exponential is None else asdict(self.exponential),
            "exponential_reason": self.exponential_reason,
            "linear": None if self.linear is None else asdict(self.linear),
            "linear_reason": self.linear_reason,
        }


def _r2(x, y):
    if np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
        return 0.0
    return float(np.corrcoef(x, y)[0, 1] ** 2)


def fit_exponential_regime(z, v, v_err, *, z_top):
    """Fit the creep: a weighted log-linear fit of the points below `z_top` that rise above the noise.

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n,)
        Depths (d), velocities and their errors (sqrt(g d)); v without any
        drum term.
    z_top : float
        Upper end of the creep fit (-R - margin in a profile fit), in grain diameters.

    Returns
    -------
    regime : ExponentialRegime or None
    reason : str or None
        Why no regime was found, starting with "exponential regime not found".

    Notes
    -----
    ln v is fitted with weights (v / v_err)^2, the first-order error of ln v,
    so that every decade of the creep counts by its signal-to-noise ratio and
    points at or below the noise floor (including v <= 0) are left out. The
    error of the decay length is widened by sqrt(chi2_red) when the scatter
    exceeds the error bars.
    """
    use = (z < z_top) & (v > SIGNIFICANCE * v_err)
    n = int(use.sum())
    if n < MIN_EXPONENTIAL_POINTS:
        return None, (
            f"exponential regime not found: only {n} point(s) below z={z_top:.4g} rise above "
            f"{SIGNIFICANCE:g} sigma (need {MIN_EXPONENTIAL_POINTS})"
        )
    zu, vu, eu = z[use], v[use], v_err[use]
    coef, cov, chi2, dof = weighted_line(zu, np.log(vu), eu / vu)
    k = float(coef[1])
    if not k > 0.0:
        return None, f"exponential regime not found: v does not decrease with depth below z={z_top:.4g}"
    k_err = math.sqrt(cov[1, 1]) * birge_scale(chi2, dof)
    decay = 1.0 / k
    z_min, z_max = float(zu.min()), float(zu.max())
    decades = (z_max - z_min) * k / math.log(10.0)
    if decades < MIN_DECADES:
        return None, (
            f"exponential regime not found: the creep below z={z_top:.4g} spans only {decades:.2f} "
            f"decade(s) of v (need {MIN_DECADES:g})"
        )
    regime = ExponentialRegime(
        decay_length=decay,
        decay_length_err=k_err / k**2,
        r2=_r2(zu, np.log(vu)),
        z_min=z_min,
        z_max=z_max,
        decades=decades,
        n_points=n,
    )
    return regime, None


def fit_linear_regime(z, v, v_err, *, z_bottom):
    """Fit the flowing layer: a weighted straight line through the points above `z_bottom`.

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n,)
        Depths (d), velocities and their errors (sqrt(g d)); v without any
        drum term.
    z_bottom : float
        Lower end of the line fit (-R + margin in a profile fit), in grain diameters.

    Returns
    -------
    regime : LinearRegime or None
    reason : str or None
        Why no regime was found, starting with "linear regime not found".
    """
    use = z >= z_bottom
    n = int(use.sum())
    if n < MIN_LINEAR_POINTS:
        return None, (
            f"linear regime not found: only {n} point(s) lie above z={z_bottom:.4g} (need {MIN_LINEAR_POINTS})"
        )
    zu, vu, eu = z[use], v[use], v_err[use]
    coef, cov, chi2, dof = weighted_line(zu, vu, eu)
    a, b = float(coef[0]), float(coef[1])
    b_err = math.sqrt(cov[1, 1]) * birge_scale(chi2, dof)
    if not b > SIGNIFICANCE * b_err:
        return None, (
            f"linear regime not found: the slope above z={z_bottom:.4g} is {b:.3g} +- {b_err:.2g}, "
            f"not {SIGNIFICANCE:g} sigma above zero"
        )
    regime = LinearRegime(
        slope=b,
        slope_err=b_err,
        intercept=a,
        r2=_r2(zu, vu),
        z_min=float(zu.min()),
        z_max=float(zu.max()),
        n_points=n,
    )
    return regime, None


def _single_exponential_chi2(z, v, v_err):
    """Best chi^2 of v = A exp(z / ell) over the whole profile (A >= 0 profiled out)."""
    w = 1.0 / v_err**2
    span = max(float(np.ptp(z)), 1e-6)

    def chi2(log_ell):
        f = np.exp(z / math.exp(log_ell) - z.max() / math.exp(log_ell))
        den = float(np.sum(w * f * f))
        amp = max(float(np.sum(w * f * v)) / den, 0.0) if den > 0.0 else 0.0
        return float(np.sum(w * (v - amp * f) ** 2))

    grid = np.linspace(math.log(1e-3 * span), math.log(1e3 * span), 121)
    values = [chi2(g) for g in grid]
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    if hi <= lo:
        return values[i]
    best = minimize_scalar(chi2, bounds=(lo, hi), method="bounded", options={"xatol": 1e-8})
    return min(float(best.fun), values[i])


def resolved_depths(z, v, v_err, *, noise_floor):
    """The depths down to which a profile resolves its creep above a noise floor.

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n,)
        Depths (d), velocities and errors (sqrt(g d)), v without drum term.
    noise_floor : float
        Velocity (sqrt(g d)) below which the data do not resolve the creep,
        whatever their statistical errors say: in DEM, what subtracting the
        measured rotation of a bed that is not quite rigid leaves behind.

    Returns
    -------
    mask : ndarray of bool, shape (n,)
        True for the points at or above the first depth, below the velocity
        maximum, where v falls to SIGNIFICANCE times the larger of its error
        and the floor. Deeper points (the floor, and any rise of v next to the
        drum wall, where grains slip against it) are False.

    Examples
    --------
    >>> z = np.array([-6.0, -5.0, -4.0, -3.0, -2.0, -1.0])
    >>> v = np.array([5e-3, 1e-4, 1e-3, 1e-2, 0.1, 0.5])
    >>> resolved_depths(z, v, np.full(6, 1e-5), noise_floor=2e-4).tolist()
    [False, False, True, True, True, True]
    """
    z, v, v_err = (np.asarray(a, dtype=float) for a in (z, v, v_err))
    if not (noise_floor >= 0.0 and math.isfinite(noise_floor)):
        msg = f"noise_floor={noise_floor!r} must be a finite number >= 0 (sqrt(g d))"
        raise ValueError(msg)
    order = np.argsort(z)[::-1]  # from the top down
    peak = int(np.argmax(v[order]))
    threshold = SIGNIFICANCE * np.maximum(v_err[order], noise_floor)
    unresolved = np.flatnonzero(v[order][peak:] <= threshold[peak:])
    mask = np.ones(z.size, dtype=bool)
    if unresolved.size:
        mask[order[peak + unresolved[0]:]] = False
    return mask


def classify_regimes(z, v, v_err, *, R, lam, chi2_model, dof_model):
    """Fit both regimes of a profile and decide whether each phase is there at all.

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n,)
        Depths (d), velocities and errors (sqrt(g d)), v without drum term.
    R : float
        Flowing-layer thickness from the model fit, in grain diameters.
    lam : float
        Screening length from the model fit, in grain diameters. The regimes
        leave out a margin of min(lam/2, R/4) on either side of z = -R (lam/2
        is the model's velocity length; R/4 keeps most of a thin layer): the
        creep is fitted below -R - margin and the layer above -R + margin, so
        that a smooth crossover in real data does not bend either fit.
    chi2_model : float
        chi^2 of the model fit.
    dof_model : int
        Its degrees of freedom.

    Returns
    -------
    regimes : Regimes
    degenerate : str or None
        Why the profile lacks a phase, so that the model's parameters are not
        all determined; None when both phases are there.

    Notes
    -----
    A phase is absent, and the fit degenerate, when it holds too few points
    (fewer than 3 above z = -R; fewer than 4 above 3 sigma below it) or when
    a one-phase description of the whole profile fits as well as the model: a
    single exponential ("no flowing layer") or a straight line ("no
    exponential regime": it flows all the way down). "As well" means a chi^2
    larger by less than :data:`DELTA_CHI2`, in units of the model's reduced
    chi^2 when that exceeds 1. A phase that is there but whose regime fit
    fails its own checks (a slope within 3 sigma of zero, less than a decade
    of creep) leaves that regime ``None`` with a reason, and the parameters
    stand.
    """
    scale = birge_variance(chi2_model, dof_model)
    margin = min(0.5 * lam, 0.25 * R)
    linear, linear_reason = fit_linear_regime(z, v, v_err, z_bottom=-R + margin)
    exponential, exponential_reason = fit_exponential_regime(z, v, v_err, z_top=-R - margin)

    no_flow = None
    n_flow = int(np.sum(z >= -R))
    if n_flow < MIN_LINEAR_POINTS:
        no_flow = f"no flowing layer: only {n_flow} point(s) lie above z=-R={-R:.4g} (need {MIN_LINEAR_POINTS})"
    else:
        delta = (_single_exponential_chi2(z, v, v_err) - chi2_model) / scale
        if delta < DELTA_CHI2:
            no_flow = (
                f"no flowing layer: a single exponential fits the whole profile as well as the two-phase "
                f"model (delta chi2 = {delta:.3g} < {DELTA_CHI2:g})"
            )
    no_creep = None
    n_creep = int(np.sum((z < -R) & (v > SIGNIFICANCE * v_err)))
    if n_creep < MIN_EXPONENTIAL_POINTS:
        no_creep = (
            f"no exponential regime: only {n_creep} point(s) below z=-R={-R:.4g} rise above "
            f"{SIGNIFICANCE:g} sigma (need {MIN_EXPONENTIAL_POINTS})"
        )
    else:
        _, _, chi2_line, _ = weighted_line(z, v, v_err)
        delta = (chi2_line - chi2_model) / scale
        if delta < DELTA_CHI2:
            no_creep = (
                f"no exponential regime: a straight line fits the whole profile as well as the two-phase "
                f"model, it flows all the way down (delta chi2 = {delta:.3g} < {DELTA_CHI2:g})"
            )
    if no_creep is not None and no_flow is None and "all the way down" not in no_creep and (-R - z.min()) < 0.2 * np.ptp(z):
        no_creep += f"; the flowing layer reaches z={-R:.4g}, near the bottom of the data: it flows all the way down"
    if no_flow is not None:
        linear, linear_reason = None, no_flow
    if no_creep is not None:
        exponential, exponential_reason = None, no_creep
    degenerate = "; ".join(r for r in (no_flow, no_creep) if r) or None
    return Regimes(exponential, exponential_reason, linear, linear_reason), degenerate


def noise_only_regimes(n_significant, n_points):
    """The regimes of a profile with (almost) no point above the noise."""
    what = f"noise only ({n_significant} of {n_points} points rise above {SIGNIFICANCE:g} sigma)"
    return Regimes(None, f"no exponential regime: {what}", None, f"no flowing layer: {what}")
