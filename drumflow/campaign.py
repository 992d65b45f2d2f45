r"""A campaign: the table of drum cases, and the fits that span its cases.

This module owns what lies between one case and the whole campaign:

- :func:`expand_campaign` turns the ``campaign`` block of a workflow config
  (scenes, fixed scene fields and sweeps over any scene field) into a list of
  named, validated :class:`Case` objects;
- :func:`fit_case` fits the Bonamy-Mills velocity profile (Eq. 11) to one
  coarse-grained profile, on the rows inside the bed;
- :func:`fit_campaign_cases` fits gamma0 and lambda shared by every case,
  theta against Omega (Eq. 14) in each series of cases that differ in Omega
  alone, and compares the fitted flowing-layer thickness R with Eq. 17,
  R = H (4 Omega / 3 gamma0)^(1/2);
- :func:`cost_table` sums the CPU time of every rule from Snakemake's
  benchmark files.

Nothing here imports Snakemake: the workflow's glue scripts call these
functions, and so can a notebook. Units are those of the packages: lengths
in grain diameters d, rates in sqrt(g/d), velocities in sqrt(g d); angles are
in degrees where the name ends in ``_deg`` and in radians otherwise.
"""

import copy
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dem_cases.errors import SceneError
from dem_cases.spec import SCENES_DIR, Scene, load_scene, parse_scene
from drumflow_base.errors import DrumflowError
from model import ModelError, fit_campaign, fit_flow_angle, fit_profile, flowing_layer_thickness, resolved_depths
from model.fitting import MIN_POINTS as MIN_FIT_ROWS
from model.regimes import SIGNIFICANCE

__all__ = [
    "Case",
    "CampaignError",
    "apply_overrides",
    "case_scene",
    "cost_table",
    "expand_campaign",
    "fit_campaign_cases",
    "fit_case",
    "load_case_fits",
]


class CampaignError(DrumflowError):
    """A campaign config that cannot be turned into cases, or inputs that cannot be fitted together."""


@dataclass(frozen=True)
class Case:
    """One drum case of a campaign.

    Attributes
    ----------
    name : str
        The case's name: the wildcard ``{case}`` of the workflow.
    scene_path : Path
        The scene file the case starts from.
    overrides : dict
        Scene fields set for this case, as dotted names (``"drum.omega"``).
    scene : Scene
        The validated scene with the overrides applied.
    series : str
        The case's rotation-rate series: cases whose scenes differ in Omega
        alone (or in the seed) share it, and Eq. 14 is fitted per series,
        since Phi_M and p belong to one drum and one material. Named after
        its first case, without the Omega part.
    """

    name: str
    scene_path: Path
    overrides: dict
    scene: Scene
    series: str

    @property
    def omega(self) -> float:
        """The drum's rotation rate, in sqrt(g/d)."""
        return self.scene.drum.omega

    @property
    def radius(self) -> float:
        """The drum radius H, in grain diameters."""
        return self.scene.drum.radius


def scene_file(scene: str, base_dir: str | Path = ".") -> Path:
    """The path of a scene: a built-in name (``default``, ``smoke``) or a YAML path relative to `base_dir`.

    Raises
    ------
    CampaignError
        If neither a built-in scene nor a file of that name exists.
    """
    builtin = SCENES_DIR / f"{scene}.yaml"
    if "/" not in scene and not scene.endswith((".yaml", ".yml")) and builtin.is_file():
        return builtin
    path = Path(base_dir) / scene
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))
        msg = f"scene {scene!r}: no such file ({path}) and no built-in scene of that name (known: {known})"
        raise CampaignError(msg)
    return path


def apply_overrides(data: Mapping, overrides: Mapping[str, Any], source: str = "set") -> dict:
    """A copy of the scene data `data` with the dotted fields of `overrides` set.

    Parameters
    ----------
    data : mapping
        A scene as plain data (groups of fields).
    overrides : mapping of str to value
        ``{"drum.omega": 0.02, "phases.average": {"seconds": 2.0}}``.
    source : str
        What to call the overrides in error messages.

    Raises
    ------
    CampaignError
        If a dotted name passes through a field that is not a group.

    Examples
    --------
    >>> apply_overrides({"drum": {"omega": 0.01}}, {"drum.omega": 0.02})
    {'drum': {'omega': 0.02}}
    """
    out = copy.deepcopy(dict(data))
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = out
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                msg = f"{source}: {dotted!r} passes through {where!r}, which is a value, not a group of fields"
                raise CampaignError(msg)
            node = child
        node[parts[-1]] = copy.deepcopy(value)
    return out


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, Mapping):
        return "-".join(f"{k}{_format_value(v)}" for k, v in value.items())
    return str(value)


def _case_name(prefix: str, point: Mapping[str, Any]) -> str:
    parts = [prefix] + [f"{key.split('.')[-1]}{_format_value(value)}" for key, value in point.items()]
    return "_".join(parts).replace("/", "-").replace(" ", "")


def _series_key(scene: Scene) -> str:
    """What a case's scene is apart from its rotation rate and seed, as canonical JSON."""
    data = scene.to_dict()
    data.pop("seed", None)
    data.get("drum", {}).pop("omega", None)
    return json.dumps(data, sort_keys=True, default=str)


def expand_campaign(campaign: Mapping, base_dir: str | Path = ".") -> list[Case]:
    """The cases of a campaign config: each group's scene, its fixed fields, and every point of its sweep.

    Parameters
    ----------
    campaign : mapping
        The ``campaign`` block of ``config/config.yaml``: ``name``, optional
        ``set`` (dotted scene fields fixed for every group) and ``groups``,
        each group with ``scene``, optional ``label``, ``set`` (dotted scene
        fields fixed for the group, over the campaign's) and ``sweep`` (dotted
        scene fields mapped to lists of values; every combination is a case).
    base_dir : path-like
        Folder that relative scene paths start from.

    Returns
    -------
    list of Case
        In config order, the sweep's last field varying fastest. A case is
        named ``<campaign>_<label>_<field><value>...`` from the last part of
        each swept field, e.g. ``demo_default_omega0.02``.

    Raises
    ------
    CampaignError
        On an unknown scene, two cases with the same name, or a dotted name
        through a value.
    SceneError
        If a case's scene does not validate; the message names the case and
        the field.
    """
    prefix = campaign["name"]
    cases = []
    series: dict[str, str] = {}
    for index, group in enumerate(campaign["groups"]):
        path = scene_file(group["scene"], base_dir)
        base = load_scene(path).to_dict()
        label = group.get("label", path.stem)
        fixed = {**campaign.get("set", {}), **group.get("set", {})}
        sweep = dict(group.get("sweep", {}))
        keys = list(sweep)
        for values in itertools.product(*(sweep[k] for k in keys)) if keys else [()]:
            point = dict(zip(keys, values, strict=True))
            name = _case_name(f"{prefix}_{label}", point)
            overrides = {**fixed, **point}
            source = f"campaign.groups[{index}] (case {name})"
            data = apply_overrides(base, overrides, source=source)
            try:
                scene = parse_scene(data, source=source)
            except SceneError as exc:
                raise SceneError(f"{exc} [scene {path}]") from None
            without_omega = {k: v for k, v in point.items() if k != "drum.omega"}
            label_of_series = series.setdefault(_series_key(scene), _case_name(f"{prefix}_{label}", without_omega))
            cases.append(Case(name=name, scene_path=path, overrides=overrides, scene=scene, series=label_of_series))
    names = [c.name for c in cases]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        msg = f"campaign {prefix!r}: two cases would be named {repeated[0]!r}; give the groups distinct 'label's"
        raise CampaignError(msg)
    return cases


def case_scene(scene_path: str | Path, overrides: Mapping[str, Any], name: str = "<case>") -> Scene:
    """The scene of one case: the scene file with the case's dotted fields set, validated.

    Raises
    ------
    SceneError
        Naming the case and the offending field.
    """
    data = apply_overrides(load_scene(scene_path).to_dict(), overrides, source=name)
    return parse_scene(data, source=f"case {name}")


# --- one case ------------------------------------------------------------------------------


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


# --- the campaign ---------------------------------------------------------------------------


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
    result["verdicts"] = judge_claims(result)
    return result


# --- verdicts -----------------------------------------------------------------------------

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
        The output of :func:`fit_campaign_cases` (without ``verdicts``).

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


# --- cost ---------------------------------------------------------------------------------


def cost_table(benchmarks: Mapping[str, Mapping[str, str | Path]]) -> pd.DataFrame:
    """CPU and wall seconds of each job, from Snakemake's benchmark files.

    Parameters
    ----------
    benchmarks : mapping
        ``{rule: {case: path to its benchmark TSV}}``.

    Returns
    -------
    DataFrame
        One row per (rule, case): ``wall_s``, ``cpu_s`` (the CPU time of the
        job and its child processes, LIGGGHTS' MPI ranks included) and
        ``max_rss_mb``; the mean is taken over repeated measurements.
    """
    rows = []
    for rule, paths in benchmarks.items():
        for case, path in paths.items():
            table = pd.read_csv(path, sep="\t")
            rows.append({
                "rule": rule, "case": case,
                "wall_s": float(table["s"].mean()),
                "cpu_s": float(table["cpu_time"].mean()),
                "max_rss_mb": float(pd.to_numeric(table["max_rss"], errors="coerce").mean()),
            })
    return pd.DataFrame(rows, columns=["rule", "case", "wall_s", "cpu_s", "max_rss_mb"])

