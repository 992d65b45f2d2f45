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
from drumflow.campaign.shapes import NU_C, NU_L
from drumflow.campaign.statistics import (
    Estimate,
    birge_scale,
    chi2_pvalue,
    verdict_from_interval,
    weighted_polynomial,
)
from drumflow_base.stats import birge_variance, power_factor, random_effects_mean, weighted_linear_fit
from model.equations import finite_lambda_thickness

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
    """Relative change of the creep's decay rate across the decades fitted (reported beside creep_stretch)."""
    creep_stretch: float = 0.25
    """|beta - 1| of the stretched exponential exp(-(d/l)^beta) fitted to the creep: excludes a Gaussian (beta = 2)
    and a stretched exponential of beta 0.75 or less."""
    creep_length: float = 0.15
    """Relative deviation of the creep decay length from half the layer's lambda (v(-R) = gamma0 lambda / 2)."""
    layer_curvature: float = 0.2
    """Relative change of the layer's shear rate across [-R + lambda/2, -lambda/2]: excludes a shear rate that
    falls by half across the layer (Bagnold's shear ~ depth^(1/2) changes it by more than that)."""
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
    """Deviation of the bed's volume fraction from that of a static bed in the same confinement (reported only)."""
    nu_ratio: float = 0.06
    """Deviation of the layer-to-bed ratio of the volume fraction from nu_l* / nu_c* = 0.55 / 0.64."""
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
    R_over_lambda_min: float = 3.0
    """lambda << R, as Eqs. 9-12 assume: from R/lambda = 3 the dropped e^(-R/lambda) terms are 5%."""
    seed_scatter_ratio: float = 1.45
    """Seed-to-seed scatter of a case's gamma0 over its claimed error, measured on 133 runs of the default drum
    (benchmarks/results/seed_coverage.json); widens per-case errors when too few cases pool to estimate it."""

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


def _combine(estimates: list[Estimate], settings: "Settings | None" = None) -> tuple[Estimate, float, int]:
    """Pool per-case estimates as random effects; systematics are correlated and not averaged down.

    The between-case standard deviation is estimated from the cases
    (DerSimonian-Laird) when there are three or more; with fewer, each
    case's error is widened by the seed scatter measured on the default drum
    (:attr:`Settings.seed_scatter_ratio`). Returns the pooled estimate, the
    chi^2 about the inverse-variance mean and its dof.
    """
    ratio = (settings or Settings()).seed_scatter_ratio
    stat = [e.stat_err if e.stat_err > 0.0 else e.err for e in estimates]
    mean, err, _, q = random_effects_mean([e.value for e in estimates], stat, between_ratio=ratio)
    w = np.array([1.0 / s**2 for s in stat])
    sys_err = float(np.sum(w * np.array([e.sys_err for e in estimates])) / np.sum(w))
    return Estimate(mean, err, sys_err), q, len(estimates) - 1


def _fmt(est: Estimate, digits: int = 3) -> str:
    lo, hi = est.interval
    return f"{est.value:.{digits}g} (95%: {lo:.{digits}g} to {hi:.{digits}g})"


def _cost(cases: list[dict], factor: float) -> str:
    """What `factor` times the seeds of `cases` costs: each new seed is a whole run (the runner's cpu_time_s)."""
    known = [c for c in cases if c.get("cpu_s")]
    what = f"{factor:.2g} times the seeds of the {len(cases)} case(s) used"
    if not known:
        return f"{what}; their CPU time is not known here"
    extra = sum((factor - 1.0) * c["cpu_s"] for c in known) * len(cases) / len(known)
    return f"{what}: about {extra / 3600.0:.2g} core-hours more at the measured cost of these cases"


def decide_cost(est: Estimate, prediction: float, tolerance: float, cases: list[dict]) -> str:
    """What would decide an inconclusive verdict with 80% power, and its cost in core-hours.

    The measured deviation is taken as the truth; k times the seeds divide
    the statistical variance by k (:func:`drumflow_base.stats.power_factor`),
    each new seed a whole run priced at the runner's ``cpu_time_s`` of the
    case it repeats.
    """
    factor = power_factor(est.value, est.stat_err, prediction, tolerance, sys_err=est.sys_err)
    if factor is None:
        return (f"no number of seeds decides at this effect: the systematic error of the analysis choices"
                f" ({est.sys_err:.2g}) alone keeps the interval across the tolerance boundary; a coarse-graining"
                f" whose bias is measured on synthetic truth would")
    return _cost(cases, factor) + " for 80% power to reach holds or fails at the measured effect and scatter"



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
                decide_with=decide_cost(est, prediction, tolerance, cases) if verdict == "inconclusive" else "",
                evidence=evidence, details=details, domain=domain_text(cases))


def _no_case_in_domain(cases) -> bool:
    """Whether no case meets the in_domain precondition (R/lambda >= R_over_lambda_min)."""
    return not any(c["preconditions"]["in_domain"]["ok"] for c in cases)


def _outside_domain(claim, settings, cases, left, tolerance, prediction, what):
    """The row of a claim no case can test inside its domain: ``not tested``, with the R/lambda seen and what would decide."""
    ratios = [c["shapes"].get("R_over_lambda") for c in cases if c["shapes"].get("R_over_lambda") is not None]
    seen = (f"; the campaign's R/lambda spans {min(ratios):.2g}-{max(ratios):.2g}" if ratios else "")
    return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=prediction,
                evidence=f"no case measures {what} inside the claim's domain{seen}{_left_out(left)}",
                decide_with=IN_DOMAIN_CAMPAIGN, domain=domain_text([]))


IN_DOMAIN_CAMPAIGN = ("an in-domain campaign, R/lambda >= 3: the paper's drum H = 75 d at Omega >= 0.011"
                      " (config/paper_domain.yaml, about 3.3 core-hours on this machine)")
"""What decides a claim that needs lambda << R when no case reaches it."""


def _alternatives_text(values) -> str:
    """Summed Delta AIC of each named alternative (minus the model's form) over the cases, and how many prefer it."""
    sums: dict = {}
    for _, _, item in values:
        for name, delta in (item.get("delta_aic") or {}).items():
            total, n, against = sums.get(name, (0.0, 0, 0))
            sums[name] = (total + delta, n + 1, against + (delta < 0.0))
    if not sums:
        return ""
    return "; Delta AIC of each alternative minus the model's form, summed: " + ", ".join(
        f"{name} {total:+.3g} ({against} of {n} case(s) prefer it)" for name, (total, n, against) in sums.items())


def _per_case_claim(claim, cases, settings, key, prediction, tolerance_name, what, nested=None):
    """A claim judged on the random-effects mean of one per-case shape measurement."""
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
        if "in_domain" in claim.needs and _no_case_in_domain(cases):
            return _outside_domain(claim, settings, cases, left, tolerance, prediction, what)
        return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=prediction,
                    evidence=f"no case measures {what}{_left_out(left)}",
                    decide_with="a case whose profile resolves it (see the reasons)")
    est, chi2, dof = _combine([e for _, e, _ in values], settings)
    per_case = "; ".join(f"{c['case']}: {e.value:.3g} +- {e.err:.2g}" + (
        f" (line p = {item['p_line']:.2g})" if item.get("p_line") is not None else "") for c, e, item in values)
    evidence = (f"{what}, random-effects mean over {len(values)} case(s) {_fmt(est)}, scatter chi2 = {chi2:.3g} on"
                f" {dof} dof (p = {chi2_pvalue(chi2, dof) or float('nan'):.2g}){_alternatives_text(values)};"
                f" {per_case}{_left_out(left)}")
    criterion = (f"95% interval of {what} within {prediction:g} +- {tolerance:g} ({tolerance_name}); cases pooled as"
                 " random effects (between-case variance from the cases, or the measured seed scatter below three)")
    return _judge_estimate(claim, settings, est, prediction, tolerance, [c for c, _, _ in values],
                           criterion=criterion, evidence=evidence,
                           details={"per_case": {c["case"]: item for c, _, item in values}})


# --- the judges ------------------------------------------------------------------------------


def judge_creep_exponential(cases, settings, claim):
    """The creep is exponential: beta of a stretched exponential exp(-(d/l)^beta) is 1, against a Gaussian's 2."""
    return _per_case_claim(claim, cases, settings, "creep_stretch", 1.0, "creep_stretch",
                           "beta of the creep's stretched exponential exp(-(d/l)^beta) below -R - lambda/2")


def judge_creep_length(cases, settings, claim):
    """The creep's decay length is lambda/2, with lambda measured apart from the creep, by the layer's line at -R."""
    return _per_case_claim(claim, cases, settings, "creep_over_layer_lambda", 1.0, "creep_length",
                           "the creep decay length over half the layer's lambda (v(-R) = gamma0 lambda/2 on the line)")


def judge_layer_linear(cases, settings, claim):
    """The flowing layer is linear on [-R + lambda/2, -lambda/2]: its shear rate does not change across it."""
    return _per_case_claim(claim, cases, settings, "layer_curvature", 0.0, "layer_curvature",
                           "the relative change of the layer's shear rate across [-R + lambda/2, -lambda/2], 2 c dz / b")


def _gamma0_points(cases, claim, left):
    """(case, R, theta, gamma0 estimate) for the cases whose model gamma0, R and theta are known."""
    used, out = _eligible(cases, claim)
    left.extend(out)
    points = []
    for case in used:
        fit = case["record"].get("fit") or {}
        if fit.get("gamma0") is None or not fit.get("gamma0_err"):
            left.append(f"{case['case']}: no fitted gamma0 with an error")
            continue
        points.append((case, float(fit["R"]), case.get("theta_deg"),
                       Estimate(float(fit["gamma0"]), float(fit["gamma0_err"]))))
    return points


def _independence(claim, cases, settings, key, label, group_keys, vary_hint):
    """The model's gamma0 against one variable, within groups of cases that differ only in it.

    gamma0 is the fitted parameter of the form the case uses; the layer's
    slope equals it only when lambda << R. For R and theta, which move
    together in a drum, one regression on both separates them when the
    cases vary them apart; otherwise the verdict names the confounding.
    """
    left: list = []
    points = _gamma0_points(cases, claim, left)
    tolerance = settings.gamma0_change
    if not points and "in_domain" in claim.needs and _no_case_in_domain(cases):
        return _outside_domain(claim, settings, cases, left, tolerance, 0.0, f"gamma0 against {label}")
    groups: dict = {}
    for point in points:
        x = point[1] if key == "R" else point[0].get(key)
        if x is None:
            left.append(f"{point[0]['case']}: no {label}")
            continue
        groups.setdefault(tuple(point[0].get(k) for k in group_keys), []).append((point, float(x)))
    best = max(groups.values(), key=lambda g: (len({round(x, 9) for _, x in g}), len(g)), default=[])
    distinct = len({round(x, 9) for _, x in best})
    if distinct < 2:
        return _row(claim, settings, verdict="not tested", tolerance=tolerance, prediction=0.0,
                    evidence=f"no group of cases in the domain that differ in {label} ({', '.join(group_keys)} the"
                             f" same) has two values of it{_left_out(left)}", decide_with=vary_hint,
                    domain=domain_text([p[0] for p, _ in best]))
    x = np.array([x for _, x in best])
    y = np.array([p[3].value for p, _ in best])
    e = np.array([p[3].err * settings.seed_scatter_ratio for p, _ in best])  # a realisation's gamma0 scatters more
    coef, cov, chi2, dof = weighted_polynomial(x, y, e, 1, float(np.mean(x)))
    b, b_err = float(coef[1]), math.sqrt(cov[1, 1]) * birge_scale(chi2, dof)
    span, mean = float(np.ptp(x)), float(coef[0])
    est = Estimate(b * span / mean, b_err * span / abs(mean))
    confound = ""
    details = {"cases": [p[0]["case"] for p, _ in best], "x": x.tolist(), "gamma0": y.tolist(), "err": e.tolist()}
    if key in ("R", "theta_deg"):
        other_key = "theta_deg" if key == "R" else "R"
        other = np.array([(p[2] if other_key == "theta_deg" else p[1]) or np.nan for p, _ in best], float)
        if np.all(np.isfinite(other)) and np.ptp(other) > 0 and x.size >= 3:
            corr = float(np.corrcoef(x, other)[0, 1])
            details["correlation_with_" + ("theta" if key == "R" else "R")] = corr
            if x.size >= 4 and abs(corr) < 0.95:
                design = np.column_stack([np.ones_like(x), x - x.mean(), other - other.mean()])
                sol, cov2, c2, d2 = weighted_linear_fit(design, y, e)
                cov2 = cov2 * birge_variance(c2, d2)
                est = Estimate(float(sol[1]) * span / float(sol[0]), math.sqrt(cov2[1, 1]) * span / abs(float(sol[0])))
                confound = (f"; one regression on R and theta (correlation {corr:+.2f}) holds the other fixed")
                details["joint_regression"] = {"coef": sol.tolist(), "chi2": c2, "dof": d2}
            else:
                confound = (f"; R and theta move together in these cases (correlation {corr:+.2f}): this change is"
                            f" that of both, and the campaign cannot tell which one causes it")
    evidence = (f"the model's gamma0 {y.min():.3g}-{y.max():.3g} over {label} {x.min():.3g}-{x.max():.3g}"
                f" ({len(best)} cases in the domain, {distinct} values, same {', '.join(group_keys)}); relative"
                f" change over the range {_fmt(est)}; errors widened by the seed scatter"
                f" {settings.seed_scatter_ratio:g}; straight-line chi2 = {chi2:.3g} on {dof} dof{confound}"
                f"{_left_out(left)}")
    criterion = (f"95% interval of the relative change of the model's gamma0 over the {label} range within"
                 f" 0 +- {tolerance:g} (gamma0_change), weighted straight line, Birge-scaled")
    row = _judge_estimate(claim, settings, est, 0.0, tolerance, [p[0] for p, _ in best], criterion=criterion,
                          evidence=evidence, details=details)
    if "move together" in confound:
        row["decide_with"] = (("" if not row["decide_with"] else row["decide_with"] + "; ")
                              + "to separate R from theta: vary H at one Omega (R changes, theta barely), or the end"
                                " walls or the friction at one Omega and H (theta changes)")
        if row["verdict"] == "fails":
            row["verdict"] = "inconclusive"
            row["evidence"] += "; a change is measured but cannot be given to this variable alone"
    return row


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


def _flux_R17(fit: Mapping) -> tuple[float, float]:
    """sqrt(R^2 + lambda R + lambda^2/2) of a fit and its error: Eq. 17's R_17 as the Eq. 11 profile's flux gives it."""
    R, lam = float(fit["R"]), float(fit["lam"])
    order = fit["covariance_order"]
    cov = np.array(fit["covariance"], float)
    value = math.sqrt(R * R + lam * R + 0.5 * lam * lam)
    grad = np.zeros(len(order))
    grad[order.index("R")] = (2.0 * R + lam) / (2.0 * value)
    grad[order.index("lam")] = (R + lam) / (2.0 * value)
    return value, float(math.sqrt(max(grad @ cov @ grad, 0.0)))


def _finite_ratio(case: dict) -> Estimate:
    """R over the finite-lambda prediction of the case's own gamma0 and lambda, with the fit's covariance."""
    fit = case["record"]["fit"]
    order = fit["covariance_order"]
    cov = np.array(fit["covariance"], float)
    x0 = {name: float(fit[name]) for name in ("gamma0", "lam", "R")}

    def ratio(x):
        R17 = case["H"] * math.sqrt(4.0 * case["omega"] / (3.0 * x["gamma0"]))
        return x["R"] / finite_lambda_thickness(R17, x["lam"])

    value = ratio(x0)
    grad = np.zeros(len(order))
    for name in x0:
        step = 1e-6 * max(abs(x0[name]), 1e-9)
        grad[order.index(name)] = (ratio({**x0, name: x0[name] + step}) - ratio({**x0, name: x0[name] - step})) / (2 * step)
    return Estimate(value, float(math.sqrt(max(grad @ cov @ grad, 0.0))))


def judge_R_scaling(cases, settings, claim):
    """Eq. 17 without the lambda << R step: R^2 + lambda R + lambda^2/2 = H^2 (4 Omega / 3 gamma0).

    The flux condition Q = 0 with each case's own Eq. 11 profile gives R
    from its gamma0 and lambda at any R/lambda
    (:func:`model.equations.finite_lambda_thickness`); the prefactor part is
    R over that prediction, and the exponents of Omega and H are fitted to
    gamma0^(1/2) (R^2 + lambda R + lambda^2/2)^(1/2) = c H^beta Omega^alpha,
    which Eq. 17 puts at beta = 1 and alpha = 1/2.
    """
    used, left = _eligible(cases, claim)
    points = []
    for case in used:
        fit = case["record"].get("fit") or {}
        if fit.get("R") is None or not fit.get("R_err") or fit.get("covariance") is None or fit.get("lam") is None:
            left.append(f"{case['case']}: no fitted R and lambda with their covariance")
            continue
        try:
            _finite_ratio(case)
        except (ValueError, ZeroDivisionError) as exc:
            left.append(f"{case['case']}: {exc}")
            continue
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
    flux = [_flux_R17(c["record"]["fit"]) for c in best]
    g0 = np.array([c["record"]["fit"]["gamma0"] for c in best], float)
    y = np.array([f[0] for f in flux]) * np.sqrt(g0)
    y_err = np.array([f[1] for f in flux]) * np.sqrt(g0)
    varies = {"Omega": len(set(omega.tolist())) >= 2, "H": len(set(H.tolist())) >= 2}
    cols, names = [], []
    if varies["Omega"]:
        cols.append(omega)
        names.append("Omega")
    if varies["H"]:
        cols.append(H)
        names.append("H")
    if cols:
        fitted = _power_law_fit(cols, y, y_err, with_offset=False)
        if fitted is not None:
            p, cov, chi2, dof = fitted
            details["power_law"] = {"quantity": "gamma0^(1/2) (R^2 + lambda R + lambda^2/2)^(1/2)", "chi2": chi2,
                                    "dof": dof, "p_value": chi2_pvalue(chi2, dof)}
            for k, name in enumerate(names):
                est = Estimate(float(p[1 + k]), float(math.sqrt(cov[1 + k, 1 + k])))
                target, tol = (0.5, settings.eq17_omega_exponent) if name == "Omega" else (1.0, settings.eq17_H_exponent)
                parts[f"exponent of {name}"] = (est, target, tol)
    ratios = [_finite_ratio(c) for c in best]
    est, chi2_r, dof_r = _combine(ratios, settings)
    parts["prefactor ratio"] = (est, 1.0, settings.eq17_prefactor)
    details["prefactor_per_case"] = {c["case"]: r.to_dict() for c, r in zip(best, ratios, strict=True)}
    leading = [c["record"]["fit"]["R"] / (c["H"] * math.sqrt(4.0 * c["omega"] / (3.0 * c["record"]["fit"]["gamma0"])))
               for c in best]
    details["leading_order_ratio_per_case"] = dict(zip([c["case"] for c in best], leading, strict=True))
    judged = {name: verdict_from_interval(e, target, tol) for name, (e, target, tol) in parts.items()}
    not_tested = [f"exponent of {name}" for name, ok in varies.items() if not ok]
    decisive = max(judged, key=lambda n: (_ORDER[judged[n]], n == "prefactor ratio"))
    d_est, d_target, d_tol = parts[decisive]
    verdict = judged[decisive]
    summary = "; ".join(f"{name} {_fmt(e)} against {target:g} +- {tol:g}: {judged[name]}"
                        for name, (e, target, tol) in parts.items())
    evidence = (f"{len(best)} cases (one material and restitution), H {H.min():g}-{H.max():g}, Omega"
                f" {omega.min():g}-{omega.max():g}; {summary}; R over Eq. 17's leading order H (4 Omega / 3"
                f" gamma0)^(1/2) is {min(leading):.3g}-{max(leading):.3g}, which the finite-lambda flux explains"
                f" by -lambda/2 - lambda^2/(8 R)"
                + (f"; not tested: {', '.join(not_tested)} (the campaign has one value)" if not_tested else "")
                + _left_out(left))
    criterion = ("each tested part's 95% interval within its tolerance (eq17_omega_exponent, eq17_H_exponent,"
                 " eq17_prefactor); the claim takes its worst part, here the " + decisive
                 + "; the prefactor against the flux condition with each case's own gamma0 and lambda"
                 " (R^2 + lambda R + lambda^2/2 = H^2 4 Omega / 3 gamma0), not only its lambda << R limit")
    decide = ""
    if verdict == "inconclusive":
        decide = decide_cost(d_est, d_target, d_tol, best)
    elif not_tested:
        decide = ("sweep drum.radius at one Omega (3 values of H or more inside H/R >= 3) to test the exponent of H"
                  if "exponent of H" in not_tested else "sweep drum.omega to test the exponent of Omega")
    details["parts"] = {name: {**e.to_dict(), "prediction": target, "tolerance": tol, "verdict": judged[name]}
                        for name, (e, target, tol) in parts.items()}
    return _row(claim, settings, verdict=verdict, measured=d_est.value, uncertainty=d_est.half_width,
                prediction=d_target, tolerance=d_tol, criterion=criterion, decide_with=decide, evidence=evidence,
                details=details, domain=domain_text(best))


def judge_nu_two_plateaus(cases, settings, claim):
    """Eq. 10: two plateaus of nu joined by an exponential of length lambda, the layer's at nu_l* / nu_c* of the bed's.

    The transition length is an independent lambda (twice the velocity
    creep's decay length). The bed's own plateau is not predicted (the paper
    sets nu_0 = nu_c* without investigating it): it is reported against a
    static bed in the same confinement (:func:`drumflow.campaign.shapes.confined_packing`).
    """
    used, left = _eligible(cases, claim)
    lengths, ratios, per_case = [], [], {}
    for case in used:
        nu = case["shapes"].get("nu")
        if nu is None:
            left.append(f"{case['case']}: the volume fraction did not fit two plateaus")
            continue
        lengths.append((case, _estimate(nu["transition_over_lambda"])))
        if nu.get("layer_over_bed") is not None:
            ratios.append((case, _estimate(nu["layer_over_bed"])))
        per_case[case["case"]] = nu
    if not lengths:
        if _no_case_in_domain(cases):
            return _outside_domain(claim, settings, cases, left, settings.nu_transition, 1.0, "nu's two plateaus")
        return _row(claim, settings, verdict="not tested", evidence=f"no case's volume fraction was fitted{_left_out(left)}",
                    decide_with="fitted cases")
    parts = {}
    for name, items, target, tol in (("transition length / lambda", lengths, 1.0, settings.nu_transition),
                                     ("layer plateau / bed plateau", ratios, NU_L / NU_C, settings.nu_ratio)):
        if items:
            est, _, _ = _combine([e for _, e in items], settings)
            parts[name] = (est, target, tol, verdict_from_interval(est, target, tol))
    decisive = max(parts, key=lambda n: _ORDER[parts[n][3]])
    est, target, tol, verdict = parts[decisive]
    beds = [(n["bed_plateau"], n.get("confined_packing"), n.get("gap")) for n in per_case.values()]
    confinement = "; ".join(
        f"bed plateau {b:.3g} against {c:.3g} for two close-packed monolayers in a {g:g} d gap" for b, c, g in beds
        if c is not None)
    evidence = ("; ".join(f"{name} {_fmt(e)} against {t:.3g} +- {tl:g}: {v}" for name, (e, t, tl, v) in parts.items())
                + f" over {len(per_case)} case(s); the bed's packing is confinement's, not nu_c* = {NU_C:g}"
                + (f" ({confinement})" if confinement else "") + _left_out(left))
    criterion = ("both parts' 95% intervals within tolerance (nu_transition, nu_ratio); nu fitted as a plateau above"
                 " -R and an exponential approach to the bed's plateau below it; the claim takes the worse part;"
                 " the bed's plateau itself is reported, not judged")
    return _row(claim, settings, verdict=verdict, measured=est.value, uncertainty=est.half_width, prediction=target,
                tolerance=tol, criterion=criterion, evidence=evidence,
                decide_with=decide_cost(est, target, tol, [c for c, _ in lengths]) if verdict == "inconclusive" else "",
                details={"parts": {n: {**e.to_dict(), "verdict": v} for n, (e, _, _, v) in parts.items()},
                         "per_case": per_case}, domain=domain_text([c for c, _ in lengths]))


def judge_temperature_constant(cases, settings, claim):
    """The paper's T is a global effective temperature, the noise that drives collisions: reported, not judged.

    The measured granular temperature is the local velocity variance, which
    the paper does not predict; its span across the layer is an observation.
    """
    spans = [(c, c["shapes"]["temperature_log_span"]) for c in cases if (c.get("shapes") or {}).get("temperature_log_span")]
    observed = "; ".join(f"{c['case']}: ln(T_top/T_bottom) = {t['value']:.3g} +- {t['stat_err']:.2g}" for c, t in spans)
    return _row(claim, settings, verdict="not tested", tolerance=settings.temperature_log_span,
                evidence=("the paper's T is a global effective temperature (the noise that drives collisions, Eq. 4),"
                          " not the local velocity variance a coarse-graining measures, so no measured profile tests"
                          " it; observed span of the local temperature across the layer: " + (observed or "none")),
                decide_with="a measure of the packing's global effective temperature (e.g. from the bed's"
                            " fluctuations), which the paper does not define operationally",
                domain=domain_text([c for c, _ in spans]),
                details={"per_case": {c["case"]: t for c, t in spans}})


def judge_surface_shear(cases, settings, claim):
    """The full model (Eqs. 4, 5 and 8) has the shear falling to zero over lambda below the surface; Eq. 11 drops it."""
    used, left = _eligible(cases, claim)
    items = [(c, c["shapes"]["surface_shear"]) for c in used if c["shapes"].get("surface_shear")]
    left += [f"{c['case']}: the full form did not fit" for c in used if not c["shapes"].get("surface_shear")]
    tol = settings.surface_shear_delta_aic
    if not items:
        return _row(claim, settings, verdict="not tested", tolerance=tol,
                    evidence=f"no case was fitted in both forms{_left_out(left)}", decide_with="fitted cases")
    total = float(sum(s["delta_aic_scaled"] for _, s in items))
    verdict = "holds" if total < -tol else ("fails" if total > tol else "inconclusive")
    per_case = "; ".join(f"{c['case']}: {s['delta_aic_scaled']:+.3g} (chi2/dof {s['chi2_red_asymptotic']:.3g}"
                         f" against {s['chi2_red_full']:.3g})" for c, s in items)
    evidence = (f"summed Delta AIC (full form minus Eq. 11, each in units of its case's better reduced chi2) ="
                f" {total:+.3g} over {len(items)} case(s): "
                + ("the shear stays constant up to the surface, where the full model has it fall to zero"
                   if total > 0 else "the shear falls near the surface, as the full model has it")
                + f"; {per_case}" + _left_out(left))
    criterion = (f"the full model's fall of the shear over lambda below the surface holds when the summed Delta AIC"
                 f" is below -{tol:g} (surface_shear_delta_aic) and fails when the constant shear of Eq. 11 fits"
                 f" better by more than +{tol:g}; both forms have 3 parameters, so Delta AIC = Delta chi2")
    return _row(claim, settings, verdict=verdict, measured=total, uncertainty=None, prediction=None, tolerance=tol,
                criterion=criterion, evidence=evidence,
                decide_with=("more cases or longer averaging: the two forms differ only within lambda of the surface"
                             if verdict == "inconclusive" else ""),
                details={"per_case": {c["case"]: s for c, s in items}}, domain=domain_text([c for c, _ in items]))


def judge_creep_needs_nonlocal(cases, settings, claim):
    """Does the creep need a non-local rheology? The paper's model ranked against local mu(I) and non-local fluidity.

    On each case's creep rows, the chi^2 of local mu(I) minus that of the
    paper's model (each in units of the case's better reduced chi^2),
    summed: the creep needs the non-local description when local mu(I) is
    worse by more than the tolerance. Non-local fluidity is ranked beside
    them by the same creep chi^2 and by AIC over the whole profile.
    """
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
        return _row(claim, settings, verdict="not tested", tolerance=tol,
                    evidence=f"no case with a stress profile met the claim's preconditions{_left_out(left)}",
                    decide_with="cases run with output.contacts: true (+5% CPU), their stress coarse-grained"
                                " (postproc.stress), e.g. config/paper_domain.yaml")
    total, total_fluidity, per_case = 0.0, 0.0, []
    for case, r in items:
        local, bm, fluid = r["local_mu_I"], r["bonamy_mills"], r["nonlocal_fluidity"]
        scale = max(1.0, min(local["chi2_red"], bm["chi2_red"], fluid["chi2_red"]))
        creep_chi2 = {name: m["creep_rows"] * m["creep_residual"] ** 2 / scale
                      for name, m in (("local", local), ("bm", bm), ("fluidity", fluid))}
        delta, delta_f = creep_chi2["local"] - creep_chi2["bm"], creep_chi2["local"] - creep_chi2["fluidity"]
        total += delta
        total_fluidity += delta_f
        ranking = sorted((("Bonamy-Mills", bm["aic"]), ("local mu(I)", local["aic"]), ("non-local fluidity", fluid["aic"])),
                         key=lambda kv: kv[1])
        per_case.append(f"{case['case']}: local minus Bonamy-Mills {delta:+.3g}, local minus fluidity {delta_f:+.3g}"
                        f" (creep residuals {local['creep_residual']:.3g}, {bm['creep_residual']:.3g},"
                        f" {fluid['creep_residual']:.3g}); by AIC " + " < ".join(n for n, _ in ranking))
    verdict = "holds" if total > tol else ("fails" if total < -tol else "inconclusive")
    evidence = (f"summed creep chi2, local mu(I) minus the paper's non-local model, each in units of its case's best"
                f" reduced chi2 = {total:+.3g} over {len(items)} case(s) (local mu(I) minus non-local fluidity:"
                f" {total_fluidity:+.3g}); " + "; ".join(per_case) + _left_out(left))
    criterion = (f"the creep needs a non-local model when local mu(I) fits the creep rows worse than the paper's"
                 f" model by more than {tol:g} in summed chi2 (creep_nonlocal_delta_chi2), and does not when the"
                 f" difference is below -{tol:g}; non-local fluidity is ranked beside them")
    return _row(claim, settings, verdict=verdict, measured=total, tolerance=tol, criterion=criterion, evidence=evidence,
                decide_with="more cases with contact stress" if verdict == "inconclusive" else "",
                details={"per_case": {c["case"]: r for c, r in items}, "local_minus_fluidity": total_fluidity},
                domain=domain_text([c for c, _ in items]))


CLAIMS: dict[str, Claim] = {c.claim_id: c for c in (
    Claim("creep_exponential", "in the static phase the velocity decays exponentially with depth", "Eq. 11",
          "beta of the creep's stretched exponential exp(-(d/l)^beta)", "1", ("creep_stretch",),
          ("fitted", "steady", "rolling", "in_domain"), judge_creep_exponential,
          ("lambda_small", "rolling")),
    Claim("creep_length", "the creep's decay length is lambda/2", "Eq. 11",
          "creep decay length / (lambda/2), lambda from the layer's line at -R", "1", ("creep_length",),
          ("fitted", "steady", "rolling", "in_domain"), judge_creep_length, ("lambda_small", "rolling")),
    Claim("layer_linear", "in the flowing layer the velocity is linear in depth", "Eq. 11",
          "relative change of dv/dz across [-R + lambda/2, -lambda/2]", "0", ("layer_curvature",),
          ("fitted", "steady", "rolling", "in_domain"), judge_layer_linear, ("lambda_small", "rolling")),
    Claim("gamma0_vs_R", "the shear rate gamma0 does not depend on the layer thickness R", "Eq. 12",
          "relative change of the model's gamma0 over the R range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling", "in_domain"), judge_gamma0_vs_R, ("lambda_small", "rolling")),
    Claim("gamma0_vs_theta", "gamma0 does not depend on the flow angle theta", "Eq. 12",
          "relative change of the model's gamma0 over the theta range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling", "in_domain"), judge_gamma0_vs_theta, ("lambda_small", "rolling")),
    Claim("gamma0_vs_restitution", "gamma0 does not depend on the restitution of the grains", "Eq. 12",
          "relative change of the model's gamma0 over the restitution range", "0", ("gamma0_change",),
          ("fitted", "steady", "rolling", "in_domain"), judge_gamma0_vs_restitution, ("lambda_small", "rolling")),
    Claim("theta_linear_in_omega", "theta = Phi_M + p Omega", "Eq. 14",
          "alpha in theta = Phi_M + p Omega^alpha", "1", ("eq14_exponent",),
          ("steady", "rolling"), judge_theta_linear_in_omega, ("H_large", "rolling")),
    Claim("R_scaling", "R = H (4 Omega / 3 gamma0)^(1/2), as R^2 + lambda R + lambda^2/2 = H^2 4 Omega / 3 gamma0"
          " at finite lambda", "Eq. 17",
          "exponents of Omega and H, and R over the finite-lambda prediction", "1/2, 1 and 1",
          ("eq17_omega_exponent", "eq17_H_exponent", "eq17_prefactor"),
          ("fitted", "steady", "rolling", "scale_separation"), judge_R_scaling, ("H_large", "rolling")),
    Claim("nu_two_plateaus", "the volume fraction has two plateaus joined over lambda, the layer's at nu_l*/nu_c* of"
          " the bed's", "Eq. 10",
          "transition length / lambda, and layer plateau / bed plateau", "1 and 0.86", ("nu_transition", "nu_ratio"),
          ("fitted", "steady", "rolling", "in_domain"), judge_nu_two_plateaus, ("lambda_small", "rolling")),
    Claim("temperature_constant", "the effective temperature is constant in the whole packing", "Eq. 4",
          "none: the local temperature's span across the layer is reported", "-", ("temperature_log_span",),
          ("fitted", "steady", "rolling"), judge_temperature_constant, ("rolling",)),
    Claim("surface_shear", "the shear rate falls to zero over lambda below the free surface (the full model of"
          " Eqs. 4, 5 and 8), where Eq. 11 keeps it constant", "Eq. 8 and 11",
          "summed Delta AIC of the full form against Eq. 11", "< 0", ("surface_shear_delta_aic",),
          ("fitted", "steady", "rolling"), judge_surface_shear, ("rolling",)),
    Claim("creep_needs_nonlocal", "the creep needs a non-local rheology: local mu(I) fails in the creep where the"
          " paper's non-local model holds (ranked beside non-local fluidity, Kamrin & Koval 2012)", "Eqs. 4-5 and 8",
          "summed creep chi2 of local mu(I) minus the paper's model", "> 0", ("creep_nonlocal_delta_chi2",),
          ("fitted", "steady", "rolling"), judge_creep_needs_nonlocal, ("rolling",)),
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
