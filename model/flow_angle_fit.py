r"""The fit of the flow angle to Eq. 14, theta = Phi_M + p Omega: the angle of repose and the slope.

:func:`fit_flow_angle` fits a weighted straight line to the mean flow angles
of a set of rotation rates (the paper's Fig. 2a), with the errors given or
estimated from the scatter, and widens given errors by the Birge ratio.
"""

import math
from dataclasses import dataclass

import numpy as np

from drumflow_base.stats import birge_variance, weighted_line
from model._validate import check_array
from model.errors import FitError, ParameterError

__all__ = [
    "FlowAngleFit",
    "fit_flow_angle",
]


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

