r"""Judge a campaign from its profiles: the case table in, ``verdicts.csv`` and ``campaign.json`` out.

``python -m drumflow judge CAMPAIGN.csv -o OUTDIR`` and the workflow's
``judge_campaign`` rule both call :func:`judge_campaign_file`, so profiles
from this workflow or from another DEM code, written in the profile CSV
format (:mod:`drumflow_base.profile_table`), are judged the same way.

The case table
--------------
One row per case:

- ``case`` (a name) and ``profiles`` (a profile CSV, relative to the table,
  with its JSON sidecar beside it);
- ``omega`` (sqrt(g/d)) and ``H`` (d);
- optional: ``restitution``; ``series`` (cases of one drum and material that
  differ in Omega alone: Eq. 14 is fitted per series); ``family`` (cases of
  one material and drum walls, which may differ in Omega, H, restitution and
  seed: the independence tests and Eq. 17 compare cases within a family);
  ``theta_deg``, ``theta_err_deg`` and ``noise_floor``, which override the
  sidecar (the sidecar may be missing when they are given); ``cpu_s`` and
  ``average_fraction`` (the CPU seconds of the case's DEM run, in the
  workflow the runner's ``cpu_time_s``, and the share of its steps spent
  averaging): an inconclusive verdict prices the new
  seeds that would decide it from ``cpu_s``, whole runs each;
  ``average_fraction`` is carried into the case table as a record only
  (it priced longer averaging before ``decide_with`` asked for seeds,
  docs/verdicts.md); ``variants``: profile CSVs of the same
  run coarse-grained with other analysis choices (another kernel, another
  surface reference), separated by ``;``: half the spread of every measured
  quantity over them is added to its systematic error; ``flow_regime``: the
  regime the run was measured in (dem_cases.diagnostics: static, avalanching,
  rolling, cataracting, centrifuging), which decides the ``rolling``
  precondition when given (the Froude number decides it otherwise);
  ``particle_steps``: the grains times the steps LIGGGHTS ran for the case
  (a record of its cost, with ``cpu_s``).

Each case is fitted in both forms (:func:`model.fit_profile_file`), its
shapes are measured (:mod:`drumflow.campaign.shapes`), its preconditions
checked, and every claim of :data:`drumflow.campaign.verdicts.CLAIMS` judged.
"""

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from dem_cases.regimes import FROUDE_CENTRIFUGING
from drumflow.campaign.cases import scene_family
from drumflow.campaign.errors import CampaignError
from drumflow.campaign.fits import fit_across_cases
from drumflow.campaign.shapes import compare_forms, measure_case
from drumflow.campaign.verdicts import CLAIMS, VERDICT_COLUMNS, Settings, judge_claims
from drumflow_base.io import atomic_open, write_json
from drumflow_base.profile_table import read_profile_table, sidecar_path
from drumflow_base.run_record import RunRecordError, read_diagnostics
from drumflow_base.stats import json_safe
from model import fit_profile_file
from model.errors import ModelError
from model.profile_fit import DEFAULT_WALL_MARGIN
from model.rivals import STRESS_INPUT_COLUMNS, compare_profile_file

__all__ = ["CASE_COLUMNS", "assemble_case_table", "averaged_fraction", "judge_campaign", "judge_campaign_file", "prepare_case", "read_case_table",
           "scene_family", "write_case_table"]

REQUIRED = ("case", "profiles", "omega", "H")
OPTIONAL = ("restitution", "series", "family", "theta_deg", "theta_err_deg", "noise_floor", "cpu_s",
            "average_fraction", "variants", "flow_regime", "particle_steps")
CASE_COLUMNS = REQUIRED + OPTIONAL
"""The columns of a case table, the required first."""
_NUMBERS = ("omega", "H", "restitution", "theta_deg", "theta_err_deg", "noise_floor", "cpu_s", "average_fraction",
            "particle_steps")
PROFILE_FIELDS = ("z", "velocity_rel", "velocity_rel_err", "volume_fraction", "volume_fraction_err", "temperature")

H_RANGE = (1.0, 1e5)
"""Drum radius H (d): more than one grain, and at most 1e5 d (a 1 m drum of 10 micrometre powder is 5e4 d)."""
OMEGA_MAX = math.sqrt(FROUDE_CENTRIFUGING / H_RANGE[0])
"""Omega (sqrt(g/d)) below which a drum of H > 1 d does not centrifuge; the case's own bound is sqrt(Fr_c / H)."""

RANGES = {
    # column: (low, low included, high, high included, why)
    "omega": (0.0, False, OMEGA_MAX, False,
              f"the drum must turn and must not centrifuge: Omega^2 H below {FROUDE_CENTRIFUGING:g}, the centrifuging"
              f" Froude number of dem_cases.regimes, with H > {H_RANGE[0]:g} d"),
    "H": (H_RANGE[0], False, H_RANGE[1], True, "a drum radius in grain diameters, more than one grain and no larger"
                                               " than any lab drum"),
    "restitution": (0.0, False, 1.0, True, "a coefficient of restitution"),
    "theta_deg": (0.0, False, 90.0, False, "a flow angle of a surface flowing downhill"),
    "theta_err_deg": (0.0, True, 90.0, False, "an error on the flow angle, 0 for none"),
    "noise_floor": (0.0, True, 1.0, False, "a velocity noise floor in sqrt(g d), below the speed a grain gains"
                                           " falling half its diameter, or no creep is left to measure"),
    "cpu_s": (0.0, True, 1e12, False, "CPU seconds of one run, below 3e4 core-years"),
    "average_fraction": (0.0, True, 1.0, True, "a share of the run's steps"),
    "particle_steps": (0.0, True, 1e18, False, "the grains times the steps of one run (a record only)"),
}
"""The range of each number of a case table, and why: a value outside is refused before any fit."""

SIDECAR_NUMBERS = ("theta_deg", "theta_err_deg", "noise_floor")
"""The sidecar's numbers the judge reads (where the case table does not give them), checked against :data:`RANGES`."""


def _allowed(column: str) -> str:
    low, low_in, high, high_in, why = RANGES[column]
    return f"{low:g} {'<=' if low_in else '<'} {column} {'<=' if high_in else '<'} {high:g} ({why})"


def _in_range(value: float, column: str) -> bool:
    low, low_in, high, high_in, _ = RANGES[column]
    return (value >= low if low_in else value > low) and (value <= high if high_in else value < high)


def _number(text: str, column: str, where: str) -> float | None:
    text = text.strip()
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        raise CampaignError(f"{where}: column {column!r} has a non-numeric value {text!r}") from None
    if not (math.isfinite(value) and _in_range(value, column)):
        raise CampaignError(f"{where}: column {column!r} has {text!r}; allowed: {_allowed(column)}")
    return value


def _check_froude(case: dict, where: str) -> None:
    """Refuse a case whose drum centrifuges: Omega^2 H >= the centrifuging Froude number."""
    omega, H = case["omega"], case["H"]
    if omega * omega * H >= FROUDE_CENTRIFUGING:
        raise CampaignError(f"{where}: column 'omega' has {omega!r}; allowed: 0 < omega < sqrt({FROUDE_CENTRIFUGING:g}"
                            f" / H) = {math.sqrt(FROUDE_CENTRIFUGING / H):.4g} at H = {H:g} d (Omega^2 H ="
                            f" {omega * omega * H:.3g}: the drum centrifuges, the bed rides round on the wall)")


def _check_sidecars(case: dict, where: str) -> None:
    """The sidecar numbers the judge will read for `case`, its profile's and its variants', in their ranges.

    The judge reads a profile's ``theta_deg``, ``theta_err_deg`` and
    ``noise_floor`` from its sidecar where the case table leaves them empty,
    and each variant's ``theta_deg`` (and ``noise_floor``, if the table has
    none). A missing or unreadable sidecar is left to the profile reader.
    """
    reads = [(case["profiles"], SIDECAR_NUMBERS)] + [(v, ("theta_deg", "noise_floor")) for v in case["variants"] or ()]
    for profile, keys in reads:
        path = sidecar_path(profile)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError):
            continue
        if not isinstance(data, dict):
            continue
        for key in keys:
            value = data.get(key)
            if case.get(key) is not None or isinstance(value, bool) or not isinstance(value, int | float):
                continue  # given in the table, absent, or not a number (the profile reader names the last)
            if not (math.isfinite(value) and _in_range(float(value), key)):
                raise CampaignError(f"{path}: key {key!r} has {value!r} (the sidecar of the case on {where});"
                                    f" allowed: {_allowed(key)}")


def read_case_table(path: str | Path) -> list[dict]:
    """The rows of a case table, checked, with ``profiles`` resolved against the table's folder.

    Every number must lie in its physical range (:data:`RANGES`), the drum
    must not centrifuge (Omega^2 H below
    :data:`dem_cases.regimes.FROUDE_CENTRIFUGING`), and so must the numbers the
    judge will read from the profiles' sidecars (:data:`SIDECAR_NUMBERS`), so
    that no fit starts on a value that would overflow or mean nothing.

    Raises
    ------
    CampaignError
        Naming the file, the line and the column (or the sidecar and its key)
        and the allowed range: a missing file or column, a bad or out-of-range
        number, a repeated case name, no rows.
    """
    path = Path(path)
    if not path.is_file():
        raise CampaignError(f"{path}: no such case table")
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle, skipinitialspace=True)
            header = [h.strip() for h in (reader.fieldnames or [])]
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CampaignError(f"{path}: not a readable CSV ({exc})") from None
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise CampaignError(f"{path}: missing column {missing[0]!r} (found: {', '.join(header) or 'nothing'})")
    unknown = [c for c in header if c not in CASE_COLUMNS]
    if unknown:
        raise CampaignError(f"{path}: unknown column {unknown[0]!r} (allowed: {', '.join(CASE_COLUMNS)})")
    if not rows:
        raise CampaignError(f"{path}: a header and no cases")
    cases, seen = [], set()
    for line, raw in enumerate(rows, start=2):
        where = f"{path} line {line}"
        row = {k.strip(): (v if v is not None else "") for k, v in raw.items() if k is not None}
        if None in raw:
            raise CampaignError(f"{where}: more fields than the header has")
        name = row["case"].strip()
        if not name:
            raise CampaignError(f"{where}: column 'case' is empty")
        if name in seen:
            raise CampaignError(f"{where}: case {name!r} appears twice")
        seen.add(name)
        case = {"case": name, "profiles": str(path.parent / row["profiles"].strip())}
        if not row["profiles"].strip():
            raise CampaignError(f"{where}: column 'profiles' is empty")
        for column in _NUMBERS:
            value = _number(row.get(column, ""), column, where) if column in row else None
            if column in REQUIRED and value is None:
                raise CampaignError(f"{where}: column {column!r} is empty")
            case[column] = value
        _check_froude(case, where)
        for column in ("series", "family", "flow_regime"):
            case[column] = (row.get(column) or "").strip() or None
        variants = [v.strip() for v in (row.get("variants") or "").split(";") if v.strip()]
        case["variants"] = [str(path.parent / v) for v in variants] or None
        _check_sidecars(case, where)
        cases.append(case)
    return cases


def write_case_table(path: str | Path, cases: Sequence[Mapping]) -> None:
    """Write a case table (the columns of :data:`CASE_COLUMNS` that any case has), atomically."""
    columns = [c for c in CASE_COLUMNS if c in REQUIRED or any(case.get(c) is not None for case in cases)]
    with atomic_open(path) as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for case in cases:
            writer.writerow({c: ("" if case.get(c) is None else
                                 ";".join(case[c]) if isinstance(case[c], list | tuple) else case[c]) for c in columns})


def assemble_case_table(cases: Sequence[Mapping], *, profiles: Sequence[str], diagnostics: Sequence[str],
                        variants: Sequence[str], outdir: str | Path) -> list[dict]:
    """The workflow's case table: each case's row with its profile, variants, CPU seconds and measured regime.

    Parameters
    ----------
    cases : sequence of mapping
        The case rows the workflow knows (case, omega, H, restitution, series, family, average_fraction).
    profiles, diagnostics : sequence of path-like
        In the same order: each case's profile CSV and its LIGGGHTS run's
        ``diagnostics.json``, read by :func:`drumflow_base.run_record.read_diagnostics`:
        ``cpu_s`` is the runner's ``cpu_time_s`` (every rank's CPU seconds;
        empty where the run has none), and the measured flow regime.
    variants : sequence of path-like
        Every analysis variant's profile CSV, ``.../<case>/<variant>/profiles.csv``.
    outdir : path-like
        Where the table is written: the paths in it are relative to it.

    Raises
    ------
    CampaignError
        If a ``diagnostics.json`` is missing or malformed, naming it and the field.
    """
    rows = []
    for case, profile, diag in zip(cases, profiles, diagnostics, strict=True):
        try:
            run = read_diagnostics(diag)
        except RunRecordError as exc:
            raise CampaignError(str(exc)) from None
        own = [os.path.relpath(v, outdir) for v in variants if Path(v).parent.parent.name == case["case"]]
        row = {**case, "profiles": os.path.relpath(profile, outdir), "cpu_s": run.cpu_time_s, "variants": own or None,
               "flow_regime": run.flow_regime}
        if row.get("average_fraction") is not None:
            row["average_fraction"] = averaged_fraction(row["average_fraction"], run.average_stop)
        rows.append(row)
    return rows


def averaged_fraction(planned: float, average_stop: Mapping | None) -> float:
    """The share of a run's steps spent averaging, for a run that may have stopped at its errors.

    The workflow knows the planned share f = A / (A + N) before the run. A run
    that averaged until its errors were met (``diagnostics.json``'s
    ``average_stop``) averaged only r = ``average_time / average_time_max`` of
    A, so its share is f r / (f r + 1 - f).

    >>> averaged_fraction(0.5, {"average_time": 1.0, "average_time_max": 4.0})
    0.2
    >>> averaged_fraction(0.5, None)
    0.5
    """
    if not average_stop or not average_stop.get("average_time_max"):
        return planned
    r = float(average_stop["average_time"]) / float(average_stop["average_time_max"])
    return planned * r / (planned * r + 1.0 - planned)


def _precondition(ok: bool, reason: str, **values) -> dict:
    return {"ok": bool(ok), "reason": reason, **values}


def _preconditions(case: dict, record: dict, shapes: dict, settings: Settings) -> dict:
    fit = record.get("fit") or {}
    status = record["status"]
    froude = case["omega"] ** 2 * case["H"]
    if froude <= settings.froude_rolling_max:
        regime = "rolling"
    elif froude <= settings.froude_cascading_max:
        regime = "cascading"
    else:
        regime = "cataracting or beyond"
    measured = case.get("flow_regime")
    rolling = froude <= settings.froude_rolling_max and measured in (None, "rolling")
    rolling_reason = f"Froude number Omega^2 H = {froude:.3g}: {regime} by it (flat surface up to {settings.froude_rolling_max:g})"
    if measured:
        rolling_reason += f"; measured flow regime {measured}"
    if not rolling:
        rolling_reason += "; the model describes a steady rolling flow with a flat surface"
    ratios = {"H_over_R": shapes.get("H_over_R"), "R_over_lambda": shapes.get("R_over_lambda")}
    if ratios["H_over_R"] is None:
        separated, separation_reason = False, "no fitted R"
    else:
        separated = ratios["H_over_R"] >= settings.H_over_R_min
        separation_reason = f"H/R = {ratios['H_over_R']:.3g} (need >= {settings.H_over_R_min:g}, H >> R as Eq. 17 assumes)"
    if ratios["R_over_lambda"] is None:
        in_domain, domain_reason = False, "no fitted R and lambda"
    else:
        in_domain = ratios["R_over_lambda"] >= settings.R_over_lambda_min
        domain_reason = (f"R/lambda = {ratios['R_over_lambda']:.3g} (need >= {settings.R_over_lambda_min:g}:"
                         f" lambda << R, where the dropped e^(-R/lambda) terms are"
                         f" {100 * math.exp(-settings.R_over_lambda_min):.0f}% or less)")
    steady = case.get("steady")
    drum_term = None
    if fit.get("gamma0") and fit.get("R"):
        drum_term = case["omega"] * fit["R"] / (2.0 * case["H"] * fit["gamma0"])
    return {
        "fitted": _precondition(status == "fitted", f"fit {status}" + (f": {record.get('reason')}" if record.get("reason") else "")),
        "steady": _precondition(steady is not False,
                                "no steady window was found: " + str(case.get("steady_reason")) if steady is False
                                else ("steady window found" if steady else "steadiness not recorded in the sidecar")),
        "rolling": _precondition(rolling, rolling_reason, froude=froude, regime=measured or regime),
        "scale_separation": _precondition(separated, separation_reason, **ratios),
        "in_domain": _precondition(in_domain, domain_reason, **ratios),
        "drum_term": _precondition(True, "Eq. 16's drum term changes the layer's velocity by Omega R / (2 H gamma0) ="
                                         f" {drum_term:.2g} of gamma0 R: left out" if drum_term is not None
                                   else "no fit", ratio=drum_term),
    }


def prepare_case(row: Mapping, *, wall_margin: float, settings: Settings) -> dict:
    """One case fitted in both forms, measured, and checked against the preconditions of the claims.

    Raises
    ------
    ProfileFormatError
        If its profile cannot be read.
    """
    table = read_profile_table(row["profiles"], PROFILE_FIELDS)
    side = table.sidecar
    kwargs = {"omega": row["omega"], "H": row["H"], "wall_margin": wall_margin, "noise_floor": row.get("noise_floor")}
    asymptotic = fit_profile_file(row["profiles"], form="asymptotic", **kwargs)
    full = fit_profile_file(row["profiles"], form="full", **kwargs)
    comparison = compare_forms(asymptotic, full)
    prefers_full = comparison is not None and comparison["delta_aic_scaled"] < -settings.surface_shear_delta_aic
    record = full if prefers_full else asymptotic
    case = {key: row.get(key) for key in CASE_COLUMNS}
    theta = row.get("theta_deg") if row.get("theta_deg") is not None else table.sidecar_number("theta_deg")
    theta_err = (row.get("theta_err_deg") if row.get("theta_err_deg") is not None
                 else table.sidecar_number("theta_err_deg"))
    case.update(theta_deg=theta, theta_err_deg=theta_err, steady=side.get("steady"),
                steady_reason=side.get("steady_reason"), family=row.get("family") or "all",
                series=row.get("series") or row.get("family") or "all")
    case["form_used"] = "full" if prefers_full else "asymptotic"
    case["form_reason"] = ("the full form fits better by the summed Delta AIC" if prefers_full else
                           "Eq. 11, the simpler form, is not rejected against the full form")
    shapes = measure_case(record, table)
    shapes["surface_shear"] = comparison
    case.update(record=record, full_record=full, shapes=shapes)
    if row.get("variants"):
        _add_analysis_spread(case, row["variants"], form=case["form_used"], kwargs=kwargs)
    shapes["rivals"] = _rivals(row, wall_margin)
    case["preconditions"] = _preconditions(case, record, shapes, settings)
    return case


SPREAD_MEASURES = ("layer_curvature", "creep_curvature", "creep_stretch", "creep_length_ratio", "creep_over_layer_lambda",
                   "layer_slope", "layer_lambda", "temperature_log_span")
"""The shape measurements whose spread over a case's analysis variants joins their systematic error."""


def _half_spread(values) -> float:
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    return 0.5 * (max(finite) - min(finite)) if len(finite) > 1 else 0.0


def _widen(item: dict, spread: float) -> None:
    """Add `spread` to the systematic error of an estimate dict, in quadrature, and redo its interval."""
    item["analysis_sys_err"] = spread
    item["sys_err"] = math.hypot(item["sys_err"], spread)
    half = 1.959963984540054 * math.hypot(item["stat_err"], item["sys_err"])
    item["ci95"] = [item["value"] - half, item["value"] + half]


def _add_analysis_spread(case: dict, variants: Sequence[str], *, form: str, kwargs: dict) -> None:
    """The same case measured on its analysis variants: half their spread joins each systematic error.

    Widens the shape measurements, the flow angle's error and the fitted R's
    variance (for Eq. 17), and records what each variant gave.
    """
    seen = []
    for path in variants:
        table = read_profile_table(path, PROFILE_FIELDS)
        record = fit_profile_file(path, form=form, **kwargs)
        seen.append({"profiles": str(path), "status": record["status"], "record": record,
                     "shapes": measure_case(record, table), "theta_deg": table.sidecar_number("theta_deg")})
    shapes = case["shapes"]
    for key in SPREAD_MEASURES:
        if shapes.get(key) is not None:
            _widen(shapes[key], _half_spread([shapes[key]["value"]] + [(v["shapes"].get(key) or {}).get("value")
                                                                        for v in seen]))
    nu = shapes.get("nu")
    if nu is not None:
        for key in ("transition_over_lambda", "layer_over_bed", "bed_minus_nu_c"):
            if nu.get(key) is None:
                continue
            others = [((v["shapes"].get("nu") or {}).get(key) or {}).get("value") for v in seen]
            _widen(nu[key], _half_spread([nu[key]["value"], *others]))
    if case.get("theta_deg") is not None and case.get("theta_err_deg") is not None:
        spread = _half_spread([case["theta_deg"]] + [v["theta_deg"] for v in seen])
        case["theta_stat_err_deg"], case["theta_analysis_err_deg"] = case["theta_err_deg"], spread
        case["theta_err_deg"] = math.hypot(case["theta_err_deg"], spread)
    fit = case["record"].get("fit") or {}
    if fit.get("R") is not None and fit.get("covariance") is not None:
        spread = _half_spread([fit["R"]] + [((v["record"].get("fit") or {}).get("R")) for v in seen])
        fit = {**fit, "R_err": math.hypot(fit["R_err"], spread), "R_analysis_err": spread}
        i = fit["covariance_order"].index("R")
        fit["covariance"] = [list(row) for row in fit["covariance"]]
        fit["covariance"][i][i] += spread**2
        case["record"] = {**case["record"], "fit": fit}
    case["variants"] = [{"profiles": v["profiles"], "status": v["status"], "theta_deg": v["theta_deg"],
                         **{key: (v["shapes"].get(key) or {}).get("value") for key in SPREAD_MEASURES},
                         "R": ((v["record"].get("fit") or {}).get("R"))} for v in seen]


def _rivals(row: Mapping, wall_margin: float) -> dict | None:
    """Local mu(I) and non-local fluidity against Bonamy-Mills on the case's measured stress, or None without one.

    Only a profile that carries the contact stress (postproc.stress, with the
    scene's ``output.contacts``) can be compared; a fit that fails says why.
    """
    with open(row["profiles"], encoding="utf-8") as handle:
        header = {name.strip() for name in handle.readline().split(",")}
    if not set(STRESS_INPUT_COLUMNS) <= header:
        return None
    try:
        result = compare_profile_file(row["profiles"], wall_margin=wall_margin, noise_floor=row.get("noise_floor"))
    except ModelError as exc:
        return {"reason": str(exc)}
    return {score.model: {"n_params": score.n_params, "chi2": score.chi2, "chi2_red": score.chi2_red,
                          "p_value": score.p_value, "aic": score.aic, "bic": score.bic,
                          "creep_residual": score.creep_residual, "creep_rows": score.creep_rows}
            for score in result["scores"]}


def _case_row(case: dict) -> dict:
    """The campaign.json row of a case: what it is, its fit and why it enters or not."""
    fit = case["record"].get("fit") or {}
    linear = ((fit.get("regimes") or {}).get("linear") or {})
    exponential = ((fit.get("regimes") or {}).get("exponential") or {})
    return {
        "case": case["case"], "omega": case["omega"], "H": case["H"], "restitution": case["restitution"],
        "series": case["series"], "family": case["family"], "theta_deg": case["theta_deg"],
        "theta_err_deg": case["theta_err_deg"], "steady": case["steady"], "steady_reason": case["steady_reason"],
        "status": case["record"]["status"], "reason": case["record"].get("reason"), "form_used": case["form_used"],
        "gamma0": fit.get("gamma0"), "gamma0_err": fit.get("gamma0_err"), "lam": fit.get("lam"),
        "lam_err": fit.get("lam_err"), "R": fit.get("R"), "R_err": fit.get("R_err"),
        "R_over_lambda": case["shapes"].get("R_over_lambda"), "chi2_red": fit.get("chi2_red"),
        "slope": linear.get("slope"), "slope_err": linear.get("slope_err"),
        "decay_length": exponential.get("decay_length"), "decay_length_err": exponential.get("decay_length_err"),
        "creep_decades": exponential.get("decades"),
        "preconditions": case["preconditions"], "shapes": case["shapes"], "profiles": case["profiles"],
        "variants": case.get("variants"), "theta_analysis_err_deg": case.get("theta_analysis_err_deg"),
    }


def judge_campaign(rows: Sequence[Mapping], *, wall_margin: float = DEFAULT_WALL_MARGIN,
                   settings: Settings | None = None, form: str = "asymptotic") -> dict:
    """Every case prepared, the fits across them, and every claim judged.

    Returns
    -------
    dict
        JSON-ready campaign: ``cases`` (with preconditions and shapes),
        ``shared`` (the joint fit of gamma0 and lambda over the cases that
        meet their preconditions), ``flow_angle`` and ``thickness_scaling``
        (for the report's figures), ``verdicts`` and ``settings``.
    """
    settings = settings or Settings()
    if not rows:
        raise CampaignError("the campaign has no cases")
    cases = [prepare_case(row, wall_margin=wall_margin, settings=settings) for row in rows]
    good = [c for c in cases if all(c["preconditions"][k]["ok"] for k in ("fitted", "steady", "rolling"))]
    records = [{**c["record"], "case": c["case"], "restitution": c["restitution"], "series": c["series"],
                "theta_deg": c["theta_deg"], "theta_err_deg": c["theta_err_deg"]} for c in good]
    across = fit_across_cases(records, form=form) if records else {
        "cases": [], "shared": {"status": "failed", "reason": "no case meets the preconditions"},
        "flow_angle": {"status": "failed", "reason": "no case meets the preconditions", "by_series": {}},
        "thickness_scaling": {"status": "failed", "reason": "no case meets the preconditions"}}
    shared_R = {row["case"]: row for row in across["cases"]}
    case_rows = []
    for case in cases:
        row = _case_row(case)
        joint = shared_R.get(case["case"], {})
        row.update(R_shared=joint.get("R_shared"), R_shared_err=joint.get("R_shared_err"),
                   R_eq17_shared=joint.get("R_eq17_shared"))
        case_rows.append(row)
    return {
        "cases": case_rows,
        "shared": across["shared"],
        "flow_angle": across["flow_angle"],
        "thickness_scaling": across["thickness_scaling"],
        "verdicts": judge_claims(cases, settings),
        "claims": list(CLAIMS),
        "settings": {f: getattr(settings, f) for f in settings.__dataclass_fields__},
        "wall_margin": wall_margin,
        "form": form,
    }


def _csv_value(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def judge_campaign_file(case_table: str | Path, outdir: str | Path, *, wall_margin: float = DEFAULT_WALL_MARGIN,
                        settings: Settings | None = None) -> dict:
    """Judge the campaign of a case table and write ``verdicts.csv`` and ``campaign.json`` into `outdir`.

    Everything is read and computed before anything is written; each file is
    written atomically.
    """
    result = json_safe(judge_campaign(read_case_table(case_table), wall_margin=wall_margin, settings=settings))
    outdir = Path(outdir)
    with atomic_open(outdir / "verdicts.csv") as handle:
        writer = csv.DictWriter(handle, fieldnames=VERDICT_COLUMNS, lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        for row in result["verdicts"]:
            writer.writerow({k: _csv_value(row[k]) for k in VERDICT_COLUMNS})
    write_json(outdir / "campaign.json", result)
    return result
