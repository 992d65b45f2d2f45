r"""What one case measures for the verdicts: each shape of the model against named alternatives.

For one profile and its fit record (:func:`model.fit_profile_file`), this
module measures, each with its statistical error (Birge-scaled when the
scatter exceeds the error bars), on windows fixed by the physics rather
than tuned to the data:

- the flowing layer on [-R + lambda/2, -lambda/2], where Eq. 11 is a
  straight line whatever the dropped e^(-R/lambda) terms: the relative
  change of the shear rate across it, 2 c dz / b of a quadratic (Eq. 11
  predicts 0), and Delta AIC of the line against three named alternatives,
  a shear rate varying linearly across the layer (the quadratic), Bagnold's
  shear ~ depth^(1/2) and the full form's fall near the surface;
- the layer's line extrapolated to z = -R, an independent lambda: Eq. 11 has
  v(-R) = gamma0 lambda / 2;
- the creep from below -R - lambda/2 (clear of the crossover) down to the
  deepest row that rises 3 errors above zero: the stretched exponential
  v = A exp(-(d / l)^beta), d the depth below the window's top (beta = 1
  is the exponential of Eq. 11, beta = 2 a Gaussian), the relative change of
  the decay rate across the window, its decay length against lambda/2 of
  the same case's fit and against the layer's lambda, and Delta AIC of the
  exponential against a Gaussian;
- the volume fraction: a plateau in the layer joined to the bed's plateau by
  an exponential of length L (Eq. 10 predicts L = lambda and a ratio of the
  plateaus nu_l* / nu_c*), and the bed's plateau against a static bed of the
  same confinement (:func:`confined_packing`);
- the granular temperature across the layer, ln(T_top / T_bottom), as an
  observation (the paper's T is a global effective temperature);
- the asymptotic Eq. 11 against the full form, by their chi^2 (both have
  three parameters, so the difference is the difference of their AIC).

The window ends are functions of R and lambda, not moved by hand, so the
judge adds no window systematic: a spread over moved windows is mostly the
rows' own noise counted a second time.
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
from drumflow_base.stats import birge_variance, weighted_linear_fit
from model import select_fit_rows
from model.equations import velocity_shape
from model.regimes import SIGNIFICANCE

__all__ = ["NU_C", "NU_L", "compare_forms", "confined_packing", "creep_window", "layer_window", "measure_case",
           "relative_curvature", "stretched_exponential"]

NU_C = 0.64
"""The random close packing nu_c* of the paper, the bed's plateau (Eq. 10 with nu_0 = nu_c*)."""
NU_L = 0.55
"""The random loose packing nu_l*, where Phi switches from Phi_M to Phi_m (Eq. 3)."""
MIN_SHAPE_POINTS = 4
"""Fewest rows a quadratic test takes (three coefficients and one degree of freedom)."""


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


def layer_window(R: float, lam: float) -> tuple[float, float]:
    """The flowing layer's window, [-R + lambda/2, -lambda/2]: clear of the crossover and of the free surface.

    Examples
    --------
    >>> layer_window(10.0, 2.0)
    (-9.0, -1.0)
    """
    return -R + 0.5 * lam, -0.5 * lam


def creep_window(z, v, err, R: float, lam: float) -> tuple[float, float] | None:
    """The creep's window: from the deepest row that rises 3 errors above zero up to -R - lambda/2, or None.

    Examples
    --------
    >>> z = np.array([-20.0, -15.0, -12.0, -9.0])
    >>> creep_window(z, np.array([1e-5, 1e-3, 1e-2, 1.0]), np.full(4, 1e-4), 8.0, 2.0)
    (-15.0, -9.0)
    """
    top = -R - 0.5 * lam
    rows = (z <= top) & (v > SIGNIFICANCE * err)
    if not rows.any():
        return None
    return float(z[rows].min()), top


def confined_packing(gap: float) -> float:
    """Volume fraction of two close-packed monolayers of unit spheres between walls `gap` d apart.

    A triangular monolayer holds 2/sqrt(3) spheres of volume pi/6 per unit
    area; two of them fill a gap of `gap` diameters. For the paper's
    2.33 d: 0.519, against the bulk random close packing 0.64 (the bed's
    plateau in such a drum measures confinement, not nu_c*).

    Examples
    --------
    >>> round(confined_packing(2.33), 3)
    0.519
    """
    return 2.0 * (2.0 / math.sqrt(3.0)) * (math.pi / 6.0) / gap


def _layer_alternatives(z, v, err, R, lam, chi2_line, chi2_quad):
    """Delta AIC of each named alternative minus the line, in units of the better reduced chi^2 (> 0: the line wins)."""
    dof = z.size - 2
    red = max(1.0, chi2_line / dof) if dof > 0 else 1.0
    ones = np.ones_like(z)
    _, _, bagnold, _ = weighted_linear_fit(np.column_stack([ones, (-z) ** 1.5]), v, err)
    _, _, full, _ = weighted_linear_fit(np.column_stack([ones, velocity_shape(z, lam, R, "full")]), v, err)
    return {
        "linear_shear": (chi2_quad + 2.0 - chi2_line) / red,
        "bagnold": (bagnold - chi2_line) / red,
        "full_form_surface": (full - chi2_line) / red,
    }


def stretched_exponential(d, lnv, lnv_err):
    """Fit ln v = ln A - (d / l)^beta on depths d >= 0 below the creep window's top: beta, its error, chi^2, dof.

    beta = 1 is an exponential (whatever the origin of d), beta = 2 a
    Gaussian centred at the window's top. Returns None when the fit fails
    or has no degree of freedom.

    Examples
    --------
    An exact exponential of decay length 1.3 gives beta = 1:

    >>> d = np.linspace(0.0, 6.0, 13)
    >>> beta, err, chi2, dof = stretched_exponential(d, 0.5 - d / 1.3, np.full(13, 0.01))
    >>> round(beta, 6), dof
    (1.0, 10)
    """
    if d.size < 4:
        return None
    scale = max(float(np.ptp(d)), 1e-9)
    slope = -np.polyfit(d, lnv, 1)[0]
    start = [float(lnv.max()), math.log(max(1.0 / max(slope, 1e-6), 1e-3)), 1.0]

    def resid(p):
        return (p[0] - (d / math.exp(p[1])) ** p[2] - lnv) / lnv_err

    try:
        sol = least_squares(resid, start, bounds=([-np.inf, math.log(1e-3 * scale), 0.2], [np.inf, math.log(1e3 * scale), 5.0]))
    except ValueError:
        return None
    chi2 = float(np.sum(sol.fun**2))
    dof = d.size - 3
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * birge_variance(chi2, dof)
    except np.linalg.LinAlgError:
        return None
    err = float(math.sqrt(cov[2, 2])) if cov[2, 2] >= 0.0 else math.nan
    if not math.isfinite(err):
        return None
    return float(sol.x[2]), err, chi2, dof


def _slope(z, y, err):
    """Slope of a weighted line and its Birge-scaled error, or None."""
    if z.size < 3:
        return None
    coef, cov, chi2, dof = weighted_polynomial(z, y, err, 1, float(np.mean(z)))
    return float(coef[1]), float(math.sqrt(cov[1, 1]) * birge_scale(chi2, dof))


def _rows(z, lo, hi):
    return (z >= lo) & (z <= hi)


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
    layer = layer_window(R, lam)
    in_layer = _rows(z, *layer)
    creep = creep_window(z, v, e, R, lam)
    out["windows"] = {"layer": list(layer), "creep": None if creep is None else list(creep)}
    out["R_over_lambda"] = R / lam
    out["H_over_R"] = None if not record.get("H") else float(record["H"]) / R

    # the flowing layer: line against a quadratic and the named alternatives, its slope and its lambda
    n_layer = int(np.count_nonzero(in_layer))
    curvature = relative_curvature(z[in_layer], v[in_layer], e[in_layer]) if n_layer >= MIN_SHAPE_POINTS else None
    if curvature is None:
        out["layer_curvature"] = out["layer_slope"] = out["layer_lambda"] = None
        out["layer_curvature_reason"] = (f"{n_layer} row(s) in the layer window [{layer[0]:.3g}, {layer[1]:.3g}]"
                                         f" = [-R + lambda/2, -lambda/2] (need {MIN_SHAPE_POINTS})")
    else:
        value, stat, p_line, chi2_quad, dof = curvature
        zl, vl, el = z[in_layer], v[in_layer], e[in_layer]
        z0 = float(np.mean(zl))
        coef, cov, chi2_line, dof_line = weighted_polynomial(zl, vl, el, 1, z0)
        cov = cov * birge_variance(chi2_line, dof_line)
        alternatives = _layer_alternatives(zl, vl, el, R, lam, chi2_line, chi2_quad)
        out["layer_curvature"] = {**Estimate(value, stat).to_dict(), "p_line": p_line, "dof": dof, "n_rows": n_layer,
                                  "delta_aic": alternatives}
        out["layer_slope"] = Estimate(float(coef[1]), float(math.sqrt(cov[1, 1]))).to_dict()
        # v(-R) = gamma0 lambda / 2 on the line: lambda_layer = 2 v(-R) / slope
        a, b = float(coef[0]), float(coef[1])
        at_R = a + b * (-R - z0)
        if b > 0.0 and at_R > 0.0:
            lam_layer = 2.0 * at_R / b
            grad = np.array([2.0 / b, 2.0 * (-R - z0) / b - 2.0 * at_R / b**2])
            var = float(grad @ cov @ grad) + (2.0 * float(fit.get("R_err") or 0.0)) ** 2
            out["layer_lambda"] = Estimate(lam_layer, math.sqrt(max(var, 0.0))).to_dict()
        else:
            out["layer_lambda"] = None

    # the creep: a stretched exponential, the curvature of ln v, its decay length against two lambdas
    out["creep_stretch"] = out["creep_curvature"] = out["creep_length_ratio"] = None
    if creep is None:
        out["creep_reason"] = (f"no row below z = -R - lambda/2 = {-R - 0.5 * lam:.3g} rises above"
                               f" {SIGNIFICANCE:g} errors")
    else:
        rows = _rows(z, *creep) & (v > SIGNIFICANCE * e)
        zc, lnv, lne = z[rows], np.log(v[rows]), e[rows] / v[rows]
        decades = float(np.ptp(lnv) / math.log(10.0)) if zc.size else 0.0
        curvature = relative_curvature(zc, lnv, lne)
        stretched = stretched_exponential(creep[1] - zc, lnv, lne)
        if curvature is None or stretched is None:
            out["creep_reason"] = f"{zc.size} creep row(s) in [{creep[0]:.3g}, {creep[1]:.3g}] (need {MIN_SHAPE_POINTS})"
        else:
            value, stat, p_line, chi2_quad, dof = curvature
            _, _, chi2_line, dof_line = weighted_polynomial(zc, lnv, lne, 1, float(np.mean(zc)))
            red = max(1.0, chi2_line / dof_line) if dof_line > 0 else 1.0
            gaussian_design = np.column_stack([np.ones_like(zc), (creep[1] - zc) ** 2])
            _, _, gaussian, _ = weighted_linear_fit(gaussian_design, lnv, lne)
            beta, beta_err, chi2_stretch, _ = stretched
            delta_aic = {"gaussian": (gaussian - chi2_line) / red,
                         "stretched_exponential": (chi2_stretch + 2.0 - chi2_line) / red}
            common = {"decades": decades, "n_rows": int(zc.size), "delta_aic": delta_aic}
            out["creep_stretch"] = {**Estimate(beta, beta_err).to_dict(), **common}
            out["creep_curvature"] = {**Estimate(value, stat).to_dict(), "p_line": p_line, "dof": dof, **common}
            k = _slope(zc, lnv, lne)
            if k is not None and k[0] > 0.0 and fit.get("lam_err"):
                decay, half_lam = 1.0 / k[0], 0.5 * lam
                ratio = decay / half_lam
                stat = ratio * math.hypot(k[1] / k[0], float(fit["lam_err"]) / lam)
                out["creep_length_ratio"] = {**Estimate(ratio, stat).to_dict(), "decay_length": decay,
                                             "decay_length_err": k[1] / k[0] ** 2, "half_lambda": half_lam}
                layer_lam = out.get("layer_lambda")
                if layer_lam is not None:
                    ratio = decay / (0.5 * layer_lam["value"])
                    stat = ratio * math.hypot(k[1] / k[0], layer_lam["stat_err"] / layer_lam["value"])
                    out["creep_over_layer_lambda"] = {**Estimate(ratio, stat).to_dict(), "decay_length": decay,
                                                      "half_layer_lambda": 0.5 * layer_lam["value"]}

    # the volume fraction (Eq. 10)
    nu_cols = {"volume_fraction", "volume_fraction_err"}
    if nu_cols <= set(table.columns):
        nu, nu_err = table["volume_fraction"][used], table["volume_fraction_err"][used]
        deep = max(float(z.min()), -R - 8.0 * lam)
        keep = (z >= deep) & (z <= layer[1]) & (nu_err > 0.0)
        fitted = _nu_profile(z[keep], nu[keep], nu_err[keep], R, lam)
        if fitted is None:
            out["nu"] = None
        else:
            (nu_l, nu_b, L), (nu_l_err, nu_b_err, L_err), chi2, dof = fitted
            ratio = L / lam
            ratio_err = ratio * math.hypot(L_err / L, float(fit["lam_err"] or 0.0) / lam)
            plateaus = nu_l / nu_b
            plateaus_err = plateaus * math.hypot(nu_l_err / nu_l, nu_b_err / nu_b)
            gap = (table.sidecar or {}).get("drum_thickness")
            confined = confined_packing(float(gap)) if gap else None
            out["nu"] = {"layer_plateau": nu_l, "layer_plateau_err": nu_l_err, "bed_plateau": nu_b,
                         "bed_plateau_err": nu_b_err, "transition_length": L, "transition_length_err": L_err,
                         "transition_over_lambda": Estimate(ratio, ratio_err).to_dict(),
                         "layer_over_bed": Estimate(plateaus, plateaus_err).to_dict(),
                         "bed_minus_nu_c": Estimate(nu_b - NU_C, nu_b_err).to_dict(),
                         "gap": gap, "confined_packing": confined,
                         "bed_over_confined": None if confined is None else nu_b / confined,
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
