r"""The fit of one velocity profile to the model: gamma0, lambda and R, and its regimes.

This module owns the estimation of gamma0, lambda and R from one velocity
profile (:func:`fit_profile`, Eq. 11 or Eq. 16), and the pieces the joint fit
of a set of profiles (:mod:`model.joint_fit`) shares with it: the check of a
profile (:func:`check_profile`), the bounded solver (:func:`solve_bounded`)
and the covariance from its Jacobian (:func:`jacobian_covariance`).

Method
------
The velocity is fitted by weighted least squares in velocity itself,
r_i = (v_model(z_i) - v_i) / v_err_i, which is the likelihood of Gaussian
errors. This keeps points near or below zero deep in the bed, where the creep
meets the noise floor, and it weights every decade of the creep by its own
signal-to-noise ratio: with DEM error bars that shrink with |v|, a point at
v = 1e-3 counts as much as one at v = 1 when both are known to 3%. A
log-space fit would have to drop the points at or below zero and would be
biased by the log of the noise there; it is used only for the model-free
creep regime (:mod:`model.regimes`), on the points above 3 sigma.

Because v is linear in gamma0, the start is found by a grid over (lambda, R)
with gamma0 solved exactly at each node, then refined by
``scipy.optimize.least_squares`` (trust region, bounds gamma0 >= 0,
lambda > 0, 0 <= R < H) from the best three distinct nodes. The covariance is
(J^T J)^{-1} from the Jacobian at the minimum, widened by max(1, chi2_red)
(the Birge ratio) so that error bars stay honest when the scatter exceeds the
stated errors. Coverage is measured in ``docs/model.md``.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, minimize

from drumflow_base.stats import birge_scale
from model._validate import check_array, check_depth, check_drum, check_form
from model.equations import drum_rotation_term, velocity_shape, velocity_profile
from model.errors import FitError, ParameterError
from model.regimes import SIGNIFICANCE, Regimes, classify_regimes, noise_only_regimes

__all__ = [
    "ProfileFit",
    "fit_profile",
]

#: Fewest points a profile fit accepts (three parameters and three degrees of freedom).
MIN_POINTS = 6
#: Below this ratio of smallest to largest singular value the Jacobian is singular.
_RCOND = 1e-10
#: Lower bound of lambda in every velocity fit, in grain diameters (lambda > 0, and the optimiser needs a closed bound).
LAM_MIN = 1e-6
PARAMETERS = ("gamma0", "lam", "R")


# --- results -------------------------------------------------------------------------


@dataclass(frozen=True)
class ProfileFit:
    """The result of :func:`fit_profile`.

    Attributes
    ----------
    gamma0, gamma0_err : float or None
        Velocity gradient and its standard error, in sqrt(g/d).
    lam, lam_err : float or None
        Screening length and its standard error, in grain diameters.
    R, R_err : float or None
        Flowing-layer thickness and its standard error, in grain diameters.
    covariance : ndarray of shape (3, 3) or None
        Covariance of (gamma0, lam, R), already widened by ``error_scale**2``.
    chi2_red : float or None
        chi^2 per degree of freedom with the errors used.
    dof : int
        Degrees of freedom, n_points - 3.
    n_points : int
        Number of points fitted.
    converged : bool
        The optimiser converged, the covariance is finite and the profile is
        not degenerate.
    degenerate : bool
        A phase is missing (no flowing layer, no exponential regime, or noise
        only), so the model's three parameters are not all determined; the
        parameters are then ``None``.
    reason : str or None
        Why the fit is degenerate or did not converge.
    form : {"asymptotic", "full"}
    omega : float
        Rotation rate of Eq. 16's drum term, 0 for Eq. 11, in sqrt(g/d).
    H : float or None
        Drum radius used with omega, in grain diameters.
    errors : {"given", "estimated"}
        Whether v_err came from the caller or was estimated from the scatter.
    error_scale : float or None
        sqrt(max(1, chi2_red)), the factor the standard errors were widened by.
    regimes : Regimes
        The model-free regime fits (:mod:`model.regimes`).
    """

    gamma0: float | None
    gamma0_err: float | None
    lam: float | None
    lam_err: float | None
    R: float | None
    R_err: float | None
    covariance: np.ndarray | None
    chi2_red: float | None
    dof: int
    n_points: int
    converged: bool
    degenerate: bool
    reason: str | None
    form: str
    omega: float
    H: float | None
    errors: str
    error_scale: float | None
    regimes: Regimes = field(repr=False)

    def velocity(self, z):
        """The fitted model at depths `z` (see :func:`model.velocity_profile`).

        Raises
        ------
        FitError
            If the fit is degenerate and has no parameters.
        """
        if self.gamma0 is None:
            msg = f"the fit has no parameters: {self.reason}"
            raise FitError(msg)
        return velocity_profile(z, gamma0=self.gamma0, lam=self.lam, R=self.R, omega=self.omega, H=self.H, form=self.form)

    def to_dict(self):
        """JSON-ready dictionary: the attributes, with ``regimes`` as in :meth:`Regimes.to_dict`."""
        cov = None if self.covariance is None else self.covariance.tolist()
        return {
            "gamma0": self.gamma0,
            "gamma0_err": self.gamma0_err,
            "lam": self.lam,
            "lam_err": self.lam_err,
            "R": self.R,
            "R_err": self.R_err,
            "covariance": cov,
            "covariance_order": list(PARAMETERS),
            "chi2_red": self.chi2_red,
            "dof": self.dof,
            "n_points": self.n_points,
            "converged": self.converged,
            "degenerate": self.degenerate,
            "reason": self.reason,
            "form": self.form,
            "omega": self.omega,
            "H": self.H,
            "errors": self.errors,
            "error_scale": self.error_scale,
            "regimes": self.regimes.to_dict(),
        }


@dataclass(frozen=True)
class _Solution:
    x: np.ndarray
    chi2: float
    jac: np.ndarray
    success: bool
    at_bound: bool
    message: str


# --- the model and its least-squares fit ----------------------------------------------


def _shape_grid(z, lams, Rs, form):
    """v/gamma0 on a (lam, R) grid: array of shape (len(lams), len(Rs), len(z))."""
    return velocity_shape(z[None, None, :], lams[:, None, None], Rs[None, :, None], form)


def _grid_starts(z, y, sigma, form, R_max, count=3):
    """Best (gamma0, lam, R) nodes of a grid, gamma0 solved linearly at each node."""
    span = max(float(-z.min()), 1e-3)
    spacing = float(np.median(np.diff(z))) if z.size > 1 else span
    spacing = spacing if spacing > 0.0 else span / z.size
    lams = np.geomspace(max(0.05 * spacing, 1e-4 * span, LAM_MIN), max(2.0 * span, 1.0), 36)
    Rs = np.linspace(0.0, min(1.1 * span, R_max), 46)
    f = _shape_grid(z, lams, Rs, form)
    w = 1.0 / sigma**2
    den = np.sum(w * f * f, axis=-1)
    num = np.sum(w * f * y, axis=-1)
    g = np.where(den > 0.0, np.maximum(num, 0.0) / np.where(den > 0.0, den, 1.0), 0.0)
    chi2 = np.sum(w * (y - g[..., None] * f) ** 2, axis=-1)
    order = np.argsort(chi2, axis=None)
    starts, seen = [], set()
    for flat in order:
        i, j = np.unravel_index(flat, chi2.shape)
        key = (i // 4, j // 4)  # distinct basins, not neighbouring nodes
        if key in seen:
            continue
        seen.add(key)
        starts.append(np.array([max(g[i, j], 1e-6), lams[i], min(max(Rs[j], 1e-3 * spacing), 0.999 * R_max)]))
        if len(starts) == count:
            break
    return starts


def solve_bounded(residuals, x0, lower, upper):
    """Bounded nonlinear least squares of `residuals` from `x0`, the one solver of the velocity fits.

    Parameters
    ----------
    residuals : callable
        ``residuals(x) -> ndarray``, the weighted residuals (model - data) / error.
    x0 : ndarray of shape (p,)
        Start, inside the bounds.
    lower, upper : ndarray of shape (p,)
        Bounds of the parameters (``np.inf`` for none).

    Returns
    -------
    solution : frozen dataclass
        ``x`` (the parameters at the minimum), ``chi2`` (the sum of the
        squared residuals there), ``jac`` (the Jacobian there), ``success``
        (the optimiser converged), ``at_bound`` (a bound is active) and
        ``message`` (the optimiser's).

    Notes
    -----
    ``scipy.optimize.least_squares`` with the trust-region reflective method,
    a 3-point finite-difference Jacobian scaled by its columns, tolerances of
    1e-12 and at most 2000 evaluations.

    Examples
    --------
    >>> sol = solve_bounded(lambda x: np.array([x[0] - 2.0, 3.0 * (x[0] - 2.0)]), np.array([1.0]), np.array([0.0]), np.array([np.inf]))
    >>> round(float(sol.x[0]), 9), round(sol.chi2, 12), sol.success, sol.at_bound
    (2.0, 0.0, True, False)
    """
    res = least_squares(
        residuals, x0, bounds=(lower, upper), method="trf", jac="3-point", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000
    )
    at_bound = bool(np.any(res.active_mask != 0))
    return _Solution(res.x, float(2.0 * res.cost), res.jac, bool(res.status > 0), at_bound, str(res.message))


def _fit_shape(z, y, sigma, form, R_max, starts=None):
    """Weighted least squares of y = gamma0 f(z; lam, R); the best of several starts."""

    def residuals(x):
        return (x[0] * velocity_shape(z, x[1], x[2], form) - y) / sigma

    lower = np.array([0.0, LAM_MIN, 0.0])
    upper = np.array([np.inf, np.inf, R_max])
    if starts is None:
        starts = _grid_starts(z, y, sigma, form, R_max)
    best = None
    for x0 in starts:
        x0 = np.clip(x0, lower + 1e-12, np.where(np.isfinite(upper), upper * (1 - 1e-9), np.inf))
        sol = solve_bounded(residuals, x0, lower, upper)
        if best is None or (sol.success, -sol.chi2) > (best.success, -best.chi2):
            best = sol
    return best


def jacobian_covariance(jac):
    """(J^T J)^{-1} by SVD, or None if J is singular.

    Parameters
    ----------
    jac : ndarray of shape (n, p)
        Jacobian of the weighted residuals at the minimum of a fit.

    Returns
    -------
    ndarray of shape (p, p) or None
        Covariance of the p parameters before any Birge widening; None when
        the smallest singular value of `jac` is at most 1e-10 times the largest.

    Examples
    --------
    >>> jacobian_covariance(np.array([[2.0, 0.0], [0.0, 1.0], [0.0, 1.0]])).round(12).tolist()
    [[0.25, 0.0], [0.0, 0.5]]
    >>> jacobian_covariance(np.array([[1.0, 1.0], [2.0, 2.0]])) is None
    True
    """
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    if s.size == 0 or s[-1] <= _RCOND * s[0]:
        return None
    return (vt.T / s**2) @ vt


def _noise_floor(y):
    """Noise scale of a profile without error bars: spread of its deepest quarter."""
    deep = y[: max(len(y) // 4, 3)]
    s = 1.4826 * float(np.median(np.abs(deep)))
    return max(s, 1e-9 * float(np.max(np.abs(y))), np.finfo(float).tiny)


def _error_model(residual, model, floor, dof):
    """Error bars sqrt((f m)^2 + s^2) with f and s fitted to the residuals by maximum likelihood.

    The relative scatter f and the noise floor s are the Gaussian maximum-
    likelihood values given the residuals of a first fit, and the result is
    scaled by sqrt(n / dof) for the three fitted parameters.
    """
    r2 = residual * residual
    m2 = model * model

    def nll(p):
        var = np.exp(2.0 * p[0]) * m2 + np.exp(2.0 * p[1])
        return float(np.sum(np.log(var) + r2 / var))

    rms = math.sqrt(float(np.mean(r2))) or floor
    start = np.array([math.log(0.05), math.log(max(floor, 1e-3 * rms))])
    best = minimize(nll, start, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 2000})
    f, s = math.exp(best.x[0]), math.exp(best.x[1])
    s = max(s, np.finfo(float).tiny ** 0.25)
    return np.sqrt(f * f * m2 + s * s) * math.sqrt(residual.size / dof)


def check_profile(z, v, v_err, H):
    """Check one profile's depths, velocities and error bars for a fit, and return them as arrays.

    Parameters
    ----------
    z : array_like of shape (n,)
        Depths, in grain diameters (z <= 0; z >= -H with a drum).
    v : array_like of shape (n,)
        Velocities, in sqrt(g d).
    v_err : array_like of shape (n,) or None
        Standard errors of `v` (> 0), or None when they are to be estimated.
    H : float or None
        Drum radius, in grain diameters, as ``check_drum`` returns it.

    Returns
    -------
    z, v : ndarray of shape (n,)
    v_err : ndarray of shape (n,) or None
        The inputs as float arrays, in their given order.

    Raises
    ------
    ValueError
        If an input holds NaN or inf or is not 1-dimensional, the shapes
        differ, z > 0 or z < -H, or an error bar is <= 0.
    FitError
        If there are fewer than :data:`MIN_POINTS` points.

    Examples
    --------
    >>> z, v, v_err = check_profile([-3.0, -2.5, -2.0, -1.5, -1.0, -0.5], [0.0, 0.0, 0.1, 0.2, 0.3, 0.4], None, None)
    >>> z.dtype, v.tolist()[-1], v_err is None
    (dtype('float64'), 0.4, True)
    >>> check_profile([-1.0, -0.5], [0.1, 0.2], None, None)
    Traceback (most recent call last):
    ...
    model.errors.FitError: a profile fit needs at least 6 points, got 2
    """
    z = check_depth(z, H=H)
    if z.ndim != 1:
        msg = f"z must be 1-dimensional, got shape {z.shape}"
        raise ParameterError(msg)
    v = check_array("v", v, ndim=1)
    if v.shape != z.shape:
        msg = f"v has shape {v.shape} but z has shape {z.shape}; they must match"
        raise ParameterError(msg)
    if v_err is not None:
        v_err = check_array("v_err", v_err, ndim=1)
        if v_err.shape != z.shape:
            msg = f"v_err has shape {v_err.shape} but z has shape {z.shape}; they must match"
            raise ParameterError(msg)
        if not np.all(v_err > 0.0):
            i = int(np.argmin(v_err))
            msg = f"v_err contains {float(v_err[i])!r} at index {i}; error bars must be > 0"
            raise ParameterError(msg)
    if z.size < MIN_POINTS:
        msg = f"a profile fit needs at least {MIN_POINTS} points, got {z.size}"
        raise FitError(msg)
    return z, v, v_err


def fit_profile(z, v, v_err=None, *, omega=0.0, H=None, form="asymptotic"):
    r"""Fit gamma0, lambda and R to one velocity profile, and report its regimes.

    Parameters
    ----------
    z : array_like of shape (n,)
        Depths of the bins, in grain diameters (z <= 0; z >= -H with a drum).
        Any order; at least 6 points.
    v : array_like of shape (n,)
        Streamwise velocity, in sqrt(g d). With ``omega == 0`` this is the
        velocity relative to the bed (Eq. 11); with ``omega > 0``, the lab-frame
        velocity of Eq. 16.
    v_err : array_like of shape (n,), optional
        Standard errors of `v` (> 0). Without them the errors are estimated
        as sqrt((f v_model)^2 + s^2), a relative scatter f and a noise floor
        s fitted to the residuals by maximum likelihood (then chi2_red ~ 1).
    omega : float, default 0.0
        Drum rotation rate, in sqrt(g/d); > 0 fits Eq. 16 and needs `H`.
    H : float, optional
        Drum radius, in grain diameters; R is kept below H.
    form : {"asymptotic", "full"}
        Profile form, as in :func:`model.velocity_profile`.

    Returns
    -------
    ProfileFit
        Parameters with standard errors and covariance, chi2_red, the
        ``converged`` flag and the regimes. A degenerate profile ("no flowing
        layer", "no exponential regime", or noise only) has ``degenerate=True``,
        parameters ``None`` and the reason.

    Raises
    ------
    ValueError
        If `z`, `v` or `v_err` hold NaN or inf, shapes differ, z > 0, an error
        bar is <= 0, or a parameter is out of range.
    FitError
        If there are fewer than 6 points.

    Notes
    -----
    The fitted model is Eq. 11 (``omega == 0``) or Eq. 16, in either form; the
    drum term of Eq. 16 is known once omega and H are, so it is subtracted
    before fitting and the regimes are fitted to v minus that term. See the
    module docstring for the weighting, the start and the error bars.

    Examples
    --------
    >>> from model import velocity_profile
    >>> z = np.linspace(-14.75, -0.25, 30)
    >>> v = velocity_profile(z, gamma0=0.5, lam=2.2, R=4.0)
    >>> fit = fit_profile(z, v, 0.02 * v + 1e-4)
    >>> round(fit.gamma0, 3), round(fit.lam, 3), round(fit.R, 3), fit.converged
    (0.5, 2.2, 4.0, True)
    """
    form = check_form(form)
    omega, H = check_drum(omega, H)
    z, v, v_err = check_profile(z, v, v_err, H)
    order = np.argsort(z, kind="stable")
    z, v = z[order], v[order]
    y = v - drum_rotation_term(z, omega, H) if omega > 0.0 else v.copy()
    R_max = H * (1.0 - 1e-9) if H is not None else np.inf
    n = z.size
    dof = n - 3

    if v_err is not None:
        sigma = v_err[order]
        errors = "given"
        solution = None
    else:
        errors = "estimated"
        floor = _noise_floor(y)
        solution = _fit_shape(z, y, np.sqrt(y * y + floor * floor), form, R_max)
        for _ in range(2):
            model = solution.x[0] * velocity_shape(z, solution.x[1], solution.x[2], form)
            sigma = _error_model(y - model, model, floor, dof)
            solution = _fit_shape(z, y, sigma, form, R_max, starts=[solution.x])

    n_significant = int(np.sum(y > SIGNIFICANCE * sigma))
    if n_significant < 3:
        regimes = noise_only_regimes(n_significant, n)
        reason = f"noise only ({n_significant} of {n} points rise above {SIGNIFICANCE:g} sigma): no flowing layer and no exponential regime"
        return _degenerate(regimes, n, dof, form, omega, H, errors, reason=reason)

    if solution is None:
        solution = _fit_shape(z, y, sigma, form, R_max)
    chi2_red = solution.chi2 / dof
    regimes, degenerate = classify_regimes(z, y, sigma, R=float(solution.x[2]), lam=float(solution.x[1]), chi2_model=solution.chi2, dof_model=dof)
    if degenerate is not None:
        return _degenerate(regimes, n, dof, form, omega, H, errors, chi2_red=chi2_red, reason=degenerate)

    cov = jacobian_covariance(solution.jac)
    scale = birge_scale(solution.chi2, dof)
    reason = None
    if cov is None:
        reason = "the parameters are not constrained by the data (singular Jacobian)"
        return _degenerate(regimes, n, dof, form, omega, H, errors, chi2_red=chi2_red, reason=reason)
    cov = cov * scale**2
    err = np.sqrt(np.diag(cov))
    converged = solution.success and not solution.at_bound
    if not solution.success:
        reason = f"the optimiser did not converge: {solution.message}"
    elif solution.at_bound:
        names = ", ".join(p for p, x, lo in zip(PARAMETERS, solution.x, (0.0, LAM_MIN, 0.0), strict=True) if x <= lo * (1 + 1e-9))
        reason = f"a parameter sits on its bound ({names or 'R = H'}); its error is not meaningful"
    g0, lam, R = (float(x) for x in solution.x)
    return ProfileFit(
        gamma0=g0,
        gamma0_err=float(err[0]),
        lam=lam,
        lam_err=float(err[1]),
        R=R,
        R_err=float(err[2]),
        covariance=cov,
        chi2_red=float(chi2_red),
        dof=dof,
        n_points=n,
        converged=converged,
        degenerate=False,
        reason=reason,
        form=form,
        omega=omega,
        H=H,
        errors=errors,
        error_scale=scale,
        regimes=regimes,
    )


def _degenerate(regimes, n, dof, form, omega, H, errors, *, reason, chi2_red=None):
    return ProfileFit(
        gamma0=None,
        gamma0_err=None,
        lam=None,
        lam_err=None,
        R=None,
        R_err=None,
        covariance=None,
        chi2_red=None if chi2_red is None else float(chi2_red),
        dof=dof,
        n_points=n,
        converged=False,
        degenerate=True,
        reason=reason,
        form=form,
        omega=omega,
        H=H,
        errors=errors,
        error_scale=None,
        regimes=regimes,
    )

