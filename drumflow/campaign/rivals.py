"""The model ranked against its rivals over a campaign, and the end walls' share: the tables.

This module owns the campaign-wide comparison of Bonamy-Mills (Eq. 11) with
local mu(I) rheology and non-local granular fluidity (:mod:`model.rivals`),
case by case on profiles that carry the contact stress
(``postproc.stress.write_stress_profile``), and the narrow-channel
decomposition of each case's flow angle (Taberlet et al., PRL 91, 264301,
2003). ``benchmarks/rivals.py`` and the workflow's ``rank_rivals`` rule both
call :func:`rank_campaign_file`; the figures of the ranking are
:mod:`drumflow.report.rival_figures`.

The input is a case table in the ``judge`` format
(:func:`drumflow.campaign.judge.read_case_table`: ``case``, ``profiles``,
``omega``, ``H``, and an optional ``noise_floor`` that overrides the
sidecar's), so that stress profiles from another DEM code are ranked the
same way. Written into the output folder, each file atomically:

``comparison.csv``
    One row per case and model (:data:`model.rivals.MODELS` order), with
    exactly the columns :data:`COMPARISON_COLUMNS`.
``comparison_detail.csv``
    The same with chi^2, its p-value, the number of rows, the layer residual,
    the rows in creep and layer, the layer base, the fitted parameters and,
    for a case that could not be compared, the reason (:data:`DETAIL_COLUMNS`).
``taberlet.csv``
    Per case and depth (:data:`TABERLET_COLUMNS`): theta, the friction the
    grains carry, the end walls' share of the downhill load, the effective
    wall friction and what the narrow-channel relation says with it.

A case whose comparison fails (too few rows, a degenerate Bonamy-Mills fit)
keeps its three rows, with the numbers empty and the reason in the detail.

Units are those of :mod:`model`: depths in grain diameters, stresses in
rho_p g d.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drumflow.campaign.errors import CampaignError
from drumflow.campaign.judge import read_case_table
from drumflow_base.io import atomic_open
from drumflow_base.profile_table import read_profile_table
from model.errors import ModelError
from model.profile_fit import DEFAULT_WALL_MARGIN
from model.rivals import MODELS, compare_profile_file

__all__ = ["COMPARISON_COLUMNS", "DETAIL_COLUMNS", "MODEL_PARAMETERS", "TABERLET_COLUMNS", "CaseRanking",
           "comparison_rows", "detail_rows", "rank_campaign", "rank_campaign_file", "rank_case", "taberlet_rows",
           "write_rankings"]

COMPARISON_COLUMNS = ("case", "model", "n_params", "chi2_red", "aic", "bic", "creep_residual")
"""The columns of ``comparison.csv``."""
DETAIL_COLUMNS = ("case", "model", "n_params", "n_points", "chi2", "chi2_red", "p_value", "aic", "bic",
                  "creep_residual", "layer_residual", "creep_rows", "layer_rows", "layer_base", "parameters", "reason")
"""The columns of ``comparison_detail.csv``."""
TABERLET_COLUMNS = ("case", "depth", "layer_base", "theta_deg", "tan_theta", "mu_grains", "phi_grains_deg",
                    "wall_share", "wall_share_err", "wall_term_measured", "mu_wall_effective",
                    "wall_term_taberlet_effective", "wall_term_taberlet_coulomb", "tan_theta_rebuilt")
"""The columns of ``taberlet.csv``."""
MODEL_PARAMETERS = {"bonamy_mills": 3, "local_mu_I": 3, "nonlocal_fluidity": 4}
"""Each model's number of fitted parameters (gamma0, lambda, R; mu_s, mu_2, I_0; and A)."""
TABERLET_DEPTHS = (2.0, 4.0, 6.0, 8.0)
"""Depths (d) of the narrow-channel rows besides the layer base."""
TABERLET_STRESS_COLUMNS = ("shear_stress", "normal_stress", "wall_share", "wall_share_err", "wall_shear_traction",
                           "wall_pressure", "weight_downhill", "wall_load_downhill", "mu", "stress_resolved")


@dataclass
class CaseRanking:
    """One case's comparison of the three models.

    Attributes
    ----------
    case : str
    profiles : Path
        Its profile CSV with stress columns.
    theta_deg : float or None
        The flow angle of its sidecar.
    comparison : dict or None
        :func:`model.rivals.compare_profile_file`'s result; None when the
        comparison failed.
    reason : str or None
        Why it failed.
    taberlet : list of dict
        Its rows of ``taberlet.csv``.
    """

    case: str
    profiles: Path
    theta_deg: float | None
    comparison: dict | None
    reason: str | None = None
    taberlet: list = field(default_factory=list)


def _ratio(num: float, den: float) -> float | None:
    return float(num / den) if den > 0 else None


def taberlet_rows(case: str, csv_path: str | Path, R: float, wall_friction: float | None) -> list[dict]:
    """The narrow-channel decomposition of tan(theta) at the layer base (-R, to the nearest half d) and below.

    At each depth h (a row within 0.3 d of it): the friction the grains carry,
    tau / s_zz; the end walls' share of the downhill weight above and the
    term tan(theta) x share it adds to tan(theta); the effective wall
    friction over the rows above (the walls' shear traction over their normal
    stress, summed); and Taberlet's wall term mu_w h / W with it and with the
    Coulomb coefficient `wall_friction` (None: not given). Without wall
    contacts (no normal stress on the walls) the effective friction is None.

    Raises
    ------
    ProfileFormatError
        If the CSV lacks a stress column or its sidecar.
    """
    table = read_profile_table(csv_path, TABERLET_STRESS_COLUMNS, require_sidecar=True)
    theta = math.radians(table.sidecar["theta_deg"])
    gap = table.sidecar["drum_thickness"]
    z = table["z"]
    out = []
    for depth in sorted({round(R * 2) / 2, *TABERLET_DEPTHS}):
        k = int(np.argmin(np.abs(z + depth)))
        if abs(z[k] + depth) > 0.3:
            continue
        above = (z >= z[k]) & (z <= 0.0) & (table["stress_resolved"] > 0.5) & (table["wall_pressure"] > 0)
        mu_wall = _ratio(float(np.sum(-table["wall_shear_traction"][above])), float(np.sum(table["wall_pressure"][above])))
        mu_grains = _ratio(float(table["shear_stress"][k]), float(table["normal_stress"][k]))
        share = float(table["wall_share"][k])
        h = float(-z[k])
        out.append({
            "case": case, "depth": h, "layer_base": abs(h - R) < 0.3,
            "theta_deg": math.degrees(theta), "tan_theta": math.tan(theta),
            "mu_grains": mu_grains, "phi_grains_deg": None if mu_grains is None else math.degrees(math.atan(mu_grains)),
            "wall_share": share, "wall_share_err": float(table["wall_share_err"][k]),
            "wall_term_measured": math.tan(theta) * share,
            "mu_wall_effective": mu_wall,
            "wall_term_taberlet_effective": None if mu_wall is None else mu_wall * h / gap,
            "wall_term_taberlet_coulomb": None if wall_friction is None else wall_friction * h / gap,
            # tan(theta) = mu_grains + tan(theta) share if s_zz = cos(theta) N and the balance closes.
            "tan_theta_rebuilt": None if mu_grains is None else mu_grains + math.tan(theta) * share,
        })
    return out


def rank_case(case: str, profiles: str | Path, *, wall_margin: float = DEFAULT_WALL_MARGIN,
              noise_floor: float | None = None, smoothing: float = 2.0) -> CaseRanking:
    """Compare the three models on one case's stress profile, and decompose its flow angle.

    Parameters
    ----------
    case : str
    profiles : path-like
        A profile CSV with the stress columns, its sidecar beside it.
    wall_margin, noise_floor, smoothing
        As :func:`model.rivals.compare_profile_file` takes them.

    Returns
    -------
    CaseRanking
        With ``comparison`` None and the reason when a fit fails.

    Raises
    ------
    ProfileFormatError
        If the CSV lacks a stress column or its sidecar.
    """
    profiles = Path(profiles)
    table = read_profile_table(profiles, TABERLET_STRESS_COLUMNS, require_sidecar=True)
    theta = table.sidecar_number("theta_deg")
    try:
        result = compare_profile_file(profiles, wall_margin=wall_margin, noise_floor=noise_floor, smoothing=smoothing)
    except ModelError as exc:
        return CaseRanking(case=case, profiles=profiles, theta_deg=theta, comparison=None, reason=str(exc))
    wall_friction = ((table.sidecar.get("stress") or {}).get("coulomb_limit") or {}).get("wall")
    rows = taberlet_rows(case, profiles, result["fits"]["bonamy_mills"].R, wall_friction)
    return CaseRanking(case=case, profiles=profiles, theta_deg=theta, comparison=result, taberlet=rows)


def rank_campaign(rows: Sequence[Mapping], *, wall_margin: float = DEFAULT_WALL_MARGIN,
                  smoothing: float = 2.0) -> list[CaseRanking]:
    """:func:`rank_case` for every row of a case table (``case``, ``profiles``, optional ``noise_floor``).

    Raises
    ------
    CampaignError
        If there are no rows.
    """
    if not rows:
        raise CampaignError("the campaign has no cases to rank")
    return [rank_case(row["case"], row["profiles"], wall_margin=wall_margin, noise_floor=row.get("noise_floor"),
                      smoothing=smoothing) for row in rows]


def detail_rows(rankings: Sequence[CaseRanking]) -> list[dict]:
    """The rows of ``comparison_detail.csv``: per case and model, its :class:`model.rivals.ModelScore` and more."""
    out = []
    for r in rankings:
        if r.comparison is None:
            out += [{"case": r.case, "model": m, "n_params": MODEL_PARAMETERS[m], "reason": r.reason} for m in MODELS]
            continue
        out += [{"case": r.case, **s.to_dict(), "layer_base": r.comparison["layer_base"], "reason": None}
                for s in r.comparison["scores"]]
    return out


def comparison_rows(rankings: Sequence[CaseRanking]) -> list[dict]:
    """The rows of ``comparison.csv``: :data:`COMPARISON_COLUMNS` per case and model."""
    return [{k: row.get(k) for k in COMPARISON_COLUMNS} for row in detail_rows(rankings)]


def _format(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return json.dumps({k: (round(v, 6) if isinstance(v, float) else v) for k, v in value.items()})
    return value


def _write_csv(path: Path, rows: Sequence[Mapping], columns: Sequence[str]) -> None:
    with atomic_open(path) as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _format(v) for k, v in row.items()})


def write_rankings(rankings: Sequence[CaseRanking], outdir: str | Path) -> dict[str, Path]:
    """Write ``comparison.csv``, ``comparison_detail.csv`` and ``taberlet.csv`` into `outdir`, each atomically.

    Returns
    -------
    dict of str to Path
        ``comparison``, ``detail`` and ``taberlet``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = {"comparison": outdir / "comparison.csv", "detail": outdir / "comparison_detail.csv",
             "taberlet": outdir / "taberlet.csv"}
    _write_csv(paths["comparison"], comparison_rows(rankings), COMPARISON_COLUMNS)
    _write_csv(paths["detail"], detail_rows(rankings), DETAIL_COLUMNS)
    _write_csv(paths["taberlet"], [row for r in rankings for row in r.taberlet], TABERLET_COLUMNS)
    return paths


def rank_campaign_file(case_table: str | Path, outdir: str | Path, *, wall_margin: float = DEFAULT_WALL_MARGIN,
                       smoothing: float = 2.0) -> list[CaseRanking]:
    """Rank the models on the cases of a ``judge``-format case table and :func:`write_rankings` into `outdir`.

    Everything is read and fitted before anything is written.

    Raises
    ------
    CampaignError
        If the table cannot be read.
    ProfileFormatError
        If a profile lacks a stress column or its sidecar.
    """
    rankings = rank_campaign(read_case_table(case_table), wall_margin=wall_margin, smoothing=smoothing)
    write_rankings(rankings, outdir)
    return rankings
