r"""Verdicts on the model's claims from a campaign's fits."""

import math

import numpy as np

__all__ = ["judge_claims"]


CREEP_MIN_DECADES = 2.0
"""A case shows the exponential creep when its log-linear fit spans this many decades..."""
CREEP_MIN_R2 = 0.98
"""...with at least this r^2 of ln v against z."""
LINEAR_MIN_R2 = 0.99
"""A case shows the linear flowing layer when its straight-line fit has at least this r^2."""
TREND_SIGMAS = 3.0
"""A dependence of gamma0 on R, theta or restitution counts when its trend exceeds this many errors."""
EQ17_TOLERANCE = 0.2
"""R agrees with Eq. 17 when the fitted R = c H Omega^(1/2) has c within this fraction of Eq. 17's."""


def _verdict(claim: str, verdict: str, evidence: str) -> dict:
    return {"claim": claim, "verdict": verdict, "evidence": evidence}


def _count_verdict(passed: int, total: int) -> str:
    if total == 0:
        return "not tested"
    if passed == total:
        return "supported"
    return "not supported" if passed == 0 else "partly supported"


def _trend(x: np.ndarray, y: np.ndarray, err: np.ndarray) -> tuple[float, float, float]:
    """Weighted straight line y = a + b x: (b, error of b, relative change of y over the x range)."""
    w = 1.0 / err**2
    xm = np.sum(w * x) / np.sum(w)
    sxx = np.sum(w * (x - xm) ** 2)
    b = float(np.sum(w * (x - xm) * y) / sxx)
    a = float(np.sum(w * y) / np.sum(w) - b * xm)
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    dof = max(1, x.size - 2)
    b_err = math.sqrt(max(1.0, chi2 / dof) / sxx)
    change = b * float(np.ptp(x)) / float(np.average(y, weights=w))
    return b, b_err, change


def _independence(rows: list[dict], key: str, name: str, unit: str) -> dict:
    claim = f"gamma0 (the slope of the flowing layer) does not depend on {name}"
    used = [r for r in rows if r.get("slope") is not None and r.get(key) is not None and r["slope_err"]]
    values = {round(float(r[key]), 9) for r in used}
    if len(values) < 2:
        return _verdict(claim, "not tested", f"the campaign has {len(values)} value(s) of {name} with a fitted slope")
    x = np.array([float(r[key]) for r in used])
    y = np.array([float(r["slope"]) for r in used])
    e = np.array([float(r["slope_err"]) for r in used])
    b, b_err, change = _trend(x, y, e)
    verdict = "supported" if abs(b) <= TREND_SIGMAS * b_err else "not supported"
    return _verdict(claim, verdict,
                    f"slope {y.min():.3g}-{y.max():.3g} over {name} {x.min():.3g}-{x.max():.3g}{unit} ({len(used)} cases);"
                    f" trend {b:.3g} +- {b_err:.2g} per{unit or ' unit'}, {100 * change:+.0f}% over the range"
                    f" ({abs(b) / b_err:.1f} errors; the threshold is {TREND_SIGMAS:g})")


def judge_claims(result: dict) -> list[dict]:
    """Verdicts on the model's claims from a campaign's fits.

    Each claim is ``supported``, ``partly supported`` (some cases only),
    ``not supported`` or ``not tested`` (the campaign cannot tell), with the
    evidence in numbers. The thresholds are the module constants above.

    Parameters
    ----------
    result : dict
        The output of :func:`fit_across_cases` (without ``verdicts``).

    Returns
    -------
    list of dict
        ``claim``, ``verdict`` and ``evidence`` for each claim.
    """
    rows = result["cases"]
    verdicts = []
    fitted = [r for r in rows if r["status"] == "fitted"]

    creep = [r for r in fitted if (r.get("creep_decades") or 0) >= CREEP_MIN_DECADES and (r.get("creep_r2") or 0) >= CREEP_MIN_R2]
    lam = result["shared"].get("lam")
    lengths = [r["decay_length"] for r in fitted if r.get("decay_length")]
    evidence = (f"{len(creep)} of {len(rows)} cases show >= {CREEP_MIN_DECADES:g} decades with r2 >= {CREEP_MIN_R2:g}")
    if lengths:
        evidence += f"; decay lengths {min(lengths):.3g}-{max(lengths):.3g} d"
        evidence += f" against lambda/2 = {lam / 2:.3g} d of the shared fit" if lam else ""
    decades = [r["creep_decades"] for r in fitted if r.get("creep_decades")]
    evidence += f"; {min(decades):.2g}-{max(decades):.2g} decades" if decades else ""
    verdicts.append(_verdict("the velocity decays exponentially with depth in the static phase",
                             _count_verdict(len(creep), len(rows)), evidence))

    linear = [r for r in fitted if (r.get("linear_r2") or 0) >= LINEAR_MIN_R2]
    slopes = [r["slope"] for r in fitted if r.get("slope")]
    evidence = f"{len(linear)} of {len(rows)} cases with r2 >= {LINEAR_MIN_R2:g}"
    evidence += f"; slopes {min(slopes):.3g}-{max(slopes):.3g} sqrt(g/d)" if slopes else ""
    verdicts.append(_verdict("the velocity is linear in the flowing layer",
                             _count_verdict(len(linear), len(rows)), evidence))

    verdicts.append(_independence(rows, "R", "the layer thickness R", " d"))
    verdicts.append(_independence(rows, "theta_deg", "the flow angle theta", " deg"))
    verdicts.append(_independence(rows, "restitution", "the restitution", ""))

    angle = result["flow_angle"]
    claim = "theta = Phi_M + p Omega (Eq. 14)"
    rates = angle.get("n_rates", 0)
    if angle.get("status") != "fitted" or rates < 3:
        verdicts.append(_verdict(claim, "not tested",
                                 f"{rates} rotation rate(s) with a flow angle in one series; a line needs 3"))
    else:
        chi2 = angle.get("chi2_red")
        verdict = "supported" if chi2 is not None and chi2 <= 4.0 else "partly supported"
        others = len(angle.get("by_series", {})) - 1
        verdicts.append(_verdict(claim, verdict,
                                 f"Phi_M = {angle['phi_M_deg']:.3g} +- {angle['phi_M_err_deg']:.2g} deg, p = {angle['p']:.3g}"
                                 f" +- {angle['p_err']:.2g} over {rates} rates of series {angle['series']};"
                                 f" chi2/dof = {chi2:.3g} (a straight line within its errors when <= 4)"
                                 + (f"; {others} other series not on this line" if others else "")))

    scaling = result["thickness_scaling"]
    claim = "R = H (4 Omega / 3 gamma0)^(1/2) (Eq. 17)"
    if scaling.get("status") != "fitted" or scaling.get("slope_eq17") is None:
        verdicts.append(_verdict(claim, "not tested", str(scaling.get("reason") or "no shared gamma0")))
    else:
        ratio = scaling["slope"] / scaling["slope_eq17"]
        verdict = "supported" if abs(ratio - 1.0) <= EQ17_TOLERANCE else "not supported"
        verdicts.append(_verdict(claim, verdict,
                                 f"R = c H Omega^(1/2) with c = {scaling['slope']:.3g} +- {scaling['slope_err']:.2g},"
                                 f" Eq. 17 with the shared gamma0 says {scaling['slope_eq17']:.3g}"
                                 f" (ratio {ratio:.2f}; agreement within {100 * EQ17_TOLERANCE:.0f}%)"))
    return verdicts

