r"""A campaign's fits: Eq. 11 to each case, and the fits that span its cases.

- :func:`fit_case` fits the Bonamy-Mills velocity profile (Eq. 11) to one
  coarse-grained profile, on the rows inside the bed;
- :func:`fit_campaign_cases` fits gamma0 and lambda shared by every case,
  theta against Omega (Eq. 14) in each series of cases that differ in Omega
  alone, and compares the fitted flowing-layer thickness R with Eq. 17,
  R = H (4 Omega / 3 gamma0)^(1/2).

Units are those of the packages: lengths in grain diameters d, rates in
sqrt(g/d), velocities in sqrt(g d); angles are in degrees where the name ends
in ``_deg`` and in radians otherwise.
"""

import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow.campaign.errors import CampaignError
from model import ModelError, fit_campaign, fit_flow_angle, fit_profile, flowing_layer_thickness, resolved_depths
from model.fitting import MIN_POINTS as MIN_FIT_ROWS
from model.regimes import SIGNIFICANCE

__all__ = ["fit_campaign_cases", "fit_case", "fit_rows", "load_case_fits"]


def _read_profiles(csv_path: str | Path) -> tuple[pd.DataFrame, dict]:
    csv_path = Path(csv_path)
    try:
        table = pd.read_csv(csv_path)
        sidecar = json.loads(csv_path.with_suffix(".json").read_text())
    except (OSError, ValueError) as exc:
        raise CampaignError(f"{csv_path}: cannot read the profiles or their sidecar ({exc})") from None
    return table, sidecar


def fit_rows(table: pd.DataFrame, drum_radius: float, wall_margin: float,
             noise_floor: float | None = None) -> np.ndarray:
    """The rows of a profile table that the model describes: inside the bed, clear of the wall, above the floor.

    A row is kept when it lies below the free surface (z <= 0), above
    z = -H, more than `wall_margin` above the deepest row (the grains there
    slip against the wall) and has a positive error bar; with a
    `noise_floor`, the rows from the first depth where the creep falls to
    it are left out too (:func:`model.resolved_depths`, as ``python -m model
    fit`` does).

    Returns
    -------
    ndarray of bool, shape (n_rows,)
    """
    z = table["z"].to_numpy(float)
    err = table["velocity_rel_err"].to_numpy(float)
    rows = (z <= 0.0) & (z > -drum_radius) & (z >= z.min() + wall_margin) & np.isfinite(err) & (err > 0.0)
    if noise_floor and rows.any():
        kept = np.flatnonzero(rows)
        resolved = resolved_depths(z[kept], table["velocity_rel"].to_numpy(float)[kept], err[kept],
                                   noise_floor=float(noise_floor))
        rows[kept[~resolved]] = False
    return rows


def fit_case(csv_path: str | Path, *, omega: float, wall_margin: float = 1.5, form: str = "asymptotic",
             restitution: float | None = None, series: str | None = None) -> dict:
    """Fit Eq. 11 to the bed-frame velocity of one case.

    Parameters
    ----------
    csv_path : path-like
        The case's ``profiles.csv`` (its sidecar ``profiles.json`` beside it).
    omega : float
        The drum's nominal rotation rate, in sqrt(g/d); recorded for the
        campaign fits (Eqs. 14 and 17).
    wall_margin : float
        Depth (d) above the deepest row left out of the fit.
    form : {"asymptotic", "full"}
    restitution : float, optional
        The case's coefficient of restitution, recorded for the campaign's
        verdict on whether gamma0 depends on it.
    series : str, optional
        The case's rotation-rate series (:attr:`Case.series`), recorded for
        the campaign's Eq. 14 fits; cases without one form a single series.

    Returns
    -------
    dict
        JSON-ready: ``status`` ("fitted", "degenerate", "not converged" or
        "failed"), ``reason``, the fit of :meth:`model.ProfileFit.to_dict`
        (when there is one), the case's ``omega``, ``H``, ``theta_deg`` and
        ``theta_err_deg`` from the sidecar, the depth range fitted and
        ``R_eq17`` from the fitted gamma0.
    """
    table, sidecar = _read_profiles(csv_path)
    H = float(sidecar["drum_radius"])
    rows = fit_rows(table, H, wall_margin, sidecar.get("noise_floor"))
    below_floor = int(fit_rows(table, H, wall_margin).sum() - rows.sum())
    z = table["z"].to_numpy(float)[rows]
    out = {
        "profiles": str(csv_path),
        "omega": float(omega),
        "restitution": restitution,
        "series": series,
        "H": H,
        "theta_deg": sidecar.get("theta_deg"),
        "theta_err_deg": sidecar.get("theta_err_deg"),
        "bed_omega": sidecar.get("bed_omega"),
        "noise_floor": sidecar.get("noise_floor"),
        "frame": "bed",
        "equation": "Eq. 11" + (" (full form)" if form == "full" else ""),
        "velocity_column": "velocity_rel",
        "wall_margin": wall_margin,
        "z_range": [float(z.min()), float(z.max())] if z.size else None,
        "n_rows": int(rows.sum()),
        "rows_below_noise_floor": below_floor,
    }
    if z.size < MIN_FIT_ROWS and below_floor:
        top = int(np.argmax(table["z"].to_numpy(float)))
        reason = (f"{csv_path}: {z.size + below_floor} rows inside the bed, {below_floor} of them at or below"
                  f" {SIGNIFICANCE:g} times the larger of their error and the noise floor, from the top row down"
                  f" (top row: v = {table['velocity_rel'].iloc[top]:.3g} +- {table['velocity_rel_err'].iloc[top]:.2g});"
                  " the profile does not resolve its velocity: average over a longer steady window")
        return {**out, "status": "failed", "reason": reason, "fit": None, "R_eq17": None}
    try:
        fit = fit_profile(z, table["velocity_rel"].to_numpy(float)[rows],
                          table["velocity_rel_err"].to_numpy(float)[rows], H=H, form=form)
    except ModelError as exc:
        return {**out, "status": "failed", "reason": str(exc), "fit": None, "R_eq17": None}
    status = "degenerate" if fit.degenerate else ("fitted" if fit.converged else "not converged")
    r17 = None
    if fit.gamma0:
        try:
            r17 = flowing_layer_thickness(H=H, omega=omega, gamma0=fit.gamma0)
        except ModelError:
            r17 = None
    return {**out, "status": status, "reason": fit.reason, "fit": fit.to_dict(), "R_eq17": r17}


def load_case_fits(fit_paths: Sequence[str | Path], names: Sequence[str]) -> list[dict]:
    """The per-case fit records written by :func:`fit_case`, each with its case's name."""
    records = []
    for name, path in zip(names, fit_paths, strict=True):
        record = json.loads(Path(path).read_text())
        record["case"] = name
        records.append(record)
    return records


def _shared_fit(records: list[dict], wall_margin: float, form: str) -> dict:
    profiles = []
    for record in records:
        table, sidecar = _read_profiles(record["profiles"])
        rows = fit_rows(table, record["H"], wall_margin, sidecar.get("noise_floor"))
        if rows.sum() < MIN_FIT_ROWS:
            continue
        profiles.append({
            "z": table["z"].to_numpy(float)[rows],
            "v": table["velocity_rel"].to_numpy(float)[rows],
            "v_err": table["velocity_rel_err"].to_numpy(float)[rows],
            "omega": record["omega"],
            "H": record["H"],
            "frame": "bed",
            "label": record["case"],
        })
    if not profiles:
        return {"status": "failed", "reason": f"no case has a profile with {MIN_FIT_ROWS} rows or more inside the bed"}
    try:
        fit = fit_campaign(profiles, thickness="free", form=form)
    except ModelError as exc:
        return {"status": "failed", "reason": str(exc)}
    out = fit.to_dict()
    out["status"] = "fitted" if fit.converged else "not converged"
    out["reason"] = None if fit.converged else "the optimiser stopped on a bound or did not converge"
    return out


ALL_CASES = "all cases"
"""The series of cases recorded without one."""


def _flow_angle_fit(records: list[dict]) -> dict:
    """Eq. 14 fitted to each rotation-rate series, the series with the most rates first.

    Phi_M and p belong to one drum and one material (p depends on H through
    f'(-H)), so a case of another restitution or radius does not go on the
    same line. The result is the fit of the series with the most rotation
    rates (ties: the first in the campaign), with its ``series`` named, and
    ``by_series`` holding every series' fit.
    """
    groups: dict[str, list[dict]] = {}
    for r in records:
        if r.get("theta_deg") is not None:
            groups.setdefault(r.get("series") or ALL_CASES, []).append(r)
    if not groups:
        return {"status": "failed", "reason": "no case has a flow angle", "series": None, "by_series": {}, "n_rates": 0}
    by_series = {}
    for name, points in groups.items():
        omega = np.array([r["omega"] for r in points], dtype=float)
        theta = np.radians([r["theta_deg"] for r in points])
        err = np.radians([r.get("theta_err_deg") or 0.0 for r in points])
        try:
            fit = fit_flow_angle(omega, theta, err if np.all(err > 0.0) else None)
            by_series[name] = {"status": "fitted", "reason": None, **fit.to_dict()}
        except ModelError as exc:
            by_series[name] = {"status": "failed", "reason": f"series {name}: {exc}"}
        by_series[name]["n_rates"] = len(set(omega.tolist()))
    main = max(by_series, key=lambda name: by_series[name]["n_rates"])
    return {**by_series[main], "series": main, "by_series": by_series}


def _thickness_scaling(records: list[dict], shared: dict) -> dict:
    r"""R against H Omega^(1/2): the slope c of R = c H Omega^(1/2) and what Eq. 17 says it is.

    Eq. 17 gives c = (4 / (3 gamma0))^(1/2), so the fitted slope gives an
    independent gamma0 = 4 / (3 c^2) to compare with the shared fit's.
    """
    R = {p["label"]: (p["R"], p["R_err"]) for p in shared.get("profiles", [])}
    used = [r for r in records if r["case"] in R and R[r["case"]][1] > 0.0]
    if len(used) < 2:
        return {"status": "failed", "reason": f"{len(used)} case(s) with a fitted R; the scaling needs 2"}
    x = np.array([r["H"] * math.sqrt(r["omega"]) for r in used])
    y = np.array([R[r["case"]][0] for r in used])
    s = np.array([R[r["case"]][1] for r in used])
    w = 1.0 / s**2
    c = float(np.sum(w * x * y) / np.sum(w * x * x))
    chi2 = float(np.sum(w * (y - c * x) ** 2))
    dof = len(used) - 1
    c_err = math.sqrt(1.0 / float(np.sum(w * x * x)) * max(1.0, chi2 / dof))
    out = {"status": "fitted", "reason": None, "slope": c, "slope_err": c_err, "chi2_red": chi2 / dof,
           "n_points": len(used), "gamma0_from_slope": 4.0 / (3.0 * c * c),
           "gamma0_from_slope_err": 8.0 * c_err / (3.0 * c**3)}
    gamma0 = shared.get("gamma0")
    out["slope_eq17"] = math.sqrt(4.0 / (3.0 * gamma0)) if gamma0 else None
    return out


def fit_campaign_cases(records: list[dict], *, wall_margin: float = 1.5, form: str = "asymptotic") -> dict:
    """The campaign fits: gamma0 and lambda shared by all cases, Eq. 14, and R against Eq. 17.

    Parameters
    ----------
    records : list of dict
        Per-case fits from :func:`fit_case`, each with a ``case`` name
        (see :func:`load_case_fits`).
    wall_margin, form
        As for :func:`fit_case`.

    Returns
    -------
    dict
        JSON-ready, with ``cases`` (one row per case: omega, H, theta, the
        single-case fit, R of the shared fit and R of Eq. 17 from the shared
        gamma0), ``shared`` (:meth:`model.CampaignFit.to_dict` and a
        ``status``), ``flow_angle`` (Eq. 14: phi_M and p) and
        ``thickness_scaling`` (R = c H Omega^(1/2)). A part that cannot be
        fitted has ``status: "failed"`` and a ``reason`` instead of values.
    """
    if not records:
        raise CampaignError("the campaign has no cases")
    shared = _shared_fit(records, wall_margin, form)
    rows = []
    R_shared = {p["label"]: p for p in shared.get("profiles", [])}
    for r in records:
        fit = r.get("fit") or {}
        row = {
            "case": r["case"], "omega": r["omega"], "H": r["H"], "theta_deg": r.get("theta_deg"),
            "theta_err_deg": r.get("theta_err_deg"), "status": r["status"], "reason": r.get("reason"),
            "gamma0": fit.get("gamma0"), "gamma0_err": fit.get("gamma0_err"), "lam": fit.get("lam"),
            "lam_err": fit.get("lam_err"), "R": fit.get("R"), "R_err": fit.get("R_err"),
            "chi2_red": fit.get("chi2_red"), "restitution": r.get("restitution"),
            "series": r.get("series") or ALL_CASES,
        }
        regimes = fit.get("regimes") or {}
        exponential, linear = regimes.get("exponential") or {}, regimes.get("linear") or {}
        row.update({
            "decay_length": exponential.get("decay_length"), "decay_length_err": exponential.get("decay_length_err"),
            "creep_decades": exponential.get("decades"), "creep_r2": exponential.get("r2"),
            "creep_reason": regimes.get("exponential_reason"),
            "slope": linear.get("slope"), "slope_err": linear.get("slope_err"), "linear_r2": linear.get("r2"),
            "linear_reason": regimes.get("linear_reason"),
        })
        shared_row = R_shared.get(r["case"])
        row["R_shared"] = None if shared_row is None else shared_row["R"]
        row["R_shared_err"] = None if shared_row is None else shared_row["R_err"]
        row["R_eq17_shared"] = None
        if shared.get("gamma0"):
            try:
                row["R_eq17_shared"] = flowing_layer_thickness(H=r["H"], omega=r["omega"], gamma0=shared["gamma0"])
            except ModelError:
                row["R_eq17_shared"] = None
        rows.append(row)
    result = {
        "cases": rows,
        "shared": shared,
        "flow_angle": _flow_angle_fit(records),
        "thickness_scaling": _thickness_scaling(records, shared),
        "form": form,
        "wall_margin": wall_margin,
    }
    return result

