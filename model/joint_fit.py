r"""The joint fit of a set of profiles: gamma0 and lambda shared, R per profile (the paper's Fig. 2b).

:func:`fit_profiles_jointly` fits all points of all profiles at once, with
the weighting, the solver and the error bars of the single-profile fit
(:mod:`model.velocity_fit`, whose module docstring gives the method); R is
free per profile or tied to the flux condition (Eq. 17).
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from drumflow_base.stats import birge_variance
from model._validate import check_drum, check_form
from model.equations import drum_rotation_term, velocity_shape, flowing_layer_thickness
from model.errors import FitError, ParameterError
from model.velocity_fit import LAM_MIN, check_profile, fit_profile, jacobian_covariance, solve_bounded

__all__ = [
    "JointFit",
    "JointProfile",
    "fit_profiles_jointly",
]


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
        z, v, v_err = check_profile(fields["z"], fields["v"], fields["v_err"], H)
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
        lower = np.concatenate([[0.0, LAM_MIN], np.zeros(k)])
        upper = np.concatenate([[np.inf, np.inf], R_max])
    else:
        x0 = np.array([g0, lam0])
        # gamma0 must keep every flowing layer inside its drum: Eq. 17 needs gamma0 > 4 omega / 3
        g_min = max(4.0 * d["omega"] / 3.0 for d in data) * (1.0 + 1e-6)
        x0[0] = max(x0[0], 2.0 * g_min)
        lower = np.array([g_min, LAM_MIN])
        upper = np.array([np.inf, np.inf])
    sol = solve_bounded(residuals, np.clip(x0, lower + 1e-12, np.where(np.isfinite(upper), upper * (1 - 1e-9), np.inf)), lower, upper)
    n_total = sum(d["z"].size for d in data)
    dof = n_total - sol.x.size
    if dof <= 0:
        msg = f"the campaign has {n_total} points for {sol.x.size} parameters"
        raise FitError(msg)
    chi2_red = sol.chi2 / dof
    cov = jacobian_covariance(sol.jac)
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

