r"""One profile table in, one fit record out: the single path from a profile CSV to its fit.

``python -m model fit``, the workflow's ``fit_profile`` rule and the campaign
fits all go through :func:`fit_profile_file`, so they read a profile with the
same reader (:func:`drumflow_base.profile_table.read_profile_table`), select
its rows with the same rule (:func:`select_fit_rows`) and write the same
record (:data:`RECORD_KEYS`).

The rows the model describes
----------------------------
A row of the profile enters the fit when it lies

1. below the free surface, z <= 0 (the saltating grains above it lie
   outside the model's domain);
2. more than ``wall_margin`` grain diameters above the deepest row of the
   table, which touches the drum wall, where the grains slip;
3. above the noise floor: the fit stops at the first depth, from the
   velocity maximum down, where the creep falls to 3 times the larger of
   its error and the floor (:func:`model.resolved_depths`).

The record
----------
``status`` is the fit's outcome: ``fitted``, ``degenerate`` (no flowing
layer, no creep, or noise only: the reason says which), ``not converged``,
or ``failed`` (too few rows resolve the profile, or the fit could not be
carried out). ``fit`` holds :meth:`model.ProfileFit.to_dict` when there is a
fit, ``comparison`` the model's creep decay length and shear rate against
the model-free regimes, and R against Eq. 17.
"""

import math
from dataclasses import dataclass

import numpy as np

from drumflow_base.profile_table import ProfileFormatError, read_profile_table
from model.equations import drum_rotation_term, flowing_layer_thickness
from model.errors import ModelError, ParameterError
from model.regimes import SIGNIFICANCE, resolved_depths
from model.velocity_fit import MIN_POINTS, fit_profile

__all__ = ["FRAME_COLUMNS", "RECORD_KEYS", "FitRows", "fit_profile_file", "select_fit_rows"]

FRAME_COLUMNS = {"bed": ("velocity_rel", "velocity_rel_err"), "lab": ("velocity", "velocity_err")}
"""The velocity and error columns of each frame: 'bed' fits Eq. 11, 'lab' Eq. 16."""

DEFAULT_WALL_MARGIN = 1.5
"""Depth (d) above the deepest row left out by default: the grains there slip against the drum wall."""

SIDECAR_KEYS = ("theta_deg", "theta_err_deg", "bed_omega", "steady", "steady_reason")
"""What the record copies from the profile's sidecar, for the campaign and the report."""

RECORD_KEYS = (
    "profiles", "sidecar", "frame", "form", "equation", "velocity_column",
    "omega", "omega_source", "H", "H_source", *SIDECAR_KEYS,
    "noise_floor", "noise_floor_source", "wall_margin", "rows", "z_range",
    "status", "reason", "fit", "comparison",
)
"""The keys of a fit record, in order."""


@dataclass(frozen=True)
class FitRows:
    """Which rows of a profile the model describes, and why the others were left out.

    Attributes
    ----------
    mask : ndarray of bool, shape (n_rows,)
        True for the rows fitted.
    above_surface, in_wall_margin, below_noise_floor : int
        Rows left out for each reason, in the order the rule applies them.
    """

    mask: np.ndarray
    above_surface: int
    in_wall_margin: int
    below_noise_floor: int

    def counts(self) -> dict:
        """JSON-ready counts: the rows of the table, those left out and those fitted."""
        return {"total": int(self.mask.size), "above_surface": self.above_surface,
                "in_wall_margin": self.in_wall_margin, "below_noise_floor": self.below_noise_floor,
                "fitted": int(np.count_nonzero(self.mask))}


def select_fit_rows(z, v, v_err, *, wall_margin=DEFAULT_WALL_MARGIN, noise_floor=None) -> FitRows:
    """The rows of a profile the model describes (see the module notes).

    Parameters
    ----------
    z, v, v_err : ndarray of shape (n_rows,)
        Depth (d), the velocity to fit (without the drum term) and its error
        (sqrt(g d)).
    wall_margin : float
        Depth (d) above the deepest row left out, >= 0.
    noise_floor : float or None
        Velocity (sqrt(g d)) below which the creep is not resolved; None or 0
        keeps every row the first two rules keep.

    Returns
    -------
    FitRows

    Raises
    ------
    ParameterError
        If `wall_margin` or `noise_floor` is negative or not finite.

    Examples
    --------
    >>> z = np.array([0.25, -0.25, -0.75, -1.25, -1.75, -2.25, -2.75])
    >>> v = np.array([0.9, 0.8, 0.5, 0.2, 0.05, 1e-3, 2e-3])
    >>> rows = select_fit_rows(z, v, np.full(7, 1e-3), wall_margin=0.5, noise_floor=1e-3)
    >>> rows.mask.tolist(), rows.counts()["below_noise_floor"]
    ([False, True, True, True, True, False, False], 1)
    """
    z, v, v_err = (np.asarray(a, dtype=float) for a in (z, v, v_err))
    if not (math.isfinite(wall_margin) and wall_margin >= 0.0):
        msg = f"wall_margin={wall_margin!r} must be a finite depth >= 0 (grain diameters)"
        raise ParameterError(msg)
    if noise_floor is not None and not (math.isfinite(noise_floor) and noise_floor >= 0.0):
        msg = f"noise_floor={noise_floor!r} must be a finite velocity >= 0 (sqrt(g d))"
        raise ParameterError(msg)
    below = z <= 0.0
    clear = below & (z >= z.min() + wall_margin)
    mask = clear.copy()
    if noise_floor and clear.any():
        kept = np.flatnonzero(clear)
        resolved = resolved_depths(z[kept], v[kept], v_err[kept], noise_floor=float(noise_floor))
        mask[kept[~resolved]] = False
    return FitRows(mask=mask, above_surface=int(np.count_nonzero(~below)),
                   in_wall_margin=int(np.count_nonzero(below & ~clear)),
                   below_noise_floor=int(np.count_nonzero(clear & ~mask)))


def _comparison(fit, omega, H) -> dict:
    """The model's creep decay length and shear rate against the model-free regimes, and R against Eq. 17."""
    exp, lin = fit.regimes.exponential, fit.regimes.linear
    model_decay = None if fit.lam is None else fit.lam / 2.0
    R17 = None
    if fit.gamma0 and omega and H:
        try:
            R17 = flowing_layer_thickness(H=H, omega=omega, gamma0=fit.gamma0)
        except ModelError:
            R17 = None
    return {
        "decay_length_model": model_decay,
        "decay_length_measured": None if exp is None else exp.decay_length,
        "decay_length_ratio": None if (exp is None or model_decay is None) else exp.decay_length / model_decay,
        "slope_model": fit.gamma0,
        "slope_measured": None if lin is None else lin.slope,
        "slope_ratio": None if (lin is None or not fit.gamma0) else lin.slope / fit.gamma0,
        "R_eq17": R17,
        "R_over_R_eq17": None if (R17 is None or fit.R is None) else fit.R / R17,
    }


def _given(value, table, key):
    """A value given by the caller, else the sidecar's, with where it came from."""
    if value is not None:
        return float(value), "given"
    value = table.sidecar_number(key)
    return value, (None if value is None else "sidecar")


def fit_profile_file(path, *, omega=None, H=None, form="asymptotic", frame="bed",
                     wall_margin=DEFAULT_WALL_MARGIN, noise_floor=None) -> dict:
    r"""Fit the model to one profile CSV (with its sidecar) and return its fit record.

    Parameters
    ----------
    path : path-like
        A profile CSV (:mod:`drumflow_base.profile_table`).
    omega : float, optional
        Drum rotation rate (sqrt(g/d)); default the sidecar's ``omega``. Used
        for R of Eq. 17, and by Eq. 16 in the lab frame.
    H : float, optional
        Drum radius (d); default the sidecar's ``drum_radius``.
    form : {"asymptotic", "full"}
        The profile form of :func:`model.velocity_profile`.
    frame : {"bed", "lab"}
        "bed" fits Eq. 11 to ``velocity_rel`` (the lab velocity less the
        bed's measured rigid rotation); "lab" fits Eq. 16 to ``velocity`` and
        needs `omega` and `H`.
    wall_margin : float
        Depth (d) above the deepest row left out of the fit.
    noise_floor : float, optional
        Default the sidecar's ``noise_floor``; 0 keeps every row.

    Returns
    -------
    dict
        JSON-ready, with the keys :data:`RECORD_KEYS`.

    Raises
    ------
    ProfileFormatError
        If the CSV or its sidecar cannot be read, or a row below the surface
        has an error bar <= 0.
    ParameterError
        If an argument is outside its domain, or the lab frame lacks `omega`
        or `H`.
    """
    if form not in ("asymptotic", "full"):
        msg = f"form={form!r} must be 'asymptotic' or 'full'"
        raise ParameterError(msg)
    if frame not in FRAME_COLUMNS:
        msg = f"frame={frame!r} must be 'bed' or 'lab'"
        raise ParameterError(msg)
    v_col, err_col = FRAME_COLUMNS[frame]
    table = read_profile_table(path, ("z", v_col, err_col))
    omega, omega_source = _given(omega, table, "omega")
    H, H_source = _given(H, table, "drum_radius")
    floor, floor_source = _given(noise_floor, table, "noise_floor")
    for name, value in (("omega", omega), ("H", H)):
        if value is not None and not (math.isfinite(value) and value > 0.0):
            msg = f"{name}={value!r} must be a finite number > 0"
            raise ParameterError(msg)
    if frame == "lab" and (omega is None or H is None):
        msg = "the lab frame (Eq. 16) needs omega and H (or 'omega' and 'drum_radius' in the sidecar)"
        raise ParameterError(msg)
    z, v, err = table["z"], table[v_col], table[err_col]
    below = np.flatnonzero(z <= 0.0)
    if below.size and not np.all(err[below] > 0.0):
        i = below[int(np.argmin(err[below]))]
        msg = f"{table.path}: column {err_col!r} has {float(err[i])!r} on line {i + 2}; error bars must be > 0"
        raise ProfileFormatError(msg)
    y = v - (drum_rotation_term(z, omega, H) if frame == "lab" else 0.0)
    rows = select_fit_rows(z, y, err, wall_margin=float(wall_margin), noise_floor=floor)
    fitted = rows.mask
    equation = ("Eq. 16" if frame == "lab" else "Eq. 11") + (" (full form)" if form == "full" else "")
    record = {
        "profiles": str(table.path),
        "sidecar": None if table.sidecar_path is None else str(table.sidecar_path),
        "frame": frame, "form": form, "equation": equation, "velocity_column": v_col,
        "omega": omega, "omega_source": omega_source, "H": H, "H_source": H_source,
        **{key: table.sidecar.get(key) for key in SIDECAR_KEYS},
        "noise_floor": floor, "noise_floor_source": floor_source, "wall_margin": float(wall_margin),
        "rows": rows.counts(),
        "z_range": [float(z[fitted].min()), float(z[fitted].max())] if fitted.any() else None,
    }
    n = int(np.count_nonzero(fitted))
    if n < MIN_POINTS:
        top = int(np.argmax(np.where(z <= 0.0, z, -np.inf)))
        reason = (f"{table.path}: {n} row(s) to fit, a fit needs {MIN_POINTS}: of {rows.mask.size} rows,"
                  f" {rows.above_surface} lie above the surface, {rows.in_wall_margin} within {wall_margin:g} d"
                  f" of the wall and {rows.below_noise_floor} at or below {SIGNIFICANCE:g} times the larger of"
                  f" their error and the noise floor {floor or 0:.2g} (top row: v = {y[top]:.3g} +- {err[top]:.2g})")
        if rows.below_noise_floor:
            reason += "; the profile does not resolve its velocity: average over a longer steady window"
        return {**record, "status": "failed", "reason": reason, "fit": None, "comparison": None}
    try:
        if frame == "lab":
            fit = fit_profile(z[fitted], v[fitted], err[fitted], omega=omega, H=H, form=form)
        else:
            # Eq. 11 needs no drum radius: the depth to the wall exceeds H when
            # the surface lies above the axis, which a bound R < H would refuse.
            fit = fit_profile(z[fitted], y[fitted], err[fitted], form=form)
    except ModelError as exc:
        return {**record, "status": "failed", "reason": f"{table.path}: {exc}", "fit": None, "comparison": None}
    status = "degenerate" if fit.degenerate else ("fitted" if fit.converged else "not converged")
    return {**record, "status": status, "reason": fit.reason, "fit": fit.to_dict(),
            "comparison": _comparison(fit, omega, H)}
