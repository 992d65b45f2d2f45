r"""A campaign's fits: Eq. 11 to each case, and the fits that span its cases.

- :func:`fit_across_cases` fits gamma0 and lambda shared by every case,
  theta against Omega (Eq. 14) in each series of cases that differ in Omega
  alone, and compares the fitted flowing-layer thickness R with Eq. 17,
  R = H (4 Omega / 3 gamma0)^(1/2).

Units are those of the packages: lengths in grain diameters d, rates in
sqrt(g/d), velocities in sqrt(g d); angles are in degrees where the name ends
in ``_deg`` and in radians otherwise.
"""

import math

import numpy as np

from drumflow.campaign.errors import CampaignError
from drumflow_base.profile_table import read_profile_table
from drumflow_base.stats import birge_variance
from model import (
    ModelError,
    fit_flow_angle,
    fit_profiles_jointly,
    flowing_layer_thickness,
    select_fit_rows,
)
from model.velocity_fit import MIN_POINTS

__all__ = ["fit_across_cases"]


# --- the campaign ---------------------------------------------------------------------------


def _shared_fit(records: list[dict], form: str) -> dict:
    """gamma0 and lambda shared by every case, one R each (the paper's Fig. 2b procedure).

    Each profile enters on the rows its own fit used (:func:`model.select_fit_rows`
    with the record's wall margin and noise floor).
    """
    profiles = []
    for record in records:
        table = read_profile_table(record["profiles"], ("z", "velocity_rel", "velocity_rel_err"))
        z, v, err = table["z"], table["velocity_rel"], table["velocity_rel_err"]
        rows = select_fit_rows(z, v, err, wall_margin=record["wall_margin"], noise_floor=record["noise_floor"]).mask
        if rows.sum() < MIN_POINTS:
            continue
        profiles.append({
            "z": z[rows],
            "v": v[rows],
            "v_err": err[rows],
            "omega": record["omega"],
            "H": record["H"],
            "frame": "bed",
            "label": record["case"],
        })
    if not profiles:
        return {"status": "failed", "reason": f"no case has a profile with {MIN_POINTS} rows or more inside the bed"}
    try:
        fit = fit_profiles_jointly(profiles, thickness="free", form=form)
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
        # a case without a theta error cannot be weighed: it is left out, not the series' errors
        if r.get("theta_deg") is not None and (r.get("theta_err_deg") or 0.0) > 0.0:
            groups.setdefault(r.get("series") or ALL_CASES, []).append(r)
    if not groups:
        return {"status": "failed", "reason": "no case has a flow angle", "series": None, "by_series": {}, "n_rates": 0}
    by_series = {}
    for name, points in groups.items():
        omega = np.array([r["omega"] for r in points], dtype=float)
        theta = np.radians([r["theta_deg"] for r in points])
        err = np.radians([r["theta_err_deg"] for r in points])
        try:
            fit = fit_flow_angle(omega, theta, err)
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
    c_err = math.sqrt(1.0 / float(np.sum(w * x * x)) * birge_variance(chi2, dof))
    out = {"status": "fitted", "reason": None, "slope": c, "slope_err": c_err, "chi2_red": chi2 / dof,
           "n_points": len(used), "gamma0_from_slope": 4.0 / (3.0 * c * c),
           "gamma0_from_slope_err": 8.0 * c_err / (3.0 * c**3)}
    gamma0 = shared.get("gamma0")
    out["slope_eq17"] = math.sqrt(4.0 / (3.0 * gamma0)) if gamma0 else None
    return out


def fit_across_cases(records: list[dict], *, form: str = "asymptotic") -> dict:
    """The campaign fits: gamma0 and lambda shared by all cases, Eq. 14, and R against Eq. 17.

    Parameters
    ----------
    records : list of dict
        Per-case fit records (:func:`model.fit_profile_file`), each with its
        case's ``case`` name and, optionally, ``restitution`` and ``series``.
    form : {"asymptotic", "full"}
        The profile form of the shared fit.

    Returns
    -------
    dict
        JSON-ready, with ``cases`` (one row per case: omega, H, theta, the
        single-case fit, R of the shared fit and R of Eq. 17 from the shared
        gamma0), ``shared`` (:meth:`model.JointFit.to_dict` and a
        ``status``), ``flow_angle`` (Eq. 14: phi_M and p) and
        ``thickness_scaling`` (R = c H Omega^(1/2)). A part that cannot be
        fitted has ``status: "failed"`` and a ``reason`` instead of values.
    """
    if not records:
        raise CampaignError("the campaign has no cases")
    shared = _shared_fit(records, form)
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
    }
    return result

