r"""The rivals of the Bonamy-Mills model: local mu(I) rheology and non-local granular fluidity.

This module owns the depth problems of the two rival continuum models, solved
with a measured stress profile, their fits to a measured velocity profile,
and the comparison of all three models on the same rows of the same profile.

Units are those of :mod:`model`: depth z in grain diameters d (0 at the free
surface, negative into the bed), stresses in :math:`\rho_p g d`
(:math:`\rho_p` the grains' material density), velocities in
:math:`\sqrt{g d}`, shear rates and fluidities in :math:`\sqrt{g/d}`. The
inertial number is then :math:`I = \dot\gamma d / \sqrt{P/\rho_p} =
\dot\gamma / \sqrt{P}`.

Local mu(I) rheology (Jop, Forterre & Pouliquen, Nature 441, 727, 2006)
-----------------------------------------------------------------------
.. math::

   \mu(I) = \mu_s + \frac{\mu_2 - \mu_s}{I_0 / I + 1}, \qquad
   I(\mu) = I_0 \frac{\mu - \mu_s}{\mu_2 - \mu}\ (\mu_s < \mu < \mu_2),\ 0\ (\mu \le \mu_s),

and with the measured friction :math:`\mu(z) = \tau/P` and pressure
:math:`P(z)` the shear rate is :math:`\dot\gamma = I(\mu) \sqrt{P}` and the
velocity relative to the bed :math:`v(z) = \int_{z_b}^{z} \dot\gamma\, dz'`.
Where :math:`\mu \ge \mu_2` the law has no solution; I is capped at
:data:`I_CAP` there. The end walls enter through the measured stress: the
shear stress :math:`\tau` is what the grains carry after the walls have
taken their share, so :math:`\mu(z)` holds the wall friction term of Jop,
Forterre & Pouliquen (J. Fluid Mech. 541, 167, 2005),
:math:`\mu(z) = \tan\theta - \mu_w |z| / W` for a hydrostatic pressure and
walls at their Coulomb limit (:func:`end_wall_friction_mu`), as measured
rather than modelled. The steady inclined plane (constant :math:`\mu =
\tan\theta`, :math:`P = \nu\cos\theta\,|z|`) gives the Bagnold profile
:math:`v \propto h^{3/2} - |z|^{3/2}` (:func:`bagnold_velocity`).

Non-local granular fluidity (Kamrin & Koval, PRL 108, 178301, 2012; Henann & Kamrin, PNAS 110, 6730, 2013)
--------------------------------------------------------------------------------------------------------
The fluidity :math:`g = \dot\gamma/\mu` obeys

.. math::

   \xi^2 \frac{d^2 g}{dz^2} = g - g_\mathrm{loc}, \qquad
   g_\mathrm{loc} = \frac{\sqrt{P}\, I(\mu)}{\mu}, \qquad
   \xi(\mu) = \frac{A}{\sqrt{|\mu - \mu_s|}},

with :math:`g_\mathrm{loc}` the fluidity of the local law above (Henann &
Kamrin use its linearised form :math:`I = (\mu - \mu_s)/b`). It is solved
written as :math:`g'' = (|\mu - \mu_s|/A^2)(g - g_\mathrm{loc})`, which has
no singularity at :math:`\mu = \mu_s`, by second-order finite differences on
a fine grid, with :math:`g' = 0` at the free surface and :math:`g = 0` at
the deepest row. Below :math:`\mu_s` it decays as :math:`e^{z/\xi}`: the
creep of the non-local model. Then :math:`\dot\gamma = \mu g` and
:math:`v(z) = \int_{z_b}^{z}\dot\gamma\,dz'`.

Fits and the comparison
-----------------------
Each rival is fitted by weighted least squares in v itself, as
:func:`model.fit_profile` fits Bonamy-Mills, to the same rows
(:func:`model.select_fit_rows`). :func:`compare_models` reports per model
chi^2/dof, its p-value, AIC = chi^2 + 2k and BIC = chi^2 + k ln n (n rows,
k parameters; chi^2 is -2 ln L up to a constant for Gaussian errors), and
the RMS of the normalised residuals in the creep (rows below the
Bonamy-Mills layer base -R) and in the layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import least_squares

from drumflow_base.profile_table import read_profile_table
from drumflow_base.stats import birge_variance, chi2_pvalue
from model.errors import FitError, ParameterError
from model.profile_fit import DEFAULT_WALL_MARGIN, select_fit_rows
from model.velocity_fit import fit_profile

__all__ = [
    "I_CAP",
    "ModelScore",
    "RivalFit",
    "bagnold_velocity",
    "compare_models",
    "compare_profile_file",
    "end_wall_friction_mu",
    "fit_local_rheology",
    "fit_nonlocal_fluidity",
    "fluidity_profile",
    "inertial_number_of_mu",
    "local_rheology_velocity",
    "mu_of_inertial_number",
    "narrow_channel_flow_angle",
    "nonlocal_fluidity_velocity",
    "smooth_stress",
]

I_CAP = 10.0
"""The inertial number where mu >= mu_2 (the law has no solution there)."""

REFINE = 10
"""Fine-grid points per row spacing on which the depth problems are solved."""

MODELS = ("bonamy_mills", "local_mu_I", "nonlocal_fluidity")


def _check_params(mu_s, mu_2, I_0, A=None):
    for name, value in (("mu_s", mu_s), ("mu_2", mu_2), ("I_0", I_0)):
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value)):
            raise ParameterError(f"{name}={value!r} must be a finite number")
    if mu_s < 0:
        raise ParameterError(f"mu_s={mu_s!r} must be >= 0")
    if mu_2 <= mu_s:
        raise ParameterError(f"mu_2={mu_2!r} must be > mu_s={mu_s!r}")
    if I_0 <= 0:
        raise ParameterError(f"I_0={I_0!r} must be > 0")
    if A is not None and not (math.isfinite(A) and A > 0):
        raise ParameterError(f"A={A!r} must be > 0 (the cooperativity amplitude, dimensionless)")


def mu_of_inertial_number(I, *, mu_s, mu_2, I_0):
    r"""The friction coefficient of the mu(I) law, :math:`\mu_s + (\mu_2 - \mu_s)/(I_0/I + 1)`.

    Parameters
    ----------
    I : array_like
        Inertial numbers, >= 0.
    mu_s, mu_2, I_0 : float
        The static and limiting friction coefficients and the scale of I.

    Examples
    --------
    >>> float(mu_of_inertial_number(0.279, mu_s=0.38, mu_2=0.64, I_0=0.279))
    0.51
    """
    _check_params(mu_s, mu_2, I_0)
    I = np.asarray(I, dtype=np.float64)
    return mu_s + (mu_2 - mu_s) * I / (I_0 + I)


def inertial_number_of_mu(mu, *, mu_s, mu_2, I_0, cap=I_CAP):
    r"""The inverse of the mu(I) law: :math:`I_0 (\mu - \mu_s)/(\mu_2 - \mu)`, 0 below mu_s, `cap` from mu_2 up.

    Examples
    --------
    >>> inertial_number_of_mu([0.2, 0.51, 0.7], mu_s=0.38, mu_2=0.64, I_0=0.279).round(3).tolist()
    [0.0, 0.279, 10.0]
    """
    _check_params(mu_s, mu_2, I_0)
    mu = np.asarray(mu, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        I = I_0 * (mu - mu_s) / (mu_2 - mu)
    I = np.where(mu <= mu_s, 0.0, np.where(mu >= mu_2, cap, np.minimum(I, cap)))
    return I


def _fine_grid(z, *values):
    """Linear interpolation of `values` onto :data:`REFINE` points per row spacing, z ascending."""
    z = np.asarray(z, dtype=np.float64)
    order = np.argsort(z)
    zs = z[order]
    n = (zs.size - 1) * REFINE + 1
    fine = np.interp(np.linspace(0.0, zs.size - 1, n), np.arange(zs.size), zs)
    out = [np.interp(fine, zs, np.asarray(v, dtype=np.float64)[order]) for v in values]
    return fine, out


def _integrate(fine_z, rate, z):
    """v(z) = integral of `rate` from the deepest point, sampled at `z`."""
    v = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(fine_z))])
    return np.interp(np.asarray(z, dtype=np.float64), fine_z, v)


def _check_profile(z, mu, pressure):
    z, mu, pressure = (np.asarray(a, dtype=np.float64) for a in (z, mu, pressure))
    if not (z.ndim == 1 and z.size >= 2 and z.shape == mu.shape == pressure.shape):
        raise ParameterError(f"z, mu and pressure must be 1-d arrays of one length >= 2 (got {z.shape}, {mu.shape},"
                             f" {pressure.shape})")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(mu)) and np.all(np.isfinite(pressure))):
        raise ParameterError("z, mu and pressure must be finite")
    if np.any(np.diff(np.sort(z)) <= 0):
        raise ParameterError("z must hold distinct depths")
    return z, mu, pressure


def local_rheology_velocity(z, mu, pressure, *, mu_s, mu_2, I_0):
    r"""The velocity of local mu(I) rheology under a given stress profile, 0 at the deepest row.

    Parameters
    ----------
    z : ndarray of shape (n,)
        Depths (grain diameters), in any order.
    mu, pressure : ndarray of shape (n,)
        The friction coefficient :math:`\tau/P` and the pressure (rho_p g d) at `z`.
    mu_s, mu_2, I_0 : float

    Returns
    -------
    ndarray of shape (n,)
        :math:`v(z) = \int_{z_b}^z I(\mu)\sqrt{P}\,dz'` (sqrt(g d)), solved on
        a grid :data:`REFINE` times finer than the rows.
    """
    z, mu, pressure = _check_profile(z, mu, pressure)
    fine, (mu_f, p_f) = _fine_grid(z, mu, pressure)
    rate = inertial_number_of_mu(mu_f, mu_s=mu_s, mu_2=mu_2, I_0=I_0) * np.sqrt(np.clip(p_f, 0.0, None))
    return _integrate(fine, rate, z)


def fluidity_profile(z, mu, pressure, *, mu_s, mu_2, I_0, A):
    r"""The non-local fluidity :math:`g(z)` on the fine grid: :math:`g'' = (|\mu-\mu_s|/A^2)(g - g_\mathrm{loc})`.

    Boundary conditions: :math:`g' = 0` at the top (the free surface) and
    :math:`g = 0` at the deepest point.

    Returns
    -------
    fine_z, g, mu_fine : ndarray
        The grid (ascending), the fluidity (sqrt(g/d)) and mu on it.
    """
    _check_params(mu_s, mu_2, I_0, A)
    z, mu, pressure = _check_profile(z, mu, pressure)
    fine, (mu_f, p_f) = _fine_grid(z, mu, pressure)
    h = float(fine[1] - fine[0])
    I_loc = inertial_number_of_mu(mu_f, mu_s=mu_s, mu_2=mu_2, I_0=I_0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g_loc = np.where(mu_f > mu_s, np.sqrt(np.clip(p_f, 0.0, None)) * I_loc / np.where(mu_f > 0, mu_f, 1.0), 0.0)
    k2 = np.abs(mu_f - mu_s) / A**2  # 1 / xi^2
    n = fine.size
    # Unknowns g_1..g_{n-1} (g_0 = 0 at the bottom); row i: g_{i-1} - (2 + h^2 k_i) g_i + g_{i+1} = -h^2 k_i g_loc,i,
    # and at the top (ghost g_n = g_{n-2}): 2 g_{n-2} - (2 + h^2 k) g_{n-1} = -h^2 k g_loc.
    m = n - 1
    diag = -(2.0 + h * h * k2[1:])
    upper = np.ones(m)
    lower = np.ones(m)
    lower[-1] = 2.0  # the ghost node of the Neumann condition
    rhs = -h * h * k2[1:] * g_loc[1:]
    banded = np.zeros((3, m))
    banded[0, 1:] = upper[:-1]
    banded[1] = diag
    banded[2, :-1] = lower[1:]
    g = np.concatenate([[0.0], solve_banded((1, 1), banded, rhs)])
    return fine, g, mu_f


def nonlocal_fluidity_velocity(z, mu, pressure, *, mu_s, mu_2, I_0, A):
    r"""The velocity of non-local fluidity under a given stress profile, 0 at the deepest row.

    :math:`\dot\gamma = \mu\, g` with g from :func:`fluidity_profile`;
    negative mu (a bed held up by its walls) shears nothing.

    Returns
    -------
    ndarray of shape (n,)
        v at `z` (sqrt(g d)).
    """
    z = np.asarray(z, dtype=np.float64)
    fine, g, mu_f = fluidity_profile(z, mu, pressure, mu_s=mu_s, mu_2=mu_2, I_0=I_0, A=A)
    return _integrate(fine, np.clip(mu_f, 0.0, None) * g, z)


def bagnold_velocity(z, *, depth, theta, volume_fraction, mu_s, mu_2, I_0):
    r"""The steady inclined-plane profile of local mu(I): :math:`\tfrac{2}{3} I \sqrt{\nu\cos\theta}\,(h^{3/2} - |z|^{3/2})`.

    With :math:`\mu = \tan\theta` everywhere and
    :math:`P = \nu \cos\theta\, |z|`, :math:`I = I(\tan\theta)` is constant
    and :math:`\dot\gamma = I\sqrt{P}` integrates from the base at
    :math:`z = -h` (GDR MiDi 2004; Jop, Forterre & Pouliquen 2006).

    Parameters
    ----------
    z : array_like
        Depths, -depth <= z <= 0.
    depth : float
        h, the layer's thickness (grain diameters).
    theta : float
        The slope (radians).
    volume_fraction : float
        nu, constant.
    """
    z = np.asarray(z, dtype=np.float64)
    I = float(inertial_number_of_mu(math.tan(theta), mu_s=mu_s, mu_2=mu_2, I_0=I_0))
    return (2.0 / 3.0) * I * math.sqrt(volume_fraction * math.cos(theta)) * (depth**1.5 - np.abs(z) ** 1.5)


def end_wall_friction_mu(z, *, theta, wall_friction, gap):
    r"""The friction coefficient a layer's grains carry between two frictional end walls.

    :math:`\mu(z) = \tan\theta - \mu_w |z| / W` (Jop, Forterre & Pouliquen
    2005; Taberlet et al. 2003), for a hydrostatic pressure, a wall normal
    stress equal to it, and walls at their Coulomb limit :math:`\mu_w`.
    """
    z = np.asarray(z, dtype=np.float64)
    return math.tan(theta) - wall_friction * np.abs(z) / gap


def narrow_channel_flow_angle(*, internal_friction, wall_friction, depth, gap):
    r"""The flow angle of a layer of depth h between walls a gap W apart: :math:`\tan\theta = \mu_i + \mu_w h / W`.

    Taberlet, Richard, Valance, Losert, Pasini, Jenkins & Delannay, PRL 91,
    264301 (2003), "Superstable granular heap in a thin channel".

    Returns
    -------
    float
        theta in radians.

    Examples
    --------
    >>> round(math.degrees(narrow_channel_flow_angle(internal_friction=0.52, wall_friction=0.3, depth=4.0, gap=2.33)), 1)
    46.0
    """
    return math.atan(internal_friction + wall_friction * depth / gap)


# --------------------------------------------------------------------------
# Fits


@dataclass(frozen=True)
class RivalFit:
    """A rival model fitted to a velocity profile.

    Attributes
    ----------
    model : {"local_mu_I", "nonlocal_fluidity"}
    parameters : dict of str to float
        ``mu_s``, ``mu_2``, ``I_0`` and, non-local, ``A``.
    errors : dict of str to float
        Their standard errors from (J^T J)^-1, widened by max(1, chi2_red).
    chi2 : float
    n_points : int
    n_params : int
    converged : bool
    velocity : ndarray
        The fitted model at the fitted rows.
    """

    model: str
    parameters: dict
    errors: dict
    chi2: float
    n_points: int
    n_params: int
    converged: bool
    velocity: np.ndarray = field(repr=False)

    @property
    def chi2_red(self) -> float:
        """chi^2 per degree of freedom."""
        return self.chi2 / max(self.n_points - self.n_params, 1)

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"model": self.model, "parameters": self.parameters, "errors": self.errors, "chi2": self.chi2,
                "chi2_red": self.chi2_red, "n_points": self.n_points, "n_params": self.n_params,
                "converged": self.converged}


def _unpack(x, nonlocal_):
    mu_s = float(x[0])
    mu_2 = mu_s + float(np.exp(x[1]))
    I_0 = float(np.exp(x[2]))
    A = float(np.exp(x[3])) if nonlocal_ else None
    return mu_s, mu_2, I_0, A


def _fit(z_all, mu_all, p_all, fit_mask, v, err, nonlocal_, starts):
    zf = z_all[fit_mask]

    def model_v(x):
        mu_s, mu_2, I_0, A = _unpack(x, nonlocal_)
        if nonlocal_:
            full = nonlocal_fluidity_velocity(z_all, mu_all, p_all, mu_s=mu_s, mu_2=mu_2, I_0=I_0, A=A)
        else:
            full = local_rheology_velocity(z_all, mu_all, p_all, mu_s=mu_s, mu_2=mu_2, I_0=I_0)
        return full[fit_mask]

    def residual(x):
        return (model_v(x) - v) / err

    lower = [0.0, math.log(1e-3), math.log(1e-4)] + ([math.log(1e-3)] if nonlocal_ else [])
    upper = [2.0, math.log(5.0), math.log(1e3)] + ([math.log(1e2)] if nonlocal_ else [])
    scored = sorted((float(np.sum(residual(np.asarray(s)) ** 2)), tuple(s)) for s in starts)
    best = None
    for _, start in scored[:5]:
        x0 = np.clip(np.asarray(start, dtype=float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
        result = least_squares(residual, x0, bounds=(lower, upper), x_scale="jac", max_nfev=400)
        if best is None or result.cost < best.cost:
            best = result
    chi2 = float(2.0 * best.cost)
    k = len(lower)
    n = int(zf.size)
    names = ["mu_s", "mu_2", "I_0"] + (["A"] if nonlocal_ else [])
    mu_s, mu_2, I_0, A = _unpack(best.x, nonlocal_)
    values = {"mu_s": mu_s, "mu_2": mu_2, "I_0": I_0, **({"A": A} if nonlocal_ else {})}
    errors = {name: None for name in names}
    jac = best.jac
    try:
        cov = np.linalg.pinv(jac.T @ jac) * birge_variance(chi2, max(n - k, 1))
        # From the fitted coordinates (mu_s, ln(mu_2 - mu_s), ln I_0, ln A) to the parameters.
        dx = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        errors["mu_s"] = float(dx[0])
        errors["mu_2"] = float(math.sqrt(cov[0, 0] + (mu_2 - mu_s) ** 2 * cov[1, 1] + 2 * (mu_2 - mu_s) * cov[0, 1]))
        errors["I_0"] = float(I_0 * dx[2])
        if nonlocal_:
            errors["A"] = float(A * dx[3])
    except np.linalg.LinAlgError:
        pass
    return RivalFit(model="nonlocal_fluidity" if nonlocal_ else "local_mu_I", parameters=values, errors=errors,
                    chi2=chi2, n_points=n, n_params=k, converged=bool(best.success), velocity=model_v(best.x))


def _check_fit_inputs(z, v, v_err, mu, pressure, rows):
    z, v, v_err, mu, pressure = (np.asarray(a, dtype=np.float64) for a in (z, v, v_err, mu, pressure))
    rows = np.ones(z.size, dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
    if not (z.shape == v.shape == v_err.shape == mu.shape == pressure.shape == rows.shape):
        raise ParameterError("z, v, v_err, mu, pressure and rows must have one shape")
    if np.count_nonzero(rows) < 6:
        raise FitError(f"{int(np.count_nonzero(rows))} rows to fit; a rival's fit needs 6")
    if not np.all(v_err[rows] > 0):
        raise ParameterError("v_err must be > 0 on the rows fitted")
    return z, v, v_err, mu, pressure, rows


def fit_local_rheology(z, v, v_err, mu, pressure, rows=None) -> RivalFit:
    """Fit mu_s, mu_2 and I_0 of local mu(I) to a velocity profile, under its measured stress.

    Parameters
    ----------
    z : ndarray of shape (n,)
        All the depths the stress is known at (the domain of the depth problem).
    v, v_err : ndarray of shape (n,)
        The velocity relative to the bed and its error (sqrt(g d)).
    mu, pressure : ndarray of shape (n,)
        The measured tau / P and P (rho_p g d).
    rows : ndarray of bool, optional
        The rows fitted (default all).

    Returns
    -------
    RivalFit

    Raises
    ------
    FitError
        With fewer than 6 rows.
    """
    z, v, v_err, mu, pressure, rows = _check_fit_inputs(z, v, v_err, mu, pressure, rows)
    layer = mu[rows & (v > 0.1 * np.max(v[rows]))]
    top = float(np.max(layer)) if layer.size else 1.0
    starts = [(mu_s, math.log(dm), math.log(i0)) for mu_s in np.linspace(0.0, max(top - 0.02, 0.05), 12)
              for dm in (0.05, 0.3, 1.5) for i0 in (0.01, 0.1, 1.0, 10.0)]
    return _fit(z, mu, pressure, rows, v[rows], v_err[rows], False, starts)


def fit_nonlocal_fluidity(z, v, v_err, mu, pressure, rows=None, local: RivalFit | None = None) -> RivalFit:
    """Fit mu_s, mu_2, I_0 and A of non-local fluidity to a velocity profile, under its measured stress.

    Starts from the local fit (computed here unless given) with A from 0.01 to 3,
    and from a grid of its own (8 x 3 x 3 x 3 nodes); the five best starts are refined.

    Returns
    -------
    RivalFit
    """
    z, v, v_err, mu, pressure, rows = _check_fit_inputs(z, v, v_err, mu, pressure, rows)
    local = local or fit_local_rheology(z, v, v_err, mu, pressure, rows)
    p = local.parameters
    starts = [(p["mu_s"], math.log(p["mu_2"] - p["mu_s"]), math.log(p["I_0"]), math.log(a))
              for a in (0.01, 0.05, 0.2, 0.5, 1.0, 3.0)]
    layer = mu[rows & (v > 0.1 * np.max(v[rows]))]
    top = float(np.max(layer)) if layer.size else 1.0
    starts += [(mu_s, math.log(dm), math.log(i0), math.log(a)) for mu_s in np.linspace(0.05, max(top, 0.1), 8)
               for dm in (0.1, 0.4, 1.5) for i0 in (0.03, 0.3, 3.0) for a in (0.05, 0.2, 0.8)]
    return _fit(z, mu, pressure, rows, v[rows], v_err[rows], True, starts)


# --------------------------------------------------------------------------
# The comparison


@dataclass(frozen=True)
class ModelScore:
    """One model's score on one profile (the row of ``comparison.csv``, and more).

    Attributes
    ----------
    model : str
    n_params, n_points : int
    chi2, chi2_red, p_value, aic, bic : float
    creep_residual, layer_residual : float or None
        RMS of (model - v) / v_err over the creep rows (below -R of the
        Bonamy-Mills fit) and over the layer rows; None when there are none.
    creep_rows, layer_rows : int
    parameters : dict
    velocity : ndarray
        The model at the fitted rows.
    """

    model: str
    n_params: int
    n_points: int
    chi2: float
    chi2_red: float
    p_value: float
    aic: float
    bic: float
    creep_residual: float | None
    layer_residual: float | None
    creep_rows: int
    layer_rows: int
    parameters: dict
    velocity: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        """JSON-ready (without the velocity)."""
        return {k: getattr(self, k) for k in ("model", "n_params", "n_points", "chi2", "chi2_red", "p_value", "aic",
                                                "bic", "creep_residual", "layer_residual", "creep_rows",
                                                "layer_rows", "parameters")}


def _score(model, k, z, v, err, velocity, creep, parameters) -> ModelScore:
    pull = (velocity - v) / err
    chi2 = float(np.sum(pull**2))
    n = int(z.size)
    dof = max(n - k, 1)

    def rms(mask):
        return float(np.sqrt(np.mean(pull[mask] ** 2))) if np.any(mask) else None

    return ModelScore(model=model, n_params=k, n_points=n, chi2=chi2, chi2_red=chi2 / dof,
                      p_value=chi2_pvalue(chi2, dof), aic=chi2 + 2.0 * k, bic=chi2 + k * math.log(n),
                      creep_residual=rms(creep), layer_residual=rms(~creep), creep_rows=int(np.count_nonzero(creep)),
                      layer_rows=int(np.count_nonzero(~creep)), parameters=parameters, velocity=velocity)


def compare_models(z, v, v_err, mu, pressure, rows) -> dict:
    """Fit Bonamy-Mills (Eq. 11), local mu(I) and non-local fluidity to the same rows, and score them.

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n,)
        Depth, velocity relative to the bed and its error, every row of the profile.
    mu, pressure : ndarray of shape (n,)
        The measured tau / P and P.
    rows : ndarray of bool
        The rows fitted (:func:`model.select_fit_rows`); the depth problems
        are solved on every row below the surface, from the deepest one up
        (v = 0 and, non-local, g = 0 there), since the creep goes on below
        the rows that resolve it.

    Returns
    -------
    dict
        ``scores``: a :class:`ModelScore` per model (in :data:`MODELS`
        order); ``fits``: the Bonamy-Mills :class:`model.ProfileFit` and
        the two :class:`RivalFit`; ``layer_base``, the depth -R that splits
        creep from layer, and where it came from; ``z_fit``, the fitted depths.

    Raises
    ------
    FitError
        If the Bonamy-Mills fit has no parameters (a degenerate profile), or too few rows.
    """
    z, v, v_err, mu, pressure, rows = _check_fit_inputs(z, v, v_err, mu, pressure, rows)
    zf, vf, ef = z[rows], v[rows], v_err[rows]
    bm = fit_profile(zf, vf, ef)
    if bm.gamma0 is None:
        raise FitError(f"the Bonamy-Mills fit has no parameters ({bm.reason}); nothing to compare with")
    domain = z <= 0.0  # the whole bed below the surface: the creep goes on below the rows resolved
    in_domain = rows[domain]
    zd, md, pd = z[domain], mu[domain], pressure[domain]
    local = fit_local_rheology(zd, v[domain], v_err[domain], md, pd, in_domain)
    nonlocal_ = fit_nonlocal_fluidity(zd, v[domain], v_err[domain], md, pd, in_domain, local=local)
    base = -float(bm.R)
    creep = zf < base
    scores = [
        _score("bonamy_mills", 3, zf, vf, ef, bm.velocity(zf), creep,
               {"gamma0": bm.gamma0, "lam": bm.lam, "R": bm.R}),
        _score("local_mu_I", local.n_params, zf, vf, ef, local.velocity, creep, local.parameters),
        _score("nonlocal_fluidity", nonlocal_.n_params, zf, vf, ef, nonlocal_.velocity, creep, nonlocal_.parameters),
    ]
    return {"scores": scores, "fits": {"bonamy_mills": bm, "local_mu_I": local, "nonlocal_fluidity": nonlocal_},
            "layer_base": base, "layer_base_source": "-R of the Bonamy-Mills fit", "z_fit": zf, "v_fit": vf,
            "v_err_fit": ef}


STRESS_INPUT_COLUMNS = ("velocity_rel", "velocity_rel_err", "pressure", "shear_stress", "stress_resolved")


def smooth_stress(z, values, resolved, width):
    """A running mean of `values` over the resolved rows within `width` / 2 of each row (width 0: unchanged).

    The rivals' depth problems take the measured stress; its scatter from row
    to row (a few percent in mu) would otherwise pass straight into their
    velocities, which the chi^2 does not charge them for.
    """
    z, values = np.asarray(z, dtype=np.float64), np.asarray(values, dtype=np.float64)
    if width <= 0:
        return values.copy()
    out = values.copy()
    for k in np.flatnonzero(resolved):
        near = resolved & (np.abs(z - z[k]) <= 0.5 * width + 1e-9)
        out[k] = float(np.mean(values[near]))
    return out


def compare_profile_file(path, *, wall_margin=DEFAULT_WALL_MARGIN, noise_floor=None, smoothing=2.0) -> dict:
    """Read a profile CSV with stress columns and :func:`compare_models` on the rows Bonamy-Mills fits.

    The rows are chosen as :func:`model.fit_profile_file` chooses them in
    the bed frame (below the surface, clear of the drum wall, above the
    noise floor of the sidecar unless `noise_floor` is given), and only
    rows whose stress is resolved (``stress_resolved``) are used. The
    shear stress and the pressure are each smoothed by a running mean over
    `smoothing` grain diameters (:func:`smooth_stress`) before mu = tau / P.

    Returns
    -------
    dict
        :func:`compare_models`'s result, with ``z``, ``mu`` and ``pressure``
        of the whole table, ``rows`` and the ``noise_floor`` used.

    Raises
    ------
    ProfileFormatError
        If the CSV lacks a column of :data:`STRESS_INPUT_COLUMNS` (write it
        with ``postproc.stress.write_stress_profile``).
    """
    table = read_profile_table(path, ("z", *STRESS_INPUT_COLUMNS))
    z = table["z"]
    v, err = table["velocity_rel"], table["velocity_rel_err"]
    pressure, shear = table["pressure"], table["shear_stress"]
    resolved = (table["stress_resolved"] > 0.5) & (z <= 0.0)
    pressure = np.where(resolved, smooth_stress(z, pressure, resolved, smoothing), 0.0)
    shear = np.where(resolved, smooth_stress(z, shear, resolved, smoothing), 0.0)
    mu = np.where(resolved & (pressure > 0), shear / np.where(pressure > 0, pressure, 1.0), 0.0)
    floor = noise_floor if noise_floor is not None else table.sidecar_number("noise_floor")
    selection = select_fit_rows(z, v, err, wall_margin=float(wall_margin), noise_floor=floor)
    rows = selection.mask & resolved
    result = compare_models(z, v, err, mu, pressure, rows)
    result.update({"z": z, "mu": mu, "pressure": pressure, "rows": rows, "noise_floor": floor, "smoothing": smoothing})
    return result
