r"""The report's figures and table of the model against its rivals.

From the rankings of :mod:`drumflow.campaign.rivals`: per case the velocity
relative to the bed on a log scale with the three fitted models
(:func:`plot_rival_profiles`), mu against I for every case and depth with
each case's fitted local mu(I) (:func:`plot_mu_of_I`), the end walls' share
of the downhill load against depth (:func:`plot_wall_share`), and the
comparison table as an HTML page (:func:`comparison_table`).
``benchmarks/rivals.py`` and the workflow's ``rank_rivals`` rule draw them.

Every function takes the rankings and writes one file atomically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from drumflow.campaign.rivals import CaseRanking, detail_rows
from drumflow.report._figures import new_figure, save_figure
from drumflow.report.html import format_number, html_table, write_page
from drumflow_base.profile_table import read_profile_table
from model.rivals import (
    MODELS,
    local_rheology_velocity,
    mu_of_inertial_number,
    nonlocal_fluidity_velocity,
)

__all__ = ["COLOURS", "LABELS", "comparison_table", "plot_mu_of_I", "plot_rival_profiles", "plot_wall_share"]

LABELS = {"bonamy_mills": "Bonamy-Mills (Eq. 11)", "local_mu_I": "local mu(I)",
          "nonlocal_fluidity": "non-local fluidity"}
"""How each model is named in the figures and the table."""
COLOURS = {"bonamy_mills": "tab:blue", "local_mu_I": "tab:red", "nonlocal_fluidity": "tab:green"}
"""Each model's colour."""
PANELS_PER_ROW = 4
"""Cases per row of the overlay figure."""
V_FLOOR = 1e-7
"""The smallest velocity drawn (sqrt(g d)): a model that stops is drawn at it on the log axis."""


def _title(r: CaseRanking) -> str:
    return r.case if r.theta_deg is None else f"{r.case} (theta {r.theta_deg:.1f} deg)"


def _rival_velocity(r: dict, model: str) -> tuple[np.ndarray, np.ndarray]:
    """A rival's fitted velocity on every row below the surface, as its fit solved it."""
    domain = r["z"] <= 0.0
    p = r["fits"][model].parameters
    solve = local_rheology_velocity if model == "local_mu_I" else nonlocal_fluidity_velocity
    return r["z"][domain], solve(r["z"][domain], r["mu"][domain], r["pressure"][domain], **p)


def _draw_uncompared(ax, ranking: CaseRanking) -> None:
    """A case without a comparison: its measured profile (rows with v > 0) and why."""
    table = read_profile_table(ranking.profiles, ("velocity_rel", "velocity_rel_err"))
    z, v, err = table["z"], table["velocity_rel"], table["velocity_rel_err"]
    ok = (v > 0) & (z <= 0)
    if np.any(ok):
        ax.errorbar(v[ok], z[ok], xerr=err[ok], fmt="o", ms=3, color="0.5", label="DEM, v relative to the bed")
        ax.set_xscale("log")
        ax.legend(fontsize=7, loc="upper left")
    ax.text(0.98, 0.02, f"not compared:\n{ranking.reason}", transform=ax.transAxes, ha="right", va="bottom",
            fontsize=7, wrap=True)


def plot_rival_profiles(rankings: Sequence[CaseRanking], output) -> None:
    """Per case, v relative to the bed against z on a log scale, with Bonamy-Mills, local mu(I) and non-local fluidity.

    The dashed line is the layer base -R of the Bonamy-Mills fit, which splits
    creep from layer; each panel lists the models' AIC and creep residual. A
    case that could not be compared shows why.
    """
    n = len(rankings)
    ncols = min(max(n, 1), PANELS_PER_ROW)
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = new_figure(nrows, ncols, figsize=(4.2 * ncols, 4.6 * nrows), squeeze=False)
    flat = list(axes.ravel())
    for ax, ranking in zip(flat, rankings, strict=False):
        ax.set_title(_title(ranking), fontsize=9)
        ax.set_xlabel("v (sqrt(g d))")
        ax.set_ylabel("z (d)")
        r = ranking.comparison
        if r is None:
            _draw_uncompared(ax, ranking)
            continue
        z, v, err = r["z_fit"], r["v_fit"], r["v_err_fit"]
        ax.errorbar(v, z, xerr=err, fmt="o", ms=3, color="k", label="DEM, v relative to the bed")
        fine = np.linspace(z.min(), 0.0, 300)
        ax.plot(r["fits"]["bonamy_mills"].velocity(fine), fine, color=COLOURS["bonamy_mills"],
                label=LABELS["bonamy_mills"])
        for model in ("local_mu_I", "nonlocal_fluidity"):
            zm, vm = _rival_velocity(r, model)
            ax.plot(np.clip(vm, V_FLOOR, None), zm, color=COLOURS[model], label=LABELS[model])
        ax.axhline(r["layer_base"], color="0.6", lw=0.8, ls="--")
        ax.set_ylim(float(z.min()) - 1.0, 0.5)
        ax.set_xscale("log")
        positive = v[v > 0]
        if positive.size:
            ax.set_xlim(max(1e-5, 0.3 * float(np.min(positive))), 2.0 * float(v.max()))
        scores = {s.model: s for s in r["scores"]}
        ax.text(0.98, 0.02, "\n".join(f"{LABELS[m]}: AIC {scores[m].aic:.0f}, creep "
                                      f"{format_number(scores[m].creep_residual, 2)}" for m in MODELS),
                transform=ax.transAxes, fontsize=7, va="bottom", ha="right")
        ax.legend(fontsize=7, loc="upper left")
    for ax in flat[n:]:
        ax.set_axis_off()
    save_figure(fig, output)


def plot_mu_of_I(rankings: Sequence[CaseRanking], output) -> None:
    """mu = tau / P against I for every case and depth whose stress is resolved, with each case's fitted local mu(I)."""
    fig, ax = new_figure(figsize=(6.5, 4.8))
    for k, ranking in enumerate(rankings):
        table = read_profile_table(ranking.profiles, ("mu", "mu_err", "inertial_number", "inertial_number_err",
                                                      "stress_resolved"))
        ok = (table["stress_resolved"] > 0.5) & (table["inertial_number"] > 0) & (table["z"] <= 0)
        colour = f"C{k % 10}"
        ax.errorbar(table["inertial_number"][ok], table["mu"][ok], xerr=table["inertial_number_err"][ok],
                    yerr=table["mu_err"][ok], fmt="o", ms=3, color=colour, alpha=0.8, label=ranking.case)
        if ranking.comparison is not None:
            p = ranking.comparison["fits"]["local_mu_I"].parameters
            grid = np.geomspace(1e-6, 3.0, 200)
            ax.plot(grid, mu_of_inertial_number(grid, **p), color=colour, lw=1.0, ls="--")
    ax.set_xscale("log")
    ax.set(xlabel="I = gamma_dot d / sqrt(P / rho_p)", ylabel="mu = tau / P",
           title="mu against I, every case and depth (dashed: fitted local mu(I))")
    ax.legend(fontsize=7, ncol=1 + len(rankings) // 8)
    save_figure(fig, output)


def plot_wall_share(rankings: Sequence[CaseRanking], output) -> None:
    """The end walls' share of the downhill weight above each depth, 0.5 d below the surface to 2.5 d above the wall."""
    fig, ax = new_figure(figsize=(5.5, 4.8))
    for k, ranking in enumerate(rankings):
        table = read_profile_table(ranking.profiles, ("wall_share", "wall_share_err", "weight_downhill"))
        ok = (table["z"] < -0.5) & (table["weight_downhill"] > 0) & (table["z"] > table["z"].min() + 2.5)
        ax.errorbar(table["wall_share"][ok], table["z"][ok], xerr=table["wall_share_err"][ok], fmt="o-", ms=3,
                    color=f"C{k % 10}", label=_title(ranking))
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set(xlabel="end walls' share of the downhill weight above z", ylabel="z (d)")
    ax.legend(fontsize=7)
    save_figure(fig, output)


def comparison_table(rankings: Sequence[CaseRanking], output) -> None:
    """The comparison as an HTML page: per case and model k, chi2/dof, AIC, BIC, the creep and layer residuals.

    The best AIC and BIC of each case are in bold; a case that could not be
    compared gives its reason.
    """
    rows = []
    best = {}
    for row in detail_rows(rankings):
        if row.get("aic") is not None:
            for key in ("aic", "bic"):
                best[(row["case"], key)] = min(best.get((row["case"], key), math.inf), row[key])
    for row in detail_rows(rankings):
        def score(key, row=row):
            text = format_number(row.get(key), 4)
            return f"<b>{text}</b>" if row.get(key) is not None and row[key] == best.get((row["case"], key)) else text

        rows.append([row["case"], LABELS[row["model"]], format_number(row["n_params"]),
                     format_number(row.get("n_points")), format_number(row.get("chi2_red"), 3), score("aic"),
                     score("bic"), format_number(row.get("creep_residual"), 3),
                     format_number(row.get("layer_residual"), 3), format_number(row.get("reason") or "")])
    body = html_table(rows, ["case", "model", "k", "n", "chi2/dof", "AIC", "BIC", "creep residual", "layer residual",
                             "note"], caption="Bonamy-Mills against local mu(I) and non-local fluidity")
    body += ("<p>Each model fitted by weighted least squares to the velocity relative to the bed on the same rows;"
             " the rivals solved under the case's measured stress. AIC = chi2 + 2k, BIC = chi2 + k ln n; the creep"
             " and layer residuals are the RMS of (model - v) / v_err below and above -R of the Bonamy-Mills fit"
             " (docs/stress.md).</p>")
    write_page(output, "Rivals", body)
