r"""The verdicts on the model's claims: a table of claims keyed by id, and one judge per claim.

Each claim of Bonamy & Mills (EPL 2003) is a :class:`Claim` in :data:`CLAIMS`:
its id, the paper's statement and equation, the measured quantity and its
prediction, the tolerance it is judged against (a field of :class:`Settings`,
which a config's ``verdicts:`` block overrides) and its ``judge_*`` function.

A judge takes the campaign's cases (built by :mod:`drumflow.campaign.judge`:
each with its fit records, its shape measurements from
:mod:`drumflow.campaign.shapes` and its preconditions) and returns one row of
the verdict table: ``holds``, ``fails`` or ``inconclusive`` from the 95%
interval of the measured deviation against the tolerance
(:func:`drumflow.campaign.statistics.verdict_from_interval`), or ``not
tested`` when the campaign does not vary what the claim is about. An
inconclusive verdict says in ``decide_with`` what would decide it and what it
costs. Cases that fail a precondition a claim needs are left out of it, with
the reason in ``evidence``.
"""

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace

import numpy as np
from scipy.optimize import least_squares

from dem_cases.regimes import FROUDE_CASCADING, FROUDE_CATARACTING
from drumflow.campaign.errors import CampaignError
from drumflow.campaign.statistics import (
    Estimate,
    birge_scale,
    chi2_pvalue,
    decide_factor,
    verdict_from_interval,
    weighted_mean,
    weighted_polynomial,
)

__all__ = ["CLAIMS", "VERDICT_COLUMNS", "Claim", "Settings", "judge_claims"]

VERDICT_COLUMNS = ("claim_id", "claim", "measured", "uncertainty", "prediction", "tolerance", "criterion",
                   "verdict", "assumptions", "domain", "decide_with", "evidence")
"""The columns of verdicts.csv, in order."""


@dataclass(frozen=True)
class Settings:
    """The named tolerances of the verdicts and the thresholds of the preconditions (docs/verdicts.md gives the reasons).

    Tolerances: the largest deviation of the measured quantity from its
    prediction that still agrees with the model.
    """

    creep_curvature: float = 0.3
    """Relative change of the creep's decay rate across the decades fitted."""
    creep_length: float = 0.15
    """Relative deviation of the creep decay length from lambda/2."""
    layer_curvature: float = 0.2
    """Relative change of the layer's shear rate across the layer."""
    gamma0_change: float = 0.1
    """Relative change of gamma0 over the range of R, theta or restitution the campaign spans."""
    eq14_exponent: float = 0.25
    """Deviation of alpha in theta = Phi_M + p Omega^alpha from 1."""
    eq17_omega_exponent: float = 0.15
    """Deviation of the exponent of Omega in R from 1/2."""
    eq17_H_exponent: float = 0.2
    """Deviation of the exponent of H in R from 1."""
    eq17_prefactor: float = 0.25
    """Relative deviation of R / (H Omega^(1/2)) from (4 / (3 gamma0))^(1/2)."""
    nu_transition: float = 0.5
    """Relative deviation of the volume fraction's transition length from lambda."""
    nu_bed: float = 0.04
    """Deviation of the bed's volume fraction from nu_c* = 0.64."""
    temperature_log_span: float = math.log(2.0)
    """|ln(T_top / T_bottom)| across the flowing layer: a factor 2."""
    surface_shear_delta_aic: float = 4.0
    """Summed Delta AIC (in units of the better fit's reduced chi^2) that prefers one form."""
    creep_nonlocal_delta_chi2: float = 4.0
    """Summed creep chi^2 difference, local mu(I) minus non-local fluidity, that tells them apart."""
    froude_rolling_max: float = FROUDE_CASCADING
    """Omega^2 H up to which the surface stays flat at the centre: measured here, it turns S-shaped from 0.03
    (dem_cases.regimes, docs/stability.md, H = 10 d; Mellmann 2001 puts the end of rolling near 1e-2)."""
    froude_cascading_max: float = FROUDE_CATARACTING
    """Omega^2 H from which grains fly across the drum (dem_cases.regimes, measured): cataracting."""
    H_over_R_min: float = 3.0
    """H >> R, as Eq. 17 assumes."""
    R_over_lambda_min: float = 1.0
    """R >> lambda, as Eq. 11 assumes."""

    @classmethod
    def from_config(cls, block: Mapping | None) -> "Settings":
        """Settings from a config's ``verdicts:`` block (missing names keep their defaults).

        Raises
        ------
        CampaignError
            On an unknown name or a value that is not a finite number > 0.
        """
        known = {f.name for f in fields(cls)}
        values = {}
        for key, value in (block or {}).items():
            if key not in known:
                msg = f"verdicts.{key}: unknown tolerance (known: {', '.join(sorted(known))})"
                raise CampaignError(msg)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (math.isfinite(value) and value > 0):
                msg = f"verdicts.{key}={value!r}: allowed: a finite number > 0"
                raise CampaignError(msg)
            values[key] = float(value)
        return replace(cls(), **values)


ASSUMPTIONS = {
    "lambda_small": "lambda << R (Eqs. 9-12)",
    "H_large": "H >> R (Eq. 17)",
    "rolling": "a steady rolling flow with a flat surface",
}
"""What the derivations of the claims assume, by name."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how it is judged."""

    claim_id: str
    statement: str
    equation: str
    measured: str
    prediction: str
    tolerance: tuple[str, ...]
    needs: tuple[str, ...]
    judge: Callable = field(repr=False)
    assumptions: tuple[str, ...] = ()
    """What the claim's derivation assumes (``ASSUMPTIONS``); a case outside them is left out of the claim."""

    @property
    def text(self) -> str:
        """The statement with its equation, as the verdict table shows it."""
        return f"{self.statement} ({self.equation})"


# --- helpers ---------------------------------------------------------------------------------


def _estimate(d: dict | None) -> Estimate | None:
    if d is None:
        return None
    return Estimate(float(d["value"]), float(d["stat_err"]), float(d.get("sys_err", 0.0)))


def _combine(estimates: list[Estimate]) -> tuple[Estimate, float, int]:
    """Weighted mean of per-case estimates: statistics Birge-scaled over the cases, systematics not averaged down."""
    est, chi2, dof = weighted_mean([e.value for e in estimates], [e.err for e in estimates])
    w = np.array([1.0 / e.err**2 for e in estimates])
    stat = np.array([e.stat_err for e in estimates])
    sys_err = float(np.sum(w * np.array([e.sys_err for e in estimates])) / np.sum(w))  # correlated: not averaged down
    stat_err = float(math.sqrt(np.sum(w**2 * stat**2)) / np.sum(w)) * birge_scale(chi2, dof)
    return Estimate(est.value, stat_err, sys_err), chi2, dof


def _fmt(est: Estimate, digits: int = 3) -> str:
    lo, hi = est.interval
    return f"{est.value:.{digits}g} (95%: {lo:.{digits}g} to {hi:.{digits}g})"


def _cost(cases: list[dict], factor: float) -> str:
    """What `factor` times the seeds of `cases` costs: each new seed is a whole run, fill and transient included."""
    known = [c for c in cases if c.get("cpu_s")]
    what = (f"{factor:.2g} times the seeds of the {len(cases)} case(s) used (averaging longer shrinks only the"
            " time-averaging part of the error, docs/verdicts.md)")
    if not known:
        return f"{what}; their CPU time is not known here"
    extra = sum((factor - 1.0) * c["cpu_s"] for c in known)
    return f"{what}: about {extra / 3600.0:.2g} core-hours more at the measured cost of these cases"


def _decide(est: Estimate, prediction: float, tolerance: float, cases: list[dict]) -> str:
    factor = decide_factor(est, prediction, tolerance)
    if factor is None:
        return (f"neither more seeds nor more averaging can decide: the systematic error of the analysis choices "
                f"({est.sys_err:.2g}) alone spans the tolerance boundary; narrow the fit windows' spread")
    return _cost(cases, factor) + " (errors assumed to fall as one over the square root of the seeds)"


def domain_text(cases: list[dict]) -> str:
    """The domain a verdict was judged in: the range of R/lambda of its cases, e.g. ``R/lambda 3.3-4.3 (5 cases)``."""
    ratios = sorted(r for r in ((c.get("shapes") or {}).get("R_over_lambda") for c in cases) if r is not None)
    if not ratios:
        return "no case"
    span = f"{ratios[0]:.2g}" if len(ratios) == 1 else f"{ratios[0]:.2g}-{ratios[-1]:.2g}"
    return f"R/lambda {span} ({len(ratios)} case{'s' if len(ratios) > 1 else ''})"


def _row(claim: Claim, settings: Settings, *, verdict: str, evidence: str, measured=None, uncertainty=None,
         prediction=None, tolerance=None, criterion: str = "", decide_with: str = "", details=None,
         domain: str = "") -> dict:
    return {
        "claim_id": claim.claim_id, "claim": claim.text, "measured": measured, "uncertainty": uncertainty,
        "prediction": prediction, "tolerance": tolerance, "criterion": criterion, "verdict": verdict,
        "assumptions": "; ".join(ASSUMPTIONS[a] for a in claim.assumptions), "domain": domain,
        "decide_with": decide_with, "evidence": evidence, "details": details or {},
    }


def _eligible(cases: list[dict], claim: Claim) -> tuple[list[dict], list[str]]:
    """The cases that meet every precondition the claim needs, and why the others were left out."""
    used, left = [], []
    for case in cases:
        failed = [case["preconditions"][need]["reason"] for need in claim.needs
                  if not case["preconditions"][need]["ok"]]
        if failed:
            left.append(f"{case['case']}: {'; '.join(failed)}")
        else:
            used.append(case)
    return used, left


def _left_out(left: list[str]) -> str:
    return f"; left out: {' | '.join(left)}" if left else ""


def _judge_estimate(claim, settings, est, prediction, tolerance, cases, *, criterion, evidence, details):
    verdict = verdict_from_interval(est, prediction, tolerance)
    return _row(claim, settings, verdict=verdict, measured=est.value, uncertainty=est.half_width,
                prediction=prediction, tolerance=tolerance, criterion=criterion,
                decide_with=_decide(est, prediction, tolerance, cases) if verdict == "inconclusive" else "",
                evidence=evidence, details=details)


def _per_case_claim(claim, cases, settings, key, prediction, tolerance_name, what, nested=None):
    """A claim judged on the weighted mean of one per-case shape measurement."""
    used, left = _eligible(cases, claim)
    values = []
    for case in used:
        item = case["shapes"].get(key)
        item = item.get(nested) if (item and nested) else item
        if item is None:
            left.append(f"{case['case']}: {case['shapes'].get(key + '_reason') or case['shapes'].get('creep_reason') or 'not measured'}")
            continue
        values.append((case, _estimate(item), item))
    tolerance = getattr(settings, tolerance_name)
    if not values:
        return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=prediction,
                    evidence=f"no case measures {what}{_left_out(left)}",
                    decide_with="a case whose profile resolves it (see the reasons)")
    est, chi2, dof = _combine([e for _, e, _ in values])
    per_case = "; ".join(f"{c['case']}: {e.value:.3g} +- {e.err:.2g}" + (
        f" (line p = {item['p_line']:.2g})" if item.get("p_line") is not None else "") for c, e, item in values)
    rejected = sum(1 for _, _, item in values if (item.get("p_line") is not None and item["p_line"] < 0.05))
    gof = f"; the prediction's chi2 rejects it (p < 0.05) in {rejected} of {len(values)} case(s)" if any(
        item.get("p_line") is not None for _, _, item in values) else ""
    evidence = (f"{what}, weighted mean over {len(values)} case(s) {_fmt(est)}, scatter chi2 = {chi2:.3g} on {dof}"
                f" dof (p = {chi2_pvalue(chi2, dof) or float('nan'):.2g}){gof}; {per_case}{_left_out(left)}")
    criterion = (f"95% interval of {what} within {prediction:g} +- {tolerance:g} ({tolerance_name});"
                 f" statistical error Birge-scaled, window systematics added in quadrature")
    return _judge_estimate(claim, settings, est, prediction, tolerance, [c for c, _, _ in values],
                           criterion=criterion, evidence=evidence,
                           details={"per_case": {c["case"]: item for c, _, item in values}})


# --- the judges ------------------------------------------------------------------------------


def judge_creep_exponential(cases, settings, claim):
    """The creep is exponential: ln v straight against a quadratic, in every case's creep window."""
    return _per_case_claim(claim, cases, settings, "creep_curvature", 0.0, "creep_curvature",
                           "the relative change of the creep's decay rate across its window, 2 c dz / b of ln v")


def judge_creep_length(cases, settings, claim):
    """The creep's decay length is lambda/2 of the same case's Eq. 11 fit."""
    return _per_case_claim(claim, cases, settings, "creep_length_ratio", 1.0, "creep_length",
                           "the creep decay length over lambda/2")


def judge_layer_linear(cases, settings, claim):
    """The flowing layer is linear: a straight line against a quadratic in every case's layer window."""
    return _per_case_claim(claim, cases, settings, "layer_curvature", 0.0, "layer_curvature",
                           "the relative change of the layer's shear rate across it, 2 c dz / b of v")


def _independence(claim, cases, settings, key, label, group_keys, vary_hint):
    """gamma0 (the layer's slope) against one variable, within groups of cases that differ only in it."""
    used, left = _eligible(cases, claim)
    points = []
    for case in used:
        slope = case["shapes"].get("layer_slope")
        x = case.get(key) if key != "R" else (case["record"].get("fit") or {}).get("R")
        if slope is None or x is None:
            left.append(f"{case['case']}: no layer slope" if slope is None else f"{case['case']}: no {label}")
            continue
        points.append((case, float(x), _estimate(slope)))
    groups: dict = {}
    for point in points:
        groups.setdefault(tuple(point[0].get(k) for k in group_keys), []).append(point)
    tolerance = settings.gamma0_change
    best = max(groups.values(), key=lambda g: (len({round(x, 9) for _, x, _ in g}), len(g)), default=[])
    distinct = len({round(x, 9) for _, x, _ in best})
    if distinct < 2:
        return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=0.0,
                    evidence=f"no group of cases that differ in {label} alone ({', '.join(group_keys)} the same)"
                             f" has two values of it{_left_out(left)}", decide_with=vary_hint)
    x = np.array([p[1] for p in best])
    y = np.array([p[2].value for p in best])
    e = np.array([p[2].err for p in best])
    coef, cov, chi2, dof = weighted_polynomial(x, y, e, 1, float(np.mean(x)))
    b, b_err = float(coef[1]), math.sqrt(cov[1, 1]) * birge_scale(chi2, dof)
    span, mean = float(np.ptp(x)), float(coef[0])
    est = Estimate(b * span / mean, b_err * span / abs(mean))
    evidence = (f"gamma0 (layer slope) {y.min():.3g}-{y.max():.3g} over {label} {x.min():.3g}-{x.max():.3g}"
                f" ({len(best)} cases, {distinct} values, same {', '.join(group_keys)}); relative change over"
                f" the range {_fmt(est)}; the smallest change this campaign can detect (95%) is"
                f" {est.half_width:.2g}; straight-line chi2 = {chi2:.3g} on {dof} dof"
                f"{_left_out(left)}")
    criterion = (f"95% interval of the relative change of gamma0 over the {label} range within 0 +- {tolerance:g}"
                 " (gamma0_change), weighted straight line, Birge-scaled")
    return _judge_estimate(claim, settings, est, 0.0, tolerance, [p[0] for p in best], criterion=criterion,
                           evidence=evidence, details={"cases": [p[0]["case"] for p in best],
                                                       "x": x.tolist(), "gamma0": y.tolist(), "err": e.tolist()})


def judge_gamma0_vs_R(cases, settings, claim):
    """gamma0 does not depend on the layer thickness R (cases of one material and restitution)."""
    return _independence(claim, cases, settings, "R", "R", ("family", "restitution"),
                         "cases of one material whose R differs: sweep drum.omega or drum.radius")


def judge_gamma0_vs_theta(cases, settings, claim):
    """gamma0 does not depend on the flow angle theta (cases of one material and restitution)."""
    return _independence(claim, cases, settings, "theta_deg", "theta (deg)", ("family", "restitution"),
                         "cases of one material whose theta differs: sweep drum.omega")


def judge_gamma0_vs_restitution(cases, settings, claim):
    """gamma0 does not depend on the restitution (cases at one Omega and one H)."""
    return _independence(claim, cases, settings, "restitution", "the restitution", ("family", "omega", "H"),
                         "sweep grains.restitution at one drum.omega and one drum.radius (3 values or more)")


def _power_law_fit(x_cols, y, e, with_offset):
    """Fit y = R0 + c prod(x_k^a_k) (or without R0): parameters, Birge-scaled covariance, chi2, dof."""
    logs = [np.log(col) for col in x_cols]
    k = len(x_cols)
    n_par = k + 1 + (1 if with_offset else 0)
    dof = y.size - n_par
    if dof < 0:
        return None

    def model(p):
        off = p[-1] if with_offset else 0.0
        return off + np.exp(p[0] + sum(p[1 + i] * logs[i] for i in range(k)))

    start = np.concatenate([[math.log(float(np.mean(y)))], np.full(k, 0.5), [0.0] if with_offset else []])
    sol = least_squares(lambda p: (model(p) - y) / e, start)
    chi2 = float(np.sum(sol.fun**2))
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * birge_scale(chi2, dof) ** 2
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(cov)):
        return None
    return sol.x, cov, chi2, dof


def judge_theta_linear_in_omega(cases, settings, claim):
    """Eq. 14: theta = Phi_M + p Omega, against theta = Phi_M + p Omega^alpha with alpha free."""
    used, left = _eligible(cases, claim)
    points = []
    for case in used:
        if case.get("theta_deg") is None:
            left.append(f"{case['case']}: no flow angle")
        elif not case.get("theta_err_deg"):
            left.append(f"{case['case']}: no theta error (theta_err_deg), so it cannot weigh in the fit")
        else:
            points.append(case)
    series: dict = {}
    for case in points:
        series.setdefault(case.get("series"), []).append(case)
    tolerance = settings.eq14_exponent
    best_name, best = max(series.items(), key=lambda kv: (len({c["omega"] for c in kv[1]}), len(kv[1])),
                          default=(None, []))
    rates = len({c["omega"] for c in best})
    if rates < 3:
        return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=1.0,
                    evidence=f"the largest series ({best_name}) has {rates} rotation rate(s) with a flow angle and"
                             f" its error; a line and its curvature need 3{_left_out(left)}",
                    decide_with="three rotation rates or more of one drum and material (sweep drum.omega)")
    omega = np.array([c["omega"] for c in best])
    theta = np.radians([c["theta_deg"] for c in best])
    err = np.radians([c["theta_err_deg"] for c in best])
    coef, cov, chi2_line, dof_line = weighted_polynomial(omega, theta, err, 1)
    scale = birge_scale(chi2_line, dof_line)
    line = {"phi_M_deg": math.degrees(coef[0]), "phi_M_err_deg": math.degrees(math.sqrt(cov[0, 0]) * scale),
            "p": float(coef[1]), "p_err": float(math.sqrt(cov[1, 1]) * scale), "chi2": chi2_line, "dof": dof_line,
            "p_value": chi2_pvalue(chi2_line, dof_line)}
    sol = least_squares(lambda q: (q[0] + q[1] * omega ** q[2] - theta) / err, [coef[0], coef[1], 1.0],
                        bounds=([-np.inf, -np.inf, 0.05], [np.inf, np.inf, 5.0]))
    chi2 = float(np.sum(sol.fun**2))
    dof = omega.size - 3
    try:
        cov_a = np.linalg.inv(sol.jac.T @ sol.jac) * birge_scale(chi2, dof) ** 2
        alpha_err = float(math.sqrt(cov_a[2, 2]))
    except np.linalg.LinAlgError:
        alpha_err = math.inf
    est = Estimate(float(sol.x[2]), alpha_err)
    others = [name for name in series if name != best_name]
    evidence = (f"series {best_name}: {omega.size} cases at {rates} rates {omega.min():g}-{omega.max():g};"
                f" the line gives Phi_M = {line['phi_M_deg']:.3g} +- {line['phi_M_err_deg']:.2g} deg,"
                f" p = {line['p']:.3g} +- {line['p_err']:.2g} with chi2 = {chi2_line:.3g} on {dof_line} dof"
                f" (p-value {line['p_value'] if line['p_value'] is not None else float('nan'):.2g}); alpha free gives"
                f" alpha = {_fmt(est)}" + (f"; other series not on this line: {', '.join(map(str, others))}" if others else "")
                + _left_out(left))
    criterion = (f"95% interval of alpha in theta = Phi_M + p Omega^alpha within 1 +- {tolerance:g} (eq14_exponent);"
                 " the straight line's chi2 p-value with its real dof is reported")
    return _judge_estimate(claim, settings, est, 1.0, tolerance, best, criterion=criterion, evidence=evidence,
                           details={"series": best_name, "line": line, "alpha": est.to_dict(),
                                    "cases": [c["case"] for c in best]})


_ORDER = {"fails": 3, "inconclusive": 2, "holds": 1, "not tested": 0}


def judge_R_scaling(cases, settings, claim):
    """Eq. 17: R = H (4 Omega / 3 gamma0)^(1/2): the exponents of Omega and H, and the prefactor."""
    used, left = _eligible(cases, claim)
    points = []
    for case in used:
        fit = case["record"].get("fit") or {}
        if fit.get("R") is None or not fit.get("R_err") or fit.get("covariance") is None:
            left.append(f"{case['case']}: no fitted R with an error")
        else:
            points.append(case)
    groups: dict = {}
    for case in points:
        groups.setdefault((case.get("family"), case.get("restitution")), []).append(case)
    best = max(groups.values(), key=len, default=[])
    parts, details = {}, {"cases": [c["case"] for c in best]}
    if not best:
        return _row(claim, settings, verdict="not tested", evidence=f"no case with a fitted R{_left_out(left)}",
                    decide_with="cases whose profiles fit (see the reasons)")
    H = np.array([c["H"] for c in best], float)
    omega = np.array([c["omega"] for c in best], float)
    R = np.array([c["record"]["fit"]["R"] for c in best], float)
    R_err = np.array([c["record"]["fit"]["R_err"] for c in best], float)
    varies = {"Omega": len(set(omega.tolist())) >= 2, "H": len(set(H.tolist())) >= 2}
    cols, names = [], []
    if varies["Omega"]:
        cols.append(omega)
        names.append("Omega")
    if varies["H"]:
        cols.append(H)
        names.append("H")
    fitted = None
    if cols:
        fitted = _power_law_fit(cols, R, R_err, with_offset=True)
        offset = True
        if fitted is None or fitted[3] < 1:
            fitted, offset = _power_law_fit(cols, R, R_err, with_offset=False), False
        if fitted is not None:
            p, cov, chi2, dof = fitted
            details["power_law"] = {"with_offset": offset, "chi2": chi2, "dof": dof, "p_value": chi2_pvalue(chi2, dof),
                                    "offset": float(p[-1]) if offset else None,
                                    "offset_err": float(math.sqrt(cov[-1, -1])) if offset else None}
            for i, name in enumerate(names):
                est = Estimate(float(p[1 + i]), float(math.sqrt(cov[1 + i, 1 + i])))
                target, tol = (0.5, settings.eq17_omega_exponent) if name == "Omega" else (1.0, settings.eq17_H_exponent)
                parts[f"exponent of {name}"] = (est, target, tol)
    # the prefactor, with each case's covariance of gamma0 and R
    ratios = []
    for c in best:
        fit = c["record"]["fit"]
        cov = np.array(fit["covariance"], float)
        order = fit["covariance_order"]
        ig, iR = order.index("gamma0"), order.index("R")
        g0, r = fit["gamma0"], fit["R"]
        pred = c["H"] * math.sqrt(4.0 * c["omega"] / (3.0 * g0))
        rho = r / pred
        grad = np.zeros(len(order))
        grad[iR], grad[ig] = rho / r, rho / (2.0 * g0)
        ratios.append(Estimate(rho, float(math.sqrt(max(grad @ cov @ grad, 0.0)))))
    est, chi2_r, dof_r = _combine(ratios)
    parts["prefactor ratio"] = (est, 1.0, settings.eq17_prefactor)
    details["prefactor_per_case"] = {c["case"]: r.to_dict() for c, r in zip(best, ratios, strict=True)}
    judged = {name: verdict_from_interval(e, target, tol) for name, (e, target, tol) in parts.items()}
    not_tested = [f"exponent of {name}" for name, ok in varies.items() if not ok]
    decisive = max(judged, key=lambda n: (_ORDER[judged[n]], n == "prefactor ratio"))
    d_est, d_target, d_tol = parts[decisive]
    verdict = judged[decisive]
    summary = "; ".join(f"{name} {_fmt(e)} against {target:g} +- {tol:g}: {judged[name]}"
                        for name, (e, target, tol) in parts.items())
    evidence = (f"{len(best)} cases (one material and restitution), H {H.min():g}-{H.max():g}, Omega"
                f" {omega.min():g}-{omega.max():g}; {summary}"
                + (f"; not tested: {', '.join(not_tested)} (the campaign has one value)" if not_tested else "")
                + (f"; offset R0 = {details['power_law']['offset']:.3g} +- {details['power_law']['offset_err']:.2g}"
                   if details.get("power_law", {}).get("offset") is not None else "")
                + _left_out(left))
    criterion = ("each tested part's 95% interval within its tolerance (eq17_omega_exponent, eq17_H_exponent,"
                 " eq17_prefactor); the claim takes its worst part, here the " + decisive
                 + "; exponents from R = R0 + c H^beta Omega^alpha, prefactor from each case's gamma0 and R"
                 " with their covariance")
    decide = ""
    if verdict == "inconclusive":
        decide = _decide(d_est, d_target, d_tol, best)
    elif not_tested:
        decide = ("sweep drum.radius at one Omega (3 values of H or more, e.g. 15-40 d) to test the exponent of H"
                  if "exponent of H" in not_tested else "sweep drum.omega to test the exponent of Omega")
    details["parts"] = {name: {**e.to_dict(), "prediction": target, "tolerance": tol, "verdict": judged[name]}
                        for name, (e, target, tol) in parts.items()}
    return _row(claim, settings, verdict=verdict, measured=d_est.value, uncertainty=d_est.half_width,
                prediction=d_target, tolerance=d_tol, criterion=criterion, decide_with=decide, evidence=evidence,
                details=details)


def judge_nu_two_plateaus(cases, settings, claim):
    """Eq. 10: two plateaus of nu, the bed's at nu_c*, joined over a length lambda."""
    used, left = _eligible(cases, claim)
    lengths, beds, per_case = [], [], {}
    for case in used:
        nu = case["shapes"].get("nu")
        if nu is None:
            left.append(f"{case['case']}: the volume fraction did not fit two plateaus")
            continue
        lengths.append((case, _estimate(nu["transition_over_lambda"])))
        beds.append((case, _estimate(nu["bed_minus_nu_c"])))
        per_case[case["case"]] = nu
    if not lengths:
        return _row(claim, settings, verdict="not tested", evidence=f"no case's volume fraction was fitted{_left_out(left)}",
                    decide_with="fitted cases")
    parts = {}
    for name, items, target, tol in (("transition length / lambda", lengths, 1.0, settings.nu_transition),
                                     ("bed plateau - nu_c*", beds, 0.0, settings.nu_bed)):
        est, _, _ = _combine([e for _, e in items])
        parts[name] = (est, target, tol, verdict_from_interval(est, target, tol))
    decisive = max(parts, key=lambda n: _ORDER[parts[n][3]])
    est, target, tol, verdict = parts[decisive]
    layer = [n["layer_plateau"] for n in per_case.values()]
    evidence = ("; ".join(f"{name} {_fmt(e)} against {t:g} +- {tl:g}: {v}" for name, (e, t, tl, v) in parts.items())
                + f"; layer plateaus {min(layer):.3g}-{max(layer):.3g} (nu_l* = 0.55 at the interface) over"
                  f" {len(per_case)} case(s)" + _left_out(left))
    criterion = ("both parts' 95% intervals within tolerance (nu_transition, nu_bed); nu fitted as a plateau above"
                 " -R and an exponential approach to the bed's plateau below it; the claim takes the worse part")
    return _row(claim, settings, verdict=verdict, measured=est.value, uncertainty=est.half_width, prediction=target,
                tolerance=tol, criterion=criterion, evidence=evidence,
                decide_with=_decide(est, target, tol, [c for c, _ in lengths]) if verdict == "inconclusive" else "",
                details={"parts": {n: {**e.to_dict(), "verdict": v} for n, (e, _, _, v) in parts.items()},
                         "per_case": per_case})


def judge_temperature_constant(cases, settings, claim):
    """The effective temperature is constant: ln(T_top / T_bottom) across the flowing layer."""
    return _per_case_claim(claim, cases, settings, "temperature_log_span", 0.0, "temperature_log_span",
                           "ln(T) change across the flowing layer (R times the slope of ln T)")


def judge_surface_shear(cases, settings, claim):
    """The shear rate at the surface: constant (Eq. 11) or falling to zero over lambda (the full form)."""
    used, left = _eligible(cases, claim)
    items = [(c, c["shapes"]["surface_shear"]) for c in used if c["shapes"].get("surface_shear")]
    left += [f"{c['case']}: the full form did not fit" for c in used if not c["shapes"].get("surface_shear")]
    tol = settings.surface_shear_delta_aic
    if not items:
        return _row(claim, settings, verdict="not tested", tolerance=tol,
                    evidence=f"no case was fitted in both forms{_left_out(left)}", decide_with="fitted cases")
    total = float(sum(s["delta_aic_scaled"] for _, s in items))
    verdict = "holds" if total > tol else ("fails" if total < -tol else "inconclusive")
    per_case = "; ".join(f"{c['case']}: {s['delta_aic_scaled']:+.3g} (chi2/dof {s['chi2_red_asymptotic']:.3g}"
                         f" against {s['chi2_red_full']:.3g}, form used: {c['form_used']})" for c, s in items)
    evidence = (f"summed Delta AIC (full minus Eq. 11, each in units of its case's better reduced chi2) = {total:+.3g}"
                f" over {len(items)} case(s): {'Eq. 11' if total > 0 else 'the full form'} is preferred; {per_case}"
                + _left_out(left))
    criterion = (f"Eq. 11 (constant shear up to the surface) holds when the summed Delta AIC exceeds +{tol:g}"
                 f" (surface_shear_delta_aic), the full form (shear falling to zero over lambda) when it is below"
                 f" -{tol:g}; both forms have 3 parameters, so Delta AIC = Delta chi2")
    return _row(claim, settings, verdict=verdict, measured=total, uncertainty=None, prediction=None, tolerance=tol,
                criterion=criterion, evidence=evidence,
                decide_with=("more cases or longer averaging: the two forms differ only within lambda of the surface"
                             if verdict == "inconclusive" else ""),
                details={"per_case": {c["case"]: s for c, s in items}})


def judge_creep_needs_nonlocal(cases, settings, claim):
    """Does a local model fail in the creep where a non-local one holds? Local mu(I) against non-local fluidity."""
    used, left = _eligible(cases, claim)
    items = []
    for case in used:
        rivals = case["shapes"].get("rivals")
        if not rivals:
            left.append(f"{case['case']}: its profile carries no contact stress (turn on output.contacts)")
        elif "reason" in rivals:
            left.append(f"{case['case']}: {rivals['reason']}")
        else:
            items.append((case, rivals))
    tol = settings.creep_nonlocal_delta_chi2
    if not items:
        return _row(claim, settings, verdict="not tested", tolerance=tol, evidence=f"no case with a stress profile met the claim's preconditions{_left_out(left)}",
                    decide_with="cases run with output.contacts: true, their stress coarse-grained (postproc.stress)")
    total, per_case = 0.0, []
    for case, r in items:
        local, nonlocal_ = r["local_mu_I"], r["nonlocal_fluidity"]
        scale = max(1.0, min(local["chi2_red"], nonlocal_["chi2_red"]))
        delta = local["creep_rows"] * (local["creep_residual"] ** 2 - nonlocal_["creep_residual"] ** 2) / scale
        total += delta
        per_case.append(f"{case['case']}: {delta:+.3g} (creep residual {local['creep_residual']:.3g} local against"
                        f" {nonlocal_['creep_residual']:.3g} non-local; AIC {local['aic']:.4g}, {nonlocal_['aic']:.4g},"
                        f" Bonamy-Mills {r['bonamy_mills']['aic']:.4g})")
    verdict = "holds" if total > tol else ("fails" if total < -tol else "inconclusive")
    evidence = (f"summed chi2 of the creep rows, local mu(I) minus non-local fluidity, each in units of its case's better"
                f" reduced chi2 = {total:+.3g} over {len(items)} case(s); " + "; ".join(per_case) + _left_out(left))
    criterion = (f"the creep needs a non-local model when local mu(I) fits the creep rows worse than non-local fluidity by"
                 f" more than {tol:g} in summed chi2 (creep_nonlocal_delta_chi2); it does not when the difference is"
                 f" below -{tol:g}")
    return _row(claim, settings, verdict=verdict, measured=total, tolerance=tol, criterion=criterion, evidence=evidence,
                decide_with="more cases with contact stress" if verdict == "inconclusive" else "",
                details={"per_case": {c["case"]: r for c, r in items}})


CLAIMS: dict[str, Claim] = {c.claim_id: c for c in (
    Claim("creep_exponential", "in the static phase the velocity decays exponentially with depth", "Eq. 11",
          "relative change of the decay rate of v across the creep window", "0", ("creep_curvature",),
          ("fitted", "steady", "rolling"), judge_creep_exponential),
    Claim("creep_length", "the creep's decay length is lambda/2", "Eq. 11",
          "creep decay length / (lambda/2) of the same fit", "1", ("creep_length",),
          ("fitted", "steady", "rolling", "scale_separation"), judge_creep_length),
    Claim("layer_linear", "in the flowing layer the velocity is linear in depth", "Eq. 11",
          "relative change of dv/dz across the layer", "0", ("layer_curvature",),
          ("fitted", "steady", "rolling"), judge_layer_linear),
    Claim("gamma0_vs_R", "the shear rate gamma0 does not depend on the layer thickness R", "Eq. 12",
          "relative change of gamma0 over the R range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling"), judge_gamma0_vs_R),
    Claim("gamma0_vs_theta", "gamma0 does not depend on the flow angle theta", "Eq. 12",
          "relative change of gamma0 over the theta range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling"), judge_gamma0_vs_theta),
    Claim("gamma0_vs_restitution", "gamma0 does not depend on the restitution of the grains", "Eq. 12",
          "relative change of gamma0 over the restitution range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling"), judge_gamma0_vs_restitution),
    Claim("theta_linear_in_omega", "theta = Phi_M + p Omega", "Eq. 14",
          "alpha in theta = Phi_M + p Omega^alpha", "1", ("eq14_exponent",),
          ("steady", "rolling"), judge_theta_linear_in_omega),
    Claim("R_scaling", "R = H (4 Omega / 3 gamma0)^(1/2)", "Eq. 17",
          "exponents of Omega and H in R, and R / (H (4 Omega / 3 gamma0)^(1/2))", "1/2, 1 and 1",
          ("eq17_omega_exponent", "eq17_H_exponent", "eq17_prefactor"),
          ("fitted", "steady", "rolling", "scale_separation"), judge_R_scaling),
    Claim("nu_two_plateaus", "the volume fraction has two plateaus joined over lambda, the bed's at nu_c*", "Eq. 10",
          "transition length / lambda, and the bed plateau - 0.64", "1 and 0", ("nu_transition", "nu_bed"),
          ("fitted", "steady", "rolling"), judge_nu_two_plateaus),
    Claim("temperature_constant", "the effective temperature is constant in the whole packing", "Eq. 4",
          "ln(T_top / T_bottom) across the flowing layer", "0", ("temperature_log_span",),
          ("fitted", "steady", "rolling"), judge_temperature_constant),
    Claim("surface_shear", "the shear rate stays constant up to the free surface (Eq. 11), rather than falling to"
          " zero over lambda (the full form of Eqs. 4, 5 and 8)", "Eq. 8 and 11",
          "summed Delta AIC of the full form against Eq. 11", "> 0", ("surface_shear_delta_aic",),
          ("fitted", "steady", "rolling"), judge_surface_shear),
    Claim("creep_needs_nonlocal", "the creep needs a non-local rheology: local mu(I) fails in the creep where"
          " non-local fluidity holds (Jop et al. 2006; Kamrin & Koval 2012)", "Eqs. 4-5 and 8",
          "summed creep chi2 of local mu(I) minus non-local fluidity", "> 0", ("creep_nonlocal_delta_chi2",),
          ("fitted", "steady", "rolling"), judge_creep_needs_nonlocal),
)}
"""The claims of the model, keyed by claim id."""


def judge_claims(cases: list[dict], settings: Settings | None = None) -> list[dict]:
    """Every claim of :data:`CLAIMS` judged on the campaign's cases, in table order.

    Parameters
    ----------
    cases : list of dict
        The cases as :func:`drumflow.campaign.judge.prepare_case` builds them.
    settings : Settings, optional
        Tolerances and precondition thresholds; the defaults when None.

    Returns
    -------
    list of dict
        One row per claim with the keys :data:`VERDICT_COLUMNS` and ``details``.
    """
    settings = settings or Settings()
    return [claim.judge(cases, settings, claim) for claim in CLAIMS.values()]
