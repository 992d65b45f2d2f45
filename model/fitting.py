r"""Fits of measured profiles to the model: one profile, a campaign, and the flow angle.

This module owns the estimation of gamma0, lambda and R from velocity profiles
(:func:`fit_profile`), the paper's joint fit of a set of profiles
(:func:`fit_profiles_jointly`) and the fit of Eq. 14 (:func:`fit_flow_angle`).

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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, minimize

from drumflow_base.stats import birge_scale, birge_variance, weighted_line
from model._validate import check_array, check_depth, check_drum, check_form
from model.equations import drum_rotation_term, velocity_shape, flowing_layer_thickness, velocity_profile
from model.errors import FitError, ParameterError
from model.regimes import SIGNIFICANCE, Regimes, classify_regimes, noise_only_regimes

__all__ = [
    "JointFit",
    "JointProfile",
    "FlowAngleFit",
    "ProfileFit",
    "fit_profiles_jointly",
    "fit_flow_angle",
    "fit_profile",
]

#: Fewest points a profile fit accepts (three parameters and three degrees of freedom).
MIN_POINTS = 6
#: Below this ratio of smallest to largest singular value the Jacobian is singular.
_RCOND = 1e-10
_LAM_MIN = 1e-6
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
    lams = np.geomspace(max(0.05 * spacing, 1e-4 * span, _LAM_MIN), max(2.0 * span, 1.0), 36)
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


def _solve(residuals, x0, lower, upper):
    res = least_squares(
        residuals, x0, bounds=(lower, upper), method="trf", jac="3-point", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000
    )
    at_bound = bool(np.any(res.active_mask != 0))
    return _Solution(res.x, float(2.0 * res.cost), res.jac, bool(res.status > 0), at_bound, str(res.message))


def _fit_shape(z, y, sigma, form, R_max, starts=None):
    """Weighted least squares of y = gamma0 f(z; lam, R); the best of several starts."""

    def residuals(x):
        return (x[0] * velocity_shape(z, x[1], x[2], form) - y) / sigma

    lower = np.array([0.0, _LAM_MIN, 0.0])
    upper = np.array([np.inf, np.inf, R_max])
    if starts is None:
        starts = _grid_starts(z, y, sigma, form, R_max)
    best = None
    for x0 in starts:
        x0 = np.clip(x0, lower + 1e-12, np.where(np.isfinite(upper), upper * (1 - 1e-9), np.inf))
        sol = _solve(residuals, x0, lower, upper)
        if best is None or (sol.success, -sol.chi2) > (best.success, -best.chi2):
            best = sol
    return best


def _covariance(jac):
    """(J^T J)^{-1} by SVD, or None if J is singular."""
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


def _check_profile(z, v, v_err, H):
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
    z, v, v_err = _check_profile(z, v, v_err, H)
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

    cov = _covariance(solution.jac)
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
        names = ", ".join(p for p, x, lo in zip(PARAMETERS, solution.x, (0.0, _LAM_MIN, 0.0), strict=True) if x <= lo * (1 + 1e-9))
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


# --- campaign ------------------------------------------------------------------------------


@dataclass(frozen=True)
class JointProfile:
    """One profile of a campaign fit.

    Attributes
    ----------
    z, v, v_err : array_like of shape (n,)
        Depths (d), velocities and standard errors (sqrt(g d)); v_err is required.
    omega : float, default 0.0
        Rotation rate of the drum the profile was measured in, in sqrt(g/d).
    H : float, optional
        Drum radius, in grain diameters.
    frame : {"bed", "lab"}, default "bed"
        ``"bed"``: v is relative to the rotating bed and is fitted with Eq. 11
        (omega and H then serve only Eq. 17). ``"lab"``: v is the lab-frame
        velocity and is fitted with Eq. 16.
    label : str, optional
        A name for the profile in the results.
    """

    z: np.ndarray
    v: np.ndarray
    v_err: np.ndarray
    omega: float = 0.0
    H: float | None = None
    frame: str = "bed"
    label: str | None = None


@dataclass(frozen=True)
class JointFit:
    """The result of :func:`fit_profiles_jointly`.

    Attributes
    ----------
    gamma0, gamma0_err, lam, lam_err : float
        Shared parameters and their standard errors.
    R, R_err : ndarray of shape (n_profiles,)
        Flowing-layer thickness of each profile, fitted or from Eq. 17, with
        standard errors (propagated from gamma0 and lam when tied).
    covariance : ndarray
        Covariance of the fitted parameters, (gamma0, lam, R_1, ..., R_k) when
        R is free and (gamma0, lam) when tied, widened by max(1, chi2_red).
    chi2_red : float
    dof : int
    chi2_per_profile : ndarray of shape (n_profiles,)
    converged : bool
    thickness : {"free", "eq17"}
    form : {"asymptotic", "full"}
    labels : tuple of str
    """

    gamma0: float
    gamma0_err: float
    lam: float
    lam_err: float
    R: np.ndarray
    R_err: np.ndarray
    covariance: np.ndarray
    chi2_red: float
    dof: int
    chi2_per_profile: np.ndarray
    converged: bool
    thickness: str
    form: str
    labels: tuple

    def to_dict(self):
        """JSON-ready dictionary."""
        return {
            "gamma0": self.gamma0,
            "gamma0_err": self.gamma0_err,
            "lam": self.lam,
            "lam_err": self.lam_err,
            "profiles": [
                {"label": lab, "R": float(r), "R_err": float(e), "chi2": float(c)}
                for lab, r, e, c in zip(self.labels, self.R, self.R_err, self.chi2_per_profile, strict=True)
            ],
            "covariance": self.covariance.tolist(),
            "chi2_red": self.chi2_red,
            "dof": self.dof,
            "converged": self.converged,
            "thickness": self.thickness,
            "form": self.form,
        }


def _joint_profile(item, index):
    if isinstance(item, JointProfile):
        fields = {k: getattr(item, k) for k in ("z", "v", "v_err", "omega", "H", "frame", "label")}
    elif isinstance(item, Mapping):
        unknown = set(item) - {"z", "v", "v_err", "omega", "H", "frame", "label"}
        if unknown:
            msg = f"profiles[{index}] has unknown keys {sorted(unknown)}; allowed: z, v, v_err, omega, H, frame, label"
            raise ParameterError(msg)
        fields = {"omega": 0.0, "H": None, "frame": "bed", "label": None, **item}
        for key in ("z", "v", "v_err"):
            if key not in fields:
                msg = f"profiles[{index}] needs the key {key!r}"
                raise ParameterError(msg)
    else:
        msg = f"profiles[{index}] must be a JointProfile or a mapping, got {type(item).__name__}"
        raise ParameterError(msg)
    if fields["frame"] not in ("bed", "lab"):
        msg = f"profiles[{index}].frame={fields['frame']!r} must be 'bed' or 'lab'"
        raise ParameterError(msg)
    try:
        omega, H = check_drum(fields["omega"], fields["H"])
        z, v, v_err = _check_profile(fields["z"], fields["v"], fields["v_err"], H)
    except (ParameterError, FitError) as exc:
        raise type(exc)(f"profiles[{index}]: {exc}") from None
    label = fields["label"] if fields["label"] is not None else f"profile_{index}"
    drum = drum_rotation_term(z, omega, H) if (fields["frame"] == "lab" and omega > 0.0) else 0.0
    return {"z": z, "y": v - drum, "sigma": v_err, "omega": omega, "H": H, "label": str(label)}


def fit_profiles_jointly(profiles, *, thickness="free", form="asymptotic"):
    r"""Fit gamma0 and lambda shared by a set of profiles, with R per profile (the paper's Fig. 2b).

    Parameters
    ----------
    profiles : sequence of JointProfile or mapping
        Each with ``z``, ``v``, ``v_err`` and optionally ``omega``, ``H``,
        ``frame`` ("bed" or "lab") and ``label``; see :class:`JointProfile`.
        A mapping uses the same keys, so a Snakemake rule can pass rows of a
        table.
    thickness : {"free", "eq17"}
        ``"free"``: one R per profile, fitted. ``"eq17"``: R tied to the flux
        condition, R = flowing_layer_thickness(H, omega, gamma0, lam, form),
        which is Eq. 17 for the asymptotic form; needs omega > 0 and H for
        every profile.
    form : {"asymptotic", "full"}

    Returns
    -------
    JointFit

    Raises
    ------
    ValueError
        On bad profiles or options.
    FitError
        If a profile has fewer than 6 points.

    Notes
    -----
    Weighted least squares over all points of all profiles, as in
    :func:`fit_profile`; the start is the median of the single-profile fits
    that are not degenerate (and their R), or a grid over the stacked data.

    Examples
    --------
    >>> from model import velocity_profile
    >>> z = np.linspace(-20.0, -0.25, 40)
    >>> runs = [{"z": z, "v": velocity_profile(z, gamma0=0.6, lam=2.0, R=r), "v_err": 0.01 + 0 * z} for r in (3.0, 6.0)]
    >>> fit = fit_profiles_jointly(runs)
    >>> round(fit.gamma0, 3), round(fit.lam, 3), fit.R.round(3).tolist()
    (0.6, 2.0, [3.0, 6.0])
    """
    form = check_form(form)
    if thickness not in ("free", "eq17"):
        msg = f"thickness={thickness!r} must be 'free' or 'eq17'"
        raise ParameterError(msg)
    if isinstance(profiles, Mapping) or not isinstance(profiles, Sequence) or len(profiles) == 0:
        msg = "profiles must be a non-empty sequence of profiles"
        raise ParameterError(msg)
    data = [_joint_profile(p, i) for i, p in enumerate(profiles)]
    k = len(data)
    if thickness == "eq17":
        for i, d in enumerate(data):
            if not d["omega"] > 0.0 or d["H"] is None:
                msg = f"profiles[{i}] needs omega > 0 and H for thickness='eq17'"
                raise ParameterError(msg)

    def thicknesses(x):
        if thickness == "free":
            return x[2:]
        return np.array([flowing_layer_thickness(H=d["H"], omega=d["omega"], gamma0=x[0], lam=x[1], form=form) for d in data])

    def residuals(x):
        Rs = thicknesses(x)
        return np.concatenate([(x[0] * velocity_shape(d["z"], x[1], r, form) - d["y"]) / d["sigma"] for d, r in zip(data, Rs, strict=True)])

    # start: single-profile fits where they are not degenerate
    singles = []
    for d in data:
        fit = fit_profile(d["z"], d["y"], d["sigma"], form=form, H=d["H"])
        singles.append(fit if not fit.degenerate else None)
    good = [s for s in singles if s is not None]
    if good:
        g0 = float(np.median([s.gamma0 for s in good]))
        lam0 = float(np.median([s.lam for s in good]))
    else:
        g0, lam0 = 0.5, 2.0
    R_max = np.array([d["H"] * (1.0 - 1e-9) if d["H"] is not None else np.inf for d in data])
    if thickness == "free":
        R0 = []
        for s, d in zip(singles, data, strict=True):
            R0.append(s.R if s is not None else 0.3 * float(-d["z"].min()))
        x0 = np.concatenate([[g0, lam0], np.minimum(R0, 0.999 * R_max)])
        lower = np.concatenate([[0.0, _LAM_MIN], np.zeros(k)])
        upper = np.concatenate([[np.inf, np.inf], R_max])
    else:
        x0 = np.array([g0, lam0])
        # gamma0 must keep every flowing layer inside its drum: Eq. 17 needs gamma0 > 4 omega / 3
        g_min = max(4.0 * d["omega"] / 3.0 for d in data) * (1.0 + 1e-6)
        x0[0] = max(x0[0], 2.0 * g_min)
        lower = np.array([g_min, _LAM_MIN])
        upper = np.array([np.inf, np.inf])
    sol = _solve(residuals, np.clip(x0, lower + 1e-12, np.where(np.isfinite(upper), upper * (1 - 1e-9), np.inf)), lower, upper)
    n_total = sum(d["z"].size for d in data)
    dof = n_total - sol.x.size
    if dof <= 0:
        msg = f"the campaign has {n_total} points for {sol.x.size} parameters"
        raise FitError(msg)
    chi2_red = sol.chi2 / dof
    cov = _covariance(sol.jac)
    if cov is None:
        msg = "the campaign's parameters are not constrained by the data (singular Jacobian)"
        raise FitError(msg)
    cov = cov * birge_variance(sol.chi2, dof)
    err = np.sqrt(np.diag(cov))
    Rs = thicknesses(sol.x)
    if thickness == "free":
        R_err = err[2:]
    else:
        # delta method: dR/d(gamma0, lam) by central differences
        R_err = np.empty(k)
        steps = 1e-6 * np.maximum(np.abs(sol.x), 1e-12)
        grads = []
        for j in range(2):
            up, down = sol.x.copy(), sol.x.copy()
            up[j] += steps[j]
            down[j] -= steps[j]
            grads.append((thicknesses(up) - thicknesses(down)) / (2 * steps[j]))
        grad = np.array(grads).T  # (k, 2)
        R_err = np.sqrt(np.einsum("ki,ij,kj->k", grad, cov, grad))
    chi2_each = np.array(
        [float(np.sum(((sol.x[0] * velocity_shape(d["z"], sol.x[1], r, form) - d["y"]) / d["sigma"]) ** 2)) for d, r in zip(data, Rs, strict=True)]
    )
    return JointFit(
        gamma0=float(sol.x[0]),
        gamma0_err=float(err[0]),
        lam=float(sol.x[1]),
        lam_err=float(err[1]),
        R=np.asarray(Rs, dtype=float),
        R_err=np.asarray(R_err, dtype=float),
        covariance=cov,
        chi2_red=float(chi2_red),
        dof=int(dof),
        chi2_per_profile=chi2_each,
        converged=sol.success and not sol.at_bound,
        thickness=thickness,
        form=form,
        labels=tuple(d["label"] for d in data),
    )


# --- Eq. 14 ------------------------------------------------------------------------------


@dataclass(frozen=True)
class FlowAngleFit:
    """The result of :func:`fit_flow_angle`: theta = phi_M + p omega (Eq. 14).

    Attributes
    ----------
    phi_M, phi_M_err : float
        Angle of repose and its standard error, in radians.
    p, p_err : float
        Slope and its standard error, in radians per sqrt(g/d).
    covariance : ndarray of shape (2, 2)
        Covariance of (phi_M, p).
    chi2_red : float
        With the given errors, or 1 by construction when they were estimated.
    n_points : int
    errors : {"given", "estimated"}
    """

    phi_M: float
    phi_M_err: float
    p: float
    p_err: float
    covariance: np.ndarray
    chi2_red: float
    n_points: int
    errors: str

    def to_dict(self):
        """JSON-ready dictionary."""
        out = {k: getattr(self, k) for k in ("phi_M", "phi_M_err", "p", "p_err", "chi2_red", "n_points", "errors")}
        out["covariance"] = self.covariance.tolist()
        out["phi_M_deg"] = math.degrees(self.phi_M)
        out["phi_M_err_deg"] = math.degrees(self.phi_M_err)
        return out


def fit_flow_angle(omega, theta, theta_err=None):
    r"""Fit Eq. 14, theta = Phi_M + p Omega, to measured flow angles.

    Parameters
    ----------
    omega : array_like of shape (n,)
        Rotation rates, in sqrt(g/d) (>= 0). At least three, not all equal.
    theta : array_like of shape (n,)
        Mean flow angles, in radians (as in the paper's Fig. 2a).
    theta_err : array_like of shape (n,), optional
        Standard errors of theta, in radians (> 0). Without them the errors
        are estimated from the scatter about the line.

    Returns
    -------
    FlowAngleFit
        phi_M and p with standard errors (widened by sqrt(chi2_red) when the
        scatter exceeds given errors).

    Raises
    ------
    ValueError
        On NaN, inf, negative omega, mismatched shapes, or non-positive errors.
    FitError
        With fewer than three points or a single rotation rate.

    Examples
    --------
    >>> from math import radians
    >>> omega = np.array([0.001, 0.002, 0.003])
    >>> fit = fit_flow_angle(omega, radians(27.5) + 32.6 * omega)
    >>> round(fit.p, 6), round(math.degrees(fit.phi_M), 6)
    (32.6, 27.5)
    """
    omega = check_array("omega", omega, ndim=1)
    theta = check_array("theta", theta, ndim=1)
    if theta.shape != omega.shape:
        msg = f"theta has shape {theta.shape} but omega has shape {omega.shape}; they must match"
        raise ParameterError(msg)
    if omega.size and omega.min() < 0.0:
        msg = f"omega contains {float(omega.min())!r} < 0; rotation rates are >= 0 (sqrt(g/d))"
        raise ParameterError(msg)
    if omega.size < 3:
        msg = f"fitting Eq. 14 needs at least 3 points, got {omega.size}"
        raise FitError(msg)
    if np.ptp(omega) == 0.0:
        msg = "fitting Eq. 14 needs at least two different rotation rates"
        raise FitError(msg)
    if theta_err is None:
        sigma = np.ones_like(theta)
        errors = "estimated"
    else:
        sigma = check_array("theta_err", theta_err, ndim=1)
        if sigma.shape != omega.shape or not np.all(sigma > 0.0):
            msg = "theta_err must have the shape of omega and be > 0 (radians)"
            raise ParameterError(msg)
        errors = "given"
    coef, cov, chi2, dof = weighted_line(omega, theta, sigma)
    chi2_red = chi2 / dof
    if errors == "estimated":
        cov = cov * chi2_red
        chi2_red = 1.0
    else:
        cov = cov * birge_variance(chi2, dof)
    err = np.sqrt(np.diag(cov))
    return FlowAngleFit(
        phi_M=float(coef[0]),
        phi_M_err=float(err[0]),
        p=float(coef[1]),
        p_err=float(err[1]),
        covariance=cov,
        chi2_red=float(chi2_red),
        n_points=int(omega.size),
        errors=errors,
    )
