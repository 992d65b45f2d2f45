r"""What one case measures for the verdicts: each shape of the model against a named alternative.

For one profile and its fit record (:func:`model.fit_profile_file`), this
module measures, each with a statistical error (Birge-scaled) and a
systematic error from the fit window (half the spread over windows moved by
half a margin at either end):

- the flowing layer's straight line against a quadratic: the relative change
  of the slope across the layer, 2 c dz / b (Eq. 11 predicts 0), and the
  layer's slope itself (the shear rate gamma0 that the independence claims
  compare);
- the creep's ln v straight line against a quadratic: the relative change of
  the local decay rate across the creep window (Eq. 11 predicts 0), and the
  decay length against lambda/2 of the same case's fit;
- the volume fraction: a plateau in the layer joined to the bed's plateau by
  an exponential of length L (Eq. 10 predicts L = lambda and the bed at
  nu_c* = 0.64);
- the granular temperature across the layer, ln(T_top / T_bottom) (the
  paper's effective temperature is constant);
- the asymptotic Eq. 11 against the full form, by their chi^2 (both have
  three parameters, so the difference is the difference of their AIC).

The windows: the layer is -R + m < z < -m and the creep z < -R - m, on the
rows the fit used, with m = min(lambda/2, R/4) (as model.regimes does), so
that the crossover at z = -R and the free surface bend neither.
"""

import math

import numpy as np
from scipy.optimize import least_squares

from drumflow.campaign.statistics import (
    Estimate,
    birge_scale,
    chi2_pvalue,
    weighted_polynomial,
)
from model import select_fit_rows
from model.regimes import SIGNIFICANCE

__all__ = ["NU_C", "NU_L", "compare_forms", "measure_case", "relative_curvature"]

NU_C = 0.64
"""The random close packing nu_c* of the paper, the bed's plateau (Eq. 10 with nu_0 = nu_c*)."""
NU_L = 0.55
"""The random loose packing nu_l*, where Phi switches from Phi_M to Phi_m (Eq. 3)."""
MIN_SHAPE_POINTS = 4
"""Fewest rows a quadratic test takes (three coefficients and one degree of freedom)."""


def _spread(values) -> float:
    """Half the spread of the finite values, 0 when fewer than two."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return 0.5 * (max(finite) - min(finite)) if len(finite) > 1 else 0.0


def relative_curvature(z, y, err):
    """2 c dz / b of a weighted quadratic y = a + b (z - zm) + c (z - zm)^2, with its error and the line's chi^2.

    Returns (value, stat_err, p_line, chi2_quadratic, dof_quadratic) or None.
    """
    if z.size < MIN_SHAPE_POINTS:
        return None
    zm = float(np.mean(z))
    span = float(np.ptp(z))
    coef, cov, chi2, dof = weighted_polynomial(z, y, err, 2, zm)
    cov = cov * birge_scale(chi2, dof) ** 2
    _, _, chi2_line, dof_line = weighted_polynomial(z, y, err, 1, zm)
    b, c = coef[1], coef[2]
    if b == 0.0:
        return None
    value = 2.0 * c * span / b
    grad = np.array([-2.0 * c * span / b**2, 2.0 * span / b])
    stat = float(math.sqrt(max(grad @ cov[1:, 1:] @ grad, 0.0)))
    return value, stat, chi2_pvalue(chi2_line, dof_line), chi2, dof


def _slope(z, y, err):
    """Slope of a weighted line and its Birge-scaled error, or None."""
    if z.size < 3:
        return None
    coef, cov, chi2, dof = weighted_polynomial(z, y, err, 1, float(np.mean(z)))
    return float(coef[1]), float(math.sqrt(cov[1, 1]) * birge_scale(chi2, dof))


def _windows(lo, hi, shift):
    """The nominal window and four moved by `shift` at either end."""
    return [(lo, hi), (lo - shift, hi), (lo + shift, hi), (lo, hi - shift), (lo, hi + shift)]


def _rows(z, lo, hi):
    return (z >= lo) & (z <= hi)


def _measure_windowed(z, y, err, windows, measure):
    """`measure` on each window: the nominal result with the spread over the others as systematic error."""
    results = [measure(z[m], y[m], err[m]) for m in (_rows(z, lo, hi) for lo, hi in windows)]
    nominal = results[0]
    if nominal is None:
        return None, results
    spread = _spread([r[0] for r in results if r is not None])
    return (nominal, spread), results


def _nu_profile(z, nu, nu_err, R, lam):
    """Fit nu = nu_l above -R and nu_b - (nu_b - nu_l) exp((z + R) / L) below it: (params, errors, chi2, dof)."""
    if z.size < 5:
        return None
    L0 = max(lam, 0.5)

    def model(p):
        nu_l, nu_b, L = p
        below = z < -R
        out = np.full_like(z, nu_l)
        out[below] = nu_b - (nu_b - nu_l) * np.exp((z[below] + R) / L)
        return out

    start = [float(np.mean(nu[z >= -R])) if np.any(z >= -R) else float(nu.min()), float(nu.max()), L0]
    try:
        sol = least_squares(lambda p: (model(p) - nu) / nu_err, start,
                            bounds=([0.0, 0.0, 1e-3], [1.0, 1.0, 10.0 * max(lam, 1.0) + 20.0]))
    except ValueError:
        return None
    chi2 = float(np.sum(sol.fun**2))
    dof = z.size - 3
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * birge_scale(chi2, dof) ** 2
    except np.linalg.LinAlgError:
        return None
    return sol.x, np.sqrt(np.clip(np.diag(cov), 0.0, None)), chi2, dof


def measure_case(record: dict, table) -> dict:
    """Every shape measurement of one case that the verdicts use.

    Parameters
    ----------
    record : dict
        The case's fit record (asymptotic form), from :func:`model.fit_profile_file`.
    table : drumflow_base.profile_table.ProfileTable
        Its profile, with at least ``z``, ``velocity_rel``, ``velocity_rel_err``,
        ``volume_fraction``, ``volume_fraction_err`` and ``temperature``.

    Returns
    -------
    dict
        JSON-ready. Each measurement is ``{value, stat_err, sys_err, ci95}``
        plus what it rests on, or null with a ``*_reason``.
    """
    out: dict = {"windows": None}
    fit = record.get("fit") or {}
    if record.get("status") != "fitted" or fit.get("R") is None:
        out["reason"] = f"no fitted profile ({record.get('status')}: {record.get('reason')})"
        return out
    R, lam = float(fit["R"]), float(fit["lam"])
    z_all = table["z"]
    v_all, e_all = table["velocity_rel"], table["velocity_rel_err"]
    used = select_fit_rows(z_all, v_all, e_all, wall_margin=record["wall_margin"],
                           noise_floor=record["noise_floor"]).mask
    z, v, e = z_all[used], v_all[used], e_all[used]
    m = min(0.5 * lam, 0.25 * R)
    layer = (-R + m, -m)
    if np.count_nonzero(_rows(z, *layer)) < MIN_SHAPE_POINTS:
        layer = (-R + m, 0.0)
        out["layer_window_note"] = "the layer is too thin to leave out the rows next to the free surface"
    creep_rows = (z < -R - m) & (v > SIGNIFICANCE * e)
    creep = (float(z[creep_rows].min()), -R - m) if creep_rows.any() else None
    out["windows"] = {"layer": list(layer), "creep": None if creep is None else list(creep), "margin": m}
    out["R_over_lambda"] = R / lam
    out["H_over_R"] = None if not record.get("H") else float(record["H"]) / R

    # the flowing layer: line against quadratic, and its slope
    res, _ = _measure_windowed(z, v, e, _windows(*layer, 0.5 * m), relative_curvature)
    if res is None:
        out["layer_curvature"] = None
        out["layer_curvature_reason"] = f"fewer than {MIN_SHAPE_POINTS} rows in the layer window {layer}"
    else:
        (value, stat, p_line, _, dof), sys_ = res
        out["layer_curvature"] = {**Estimate(value, stat, sys_).to_dict(), "p_line": p_line, "dof": dof,
                                  "n_rows": int(np.count_nonzero(_rows(z, *layer)))}
    res, _ = _measure_windowed(z, v, e, _windows(*layer, 0.5 * m), _slope)
    out["layer_slope"] = None if res is None else Estimate(res[0][0], res[0][1], res[1]).to_dict()

    # the creep: ln v straight against quadratic, and its decay length against lambda / 2
    if creep is None:
        out["creep_curvature"] = out["creep_length_ratio"] = None
        out["creep_reason"] = f"no row below z = -R - m = {-R - m:.3g} rises above {SIGNIFICANCE:g} errors"
    else:
        positive = v > SIGNIFICANCE * e
        zc, lnv, lne = z[positive], np.log(v[positive]), e[positive] / v[positive]
        deepest = np.sort(z[creep_rows])
        windows = [creep, (creep[0], creep[1] - 0.5 * m), (creep[0], creep[1] + 0.5 * m)]
        windows += [(deepest[k], creep[1]) for k in (1, 2) if deepest.size > k + MIN_SHAPE_POINTS]
        res, _ = _measure_windowed(zc, lnv, lne, windows, relative_curvature)
        if res is None:
            out["creep_curvature"] = None
            out["creep_reason"] = f"fewer than {MIN_SHAPE_POINTS} creep rows"
        else:
            (value, stat, p_line, _, dof), sys_ = res
            decades = float(np.ptp(lnv[_rows(zc, *creep)]) / math.log(10.0))
            out["creep_curvature"] = {**Estimate(value, stat, sys_).to_dict(), "p_line": p_line, "dof": dof,
                                      "decades": decades, "n_rows": int(np.count_nonzero(_rows(zc, *creep)))}
        res, _ = _measure_windowed(zc, lnv, lne, windows, _slope)
        if res is None or not res[0][0] > 0.0 or not fit.get("lam_err"):
            out["creep_length_ratio"] = None
        else:
            (k, k_err), k_sys = res
            decay, half_lam = 1.0 / k, 0.5 * lam
            ratio = decay / half_lam
            stat = ratio * math.hypot(k_err / k, float(fit["lam_err"]) / lam)
            out["creep_length_ratio"] = {**Estimate(ratio, stat, ratio * k_sys / k).to_dict(),
                                         "decay_length": decay, "half_lambda": half_lam}

    # the volume fraction (Eq. 10)
    nu_cols = {"volume_fraction", "volume_fraction_err"}
    if nu_cols <= set(table.columns):
        nu, nu_err = table["volume_fraction"][used], table["volume_fraction_err"][used]
        deep = max(float(z.min()), -R - 8.0 * lam)
        keep = (z >= deep) & (z <= -m) & (nu_err > 0.0)
        fitted = _nu_profile(z[keep], nu[keep], nu_err[keep], R, lam)
        if fitted is None:
            out["nu"] = None
        else:
            (nu_l, nu_b, L), (nu_l_err, nu_b_err, L_err), chi2, dof = fitted
            ratio = L / lam
            ratio_err = ratio * math.hypot(L_err / L, float(fit["lam_err"] or 0.0) / lam)
            out["nu"] = {"layer_plateau": nu_l, "layer_plateau_err": nu_l_err, "bed_plateau": nu_b,
                         "bed_plateau_err": nu_b_err, "transition_length": L, "transition_length_err": L_err,
                         "transition_over_lambda": Estimate(ratio, ratio_err).to_dict(),
                         "bed_minus_nu_c": Estimate(nu_b - NU_C, nu_b_err).to_dict(),
                         "p_model": chi2_pvalue(chi2, dof), "dof": dof}
    else:
        out["nu"] = None

    # the granular temperature across the layer
    T = table["temperature"][used] if "temperature" in table.columns else None
    if T is not None:
        T_err = table["temperature_err"][used] if "temperature_err" in table.columns else 0.1 * np.abs(T)
        ok = _rows(z, *layer) & (T > 0.0) & (T_err > 0.0)
        res = _slope(z[ok], np.log(T[ok]), T_err[ok] / T[ok]) if np.count_nonzero(ok) >= 3 else None
        out["temperature_log_span"] = None if res is None else {
            **Estimate(res[0] * R, res[1] * R).to_dict(), "T_top": float(T[ok].max()), "T_bottom": float(T[ok].min())}
    else:
        out["temperature_log_span"] = None

    return out


def compare_forms(asymptotic: dict, full: dict) -> dict | None:
    """Eq. 11 against the full form on the same rows: their chi^2 difference (= Delta AIC, both have 3 parameters).

    ``delta_aic_scaled`` divides it by the better fit's reduced chi^2 when
    that exceeds 1, so that errors too small for the data do not make the
    difference look decisive. Positive values prefer Eq. 11. None unless both
    forms fitted.
    """
    a, f = asymptotic.get("fit") or {}, full.get("fit") or {}
    if asymptotic.get("status") != "fitted" or full.get("status") != "fitted":
        return None
    chi2_a, chi2_f = a["chi2_red"] * a["dof"], f["chi2_red"] * f["dof"]
    scale = max(1.0, min(a["chi2_red"], f["chi2_red"]))
    return {"delta_aic": chi2_f - chi2_a, "delta_aic_scaled": (chi2_f - chi2_a) / scale,
            "chi2_red_asymptotic": a["chi2_red"], "chi2_red_full": f["chi2_red"],
            "gamma0_full": f.get("gamma0"), "lam_full": f.get("lam"), "R_full": f.get("R")}
