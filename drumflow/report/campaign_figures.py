r"""The report's campaign figures and tables.

For the campaign: theta against Omega (Eq. 14), R against H Omega^(1/2)
(Eq. 17), the verdicts on the model's claims, the fitted parameters beside
the paper's, and the cost of each rule.

Every function takes plain paths or data and writes one file atomically.
"""

import html
import math

import numpy as np
import pandas as pd

from drumflow.report._figures import PAPER_STYLE, new_figure, read_json, save_figure
from drumflow.report.html import format_number, format_pm, html_table, write_page
from model import flow_angle
from model.paper import PAPER

__all__ = ["cost_table_html", "parameter_table", "plot_flow_angle", "plot_thickness", "reference_table", "verdict_table"]

EXPERIMENTS = {
    "creep_orpe_khakhar": 1.1,
    "creep_komatsu": 1.0,
}
"""Creep decay lengths (d) of the mean velocity measured in drums: Orpe & Khakhar 2007 (J. Fluid Mech.),
and Komatsu et al. 2001 (PRL), who found it about 1 d whatever the flow rate."""

PAPER_OMEGA_MAX = 0.005
"""The largest rotation rate (sqrt(g/d)) of the paper's Fig. 2a, where its Eq. 14 line is drawn."""


def plot_flow_angle(campaign_json, output) -> None:
    """theta against Omega: the DEM points, this project's Eq. 14 fit and the paper's Fig. 2a line."""
    data = read_json(campaign_json)
    cases = [c for c in data["cases"] if c.get("theta_deg") is not None]
    fit = data["flow_angle"]
    main = fit.get("series")
    series = sorted({c.get("series") for c in cases}, key=lambda name: (name != main, str(name)))
    fig, ax = new_figure(figsize=(7, 5))
    for index, name in enumerate(series):
        members = [c for c in cases if c.get("series") == name]
        label = "DEM (free-surface angle at the centre)" if len(series) == 1 else f"DEM, series {name}"
        ax.errorbar([c["omega"] for c in members], np.radians([c["theta_deg"] for c in members]),
                    yerr=np.radians([c.get("theta_err_deg") or 0.0 for c in members]), fmt="osD^v"[index % 5],
                    color=f"C{(0, 2, 4, 5, 6)[index % 5]}", label=label)
    omega_max = max([c["omega"] for c in cases], default=0.0)
    w = np.linspace(0.0, 1.15 * max(omega_max, 0.004), 200)
    if fit["status"] == "fitted":
        ax.plot(w, flow_angle(w, phi_M=min(max(fit["phi_M"], 1e-6), 1.5), p=max(fit["p"], 0.0)), color="C3",
                label=rf"fit, Eq. 14{'' if len(series) == 1 else f' to {main}'}: "
                      rf"$\Phi_M$={fit['phi_M_deg']:.1f}$\pm${fit['phi_M_err_deg']:.1f}$^\circ$, "
                      rf"$p$={fit['p']:.3g}$\pm${fit['p_err']:.2g}")
    w_paper = np.linspace(0.0, PAPER_OMEGA_MAX, 50)
    ax.plot(w_paper, flow_angle(w_paper, phi_M=math.radians(PAPER["phi_M_deg"]), p=PAPER["p"]), **PAPER_STYLE,
            label=rf"paper Fig. 2a: $\Phi_M$={PAPER['phi_M_deg']}$^\circ$, $p$={PAPER['p']} (over its $\Omega$ range)")
    ax.set(xlabel=r"$\Omega$ (units of $\sqrt{g/d}$)", ylabel=r"$\theta$ (rad)", title=r"Flow angle against rotation rate (Eq. 14)")
    ax.legend(fontsize=8)
    save_figure(fig, output)


def plot_thickness(campaign_json, output) -> None:
    """R against H Omega^(1/2): fitted R of every case, Eq. 17 with the shared gamma0 and with the paper's."""
    data = read_json(campaign_json)
    rows = [c for c in data["cases"] if c.get("R_shared") is not None]
    fig, ax = new_figure(figsize=(7, 5))
    x_max = 1.0
    if rows:
        x = np.array([c["H"] * math.sqrt(c["omega"]) for c in rows])
        x_max = x.max()
        ax.errorbar(x, [c["R_shared"] for c in rows], yerr=[c["R_shared_err"] for c in rows], fmt="o", color="C0",
                    label=r"DEM, $R$ of the shared fit ($\dot\gamma_0$, $\lambda$ shared)")
        single = [(xi, c["R"], c["R_err"]) for xi, c in zip(x, rows, strict=True) if c.get("R") is not None]
        if single:
            xs, rs, es = zip(*single, strict=True)
            ax.errorbar(xs, rs, yerr=es, fmt="s", mfc="none", color="C0", alpha=0.6, label=r"DEM, $R$ of each case's own fit")
    xx = np.linspace(0.0, 1.15 * x_max, 50)
    shared = data["shared"]
    if shared.get("gamma0"):
        ax.plot(xx, math.sqrt(4.0 / (3.0 * shared["gamma0"])) * xx, color="C3",
                label=rf"Eq. 17 with the shared fit's $\dot\gamma_0$={shared['gamma0']:.3g}")
    scaling = data["thickness_scaling"]
    if scaling["status"] == "fitted":
        ax.plot(xx, scaling["slope"] * xx, color="C1", lw=1.0,
                label=rf"$R = c\,H\Omega^{{1/2}}$, $c$={scaling['slope']:.3g}$\pm${scaling['slope_err']:.2g}")
    ax.plot(xx, math.sqrt(4.0 / (3.0 * PAPER["gamma0"])) * xx, **PAPER_STYLE,
            label=rf"paper: Eq. 17 with $\dot\gamma_0$={PAPER['gamma0']}")
    ax.set(xlabel=r"$H\,\Omega^{1/2}$ (units of $d\,(g/d)^{1/4}$)", ylabel=r"$R$ (units of $d$)",
           title="Flowing-layer thickness against Eq. 17", xlim=(0, None), ylim=(0, None))
    ax.legend(fontsize=8)
    save_figure(fig, output)


VERDICT_COLOURS = {"holds": "#d7f0d7", "inconclusive": "#fbeec6", "fails": "#f6d0d0", "not tested": "#e8e8e8"}
"""The background of each verdict in the table."""


def verdict_table(campaign_json, output) -> None:
    """The model's claims, each with its verdict, the measured deviation and its interval, and the numbers behind it.

    The same rows as ``verdicts.csv`` (python -m drumflow judge).
    """
    data = read_json(campaign_json)
    rows = []
    for item in data["verdicts"]:
        colour = VERDICT_COLOURS.get(item["verdict"], "#ffffff")
        measured = format_number(item.get("measured"), 3)
        if item.get("uncertainty") is not None:
            measured += f" &plusmn; {item['uncertainty']:.2g}"
        rows.append([f"<code>{html.escape(item['claim_id'])}</code><br>{html.escape(item['claim'])}",
                     f'<span style="background:{colour};padding:2px 6px">{html.escape(item["verdict"])}</span>',
                     measured, format_number(item.get("prediction"), 3), format_number(item.get("tolerance"), 3),
                     html.escape(item.get("criterion") or ""), html.escape(item.get("decide_with") or ""),
                     f'<div style="text-align:left;max-width:40em">{html.escape(item["evidence"])}</div>'])
    body = html_table(rows, ["claim", "verdict", "measured (&plusmn; 95%)", "prediction", "tolerance", "criterion",
                             "what would decide it", "evidence from this campaign"],
                      caption="Does the DEM back the model?")
    body += ("<p>A claim <b>holds</b> when the 95% interval of the measured quantity lies within the tolerance "
             "of the prediction, <b>fails</b> when it lies outside, and is <b>inconclusive</b> when it straddles "
             "the boundary; <b>not tested</b> means the campaign does not vary what the claim is about. Errors come "
             "from the data (block averages, seeds), widened by the Birge ratio, with the spread over the fit "
             "windows added; the chi&sup2; p-values of the predictions are given with their real degrees of "
             "freedom. Cases that miss a precondition a claim needs are left out of it, with the reason. The "
             "tolerances are the config's <code>verdicts:</code> block (docs/verdicts.md).</p>")
    write_page(output, "Verdicts", body)


def parameter_table(campaign_json, output) -> None:
    """The fitted parameters with their errors, beside the paper's values, and one row per case."""
    data = read_json(campaign_json)
    shared, angle, scaling = data["shared"], data["flow_angle"], data["thickness_scaling"]

    def status(part):
        return "" if part["status"] == "fitted" else f"{part['status']}: {html.escape(str(part.get('reason')))}"

    series = f"series {html.escape(str(angle.get('series')))}" if len(angle.get("by_series", {})) > 1 else ""
    angle_note = "; ".join(part for part in (series, status(angle)) if part)

    rows = [
        ["&gamma;&#775;<sub>0</sub> (&radic;(g/d)), shared", format_pm(shared.get("gamma0"), shared.get("gamma0_err")), "0.63", status(shared)],
        ["&lambda; (d), shared", format_pm(shared.get("lam"), shared.get("lam_err")), "3.62", status(shared)],
        ["&chi;&sup2;/dof of the shared fit", format_number(shared.get("chi2_red")), "", ""],
        ["&Phi;<sub>M</sub> (deg), Eq. 14", format_pm(angle.get("phi_M_deg"), angle.get("phi_M_err_deg")), "27.5", angle_note],
        ["p (rad per &radic;(g/d)), Eq. 14", format_pm(angle.get("p"), angle.get("p_err")), "32.6", angle_note],
        ["c in R = c H &Omega;<sup>1/2</sup>", format_pm(scaling.get("slope"), scaling.get("slope_err")),
         f"{math.sqrt(4 / (3 * PAPER['gamma0'])):.3g} (Eq. 17)", status(scaling)],
        ["&gamma;&#775;<sub>0</sub> = 4 / (3 c&sup2;)", format_pm(scaling.get("gamma0_from_slope"), scaling.get("gamma0_from_slope_err")),
         "0.63", ""],
    ]
    body = html_table(rows, ["parameter", "this campaign", "paper (Fig. 2)", "note"], caption="Campaign fit")
    case_rows = []
    for c in data["cases"]:
        case_rows.append([
            html.escape(c["case"]), format_number(c["omega"]), format_number(c["H"]), format_number(c.get("restitution")),
            format_pm(c.get("theta_deg"), c.get("theta_err_deg")),
            format_pm(c.get("gamma0"), c.get("gamma0_err")), format_pm(c.get("slope"), c.get("slope_err")),
            format_pm(c.get("lam"), c.get("lam_err")), format_pm(c.get("R"), c.get("R_err")),
            format_pm(c.get("R_shared"), c.get("R_shared_err")), format_number(c.get("R_eq17_shared"), 3), format_number(c.get("chi2_red"), 3),
            html.escape(c["status"]), html.escape(str(c.get("form_used", ""))), _steady(c), _preconditions(c),
        ])
    header = ["case", "&Omega;", "H", "e", "&theta; (deg)", "&gamma;&#775;<sub>0</sub>", "layer slope", "&lambda;",
              "R (own fit)", "R (shared fit)", "R (Eq. 17)", "&chi;&sup2;/dof", "own fit", "form used", "steady",
              "preconditions"]
    body += "<br>" + html_table(case_rows, header, caption="Cases")
    body += ("<p>Own fit: Eq. 11 fitted to the case's bed-frame velocity alone. Layer slope: the straight-line fit "
             "of the flowing layer (the linear regime), which the verdicts on &gamma;&#775;<sub>0</sub> use; e: the "
             "restitution. Shared fit: &gamma;&#775;<sub>0</sub> and "
             "&lambda; common to every case, one R per case (the paper's Fig. 2b procedure). R (Eq. 17): "
             "H (4&Omega; / 3&gamma;&#775;<sub>0</sub>)<sup>1/2</sup> with the shared &gamma;&#775;<sub>0</sub>. "
             "Errors are one standard error, widened by the Birge ratio.</p>")
    write_page(output, "Campaign parameters", body)


def reference_table(campaign_json, output) -> None:
    """This campaign's fitted values beside the paper's and the drum experiments', with what explains each difference."""
    data = read_json(campaign_json)
    shared, angle = data["shared"], data["flow_angle"]
    cases = [c for c in data["cases"] if c.get("status") == "fitted"]
    lengths = [(c["decay_length"], c["decay_length_err"]) for c in cases if c.get("decay_length")]
    H = sorted({c["H"] for c in data["cases"]})
    by_series = {name: fit for name, fit in (angle.get("by_series") or {}).items()
                 if fit.get("status") == "fitted" and fit.get("n_rates", 0) >= 2}
    phi = "; ".join(f"{html.escape(str(name))}: {fit['phi_M_deg']:.3g} &plusmn; {fit['phi_M_err_deg']:.2g}"
                    f" ({fit['n_rates']} rates)" for name, fit in by_series.items())
    spread = [fit["phi_M_deg"] for fit in by_series.values()]
    explain_phi = ("the angle of repose of grains between frictional end walls 2.33 d apart: the walls carry part"
                   " of the weight, so the bed stands steeper than the paper's 7 mm drum of 3 mm beads")
    if len(spread) > 1:
        explain_phi += (f"; the series of this campaign span {min(spread):.3g}-{max(spread):.3g} deg"
                        " (a series with frictionless end walls measures their share)")
    measured = {}
    for c in data["cases"]:
        if c.get("theta_deg") is not None:
            measured.setdefault(c.get("series"), {}).setdefault(c["omega"], []).append(c["theta_deg"])
    theta_by_series = "; ".join(
        f"{html.escape(str(name))}: " + ", ".join(f"{sum(t) / len(t):.3g} at &Omega; = {w:g}" for w, t in sorted(rates.items()))
        for name, rates in measured.items())
    mean_length = (sum(v for v, _ in lengths) / len(lengths)) if lengths else None
    rows = [
        ["&gamma;&#775;<sub>0</sub> (&radic;(g/d))", format_pm(shared.get("gamma0"), shared.get("gamma0_err")), "0.63", "",
         "joint fit of every case that meets its preconditions (the paper's Fig. 2b procedure)"],
        ["&lambda; (d)", format_pm(shared.get("lam"), shared.get("lam_err")), "3.62", "",
         "the paper fits &lambda; to the lab-frame Eq. 16 with R from Eq. 17; here R is free and the bed's rotation"
         " is measured and removed, which leaves the creep to set &lambda;/2"],
        ["&Phi;<sub>M</sub> (deg), Eq. 14", format_pm(angle.get("phi_M_deg"), angle.get("phi_M_err_deg")), "27.5",
         "", explain_phi + (f". Eq. 14 by series: {phi}" if phi else "")
         + (f". &theta; (deg) measured, by series: {theta_by_series}" if theta_by_series else "")],
        ["p (rad per &radic;(g/d)), Eq. 14", format_pm(angle.get("p"), angle.get("p_err")), "32.6", "",
         "Eq. 14's p = &eta;<sub>&nu;</sub> cos&Phi;<sub>M</sub> |f'(-H)| / &nu;<sub>c</sub> falls as 1/H with"
         " f(z) = -z/H: the paper's H is 75 d"],
        ["H (d)", ", ".join(f"{h:g}" for h in H), "75", "", "drum radius"],
        ["creep decay length (d)", format_number(mean_length, 3) + (f" (mean of {len(lengths)} cases)" if lengths else ""),
         "&lambda;/2 = 1.81", f"{EXPERIMENTS['creep_orpe_khakhar']:g} (Orpe &amp; Khakhar 2007); about"
         f" {EXPERIMENTS['creep_komatsu']:g}, whatever the flow rate (Komatsu et al. 2001)",
         "the verdicts creep_length and creep_exponential judge it against &lambda;/2 of each case"],
    ]
    body = html_table(rows, ["quantity", "this campaign", "paper (Bonamy &amp; Mills 2003)", "drum experiments",
                             "what explains the difference"], caption="Reference values")
    write_page(output, "Reference values", body)


def _steady(case: dict) -> str:
    """The case's steadiness as the sidecar records it."""
    steady = case.get("steady")
    if steady is None:
        return "not recorded"
    return "yes" if steady else f"<b>no</b>: {html.escape(str(case.get('steady_reason') or ''))}"


def _preconditions(case: dict) -> str:
    """The preconditions a case misses, or that it meets them all."""
    missed = [f"{name}: {p['reason']}" for name, p in (case.get("preconditions") or {}).items() if not p["ok"]]
    return html.escape("; ".join(missed)) if missed else "all met"


def cost_table_html(table: pd.DataFrame, output) -> None:
    """CPU and wall seconds per rule (totals) and per job (:func:`drumflow.campaign.cost_table`)."""
    totals = table.groupby("rule", sort=False)[["cpu_s", "wall_s"]].sum().reset_index()
    total_rows = [[html.escape(r.rule), f"{r.cpu_s:.1f}", f"{r.wall_s:.1f}"] for r in totals.itertuples()]
    total_rows.append(["<b>all</b>", f"<b>{totals.cpu_s.sum():.1f}</b>", f"<b>{totals.wall_s.sum():.1f}</b>"])
    body = html_table(total_rows, ["rule", "CPU s", "wall s"], caption="Cost per rule, summed over cases")
    job_rows = [[html.escape(r.rule), html.escape(r.case), f"{r.cpu_s:.1f}", f"{r.snakemake_cpu_s:.1f}", f"{r.wall_s:.1f}",
                 format_number(r.max_rss_mb, 4)] for r in table.itertuples()]
    body += "<br>" + html_table(job_rows, ["rule", "case", "CPU s", "Snakemake's CPU s", "wall s", "max RSS (MB)"],
                                caption="Cost per job")
    body += ("<p>The LIGGGHTS runs' CPU seconds are the runner's (<code>cpu_time_s</code> in diagnostics.json: "
             "every MPI rank, counted by the kernel when the processes end); every other job's, and all wall times "
             "and memory, come from Snakemake's benchmark files, whose CPU time is sampled (every 30 s after the "
             "first 30) and misses the end of a job: for the runs it stands beside the runner's as a cross-check. "
             "A resumed LIGGGHTS run counts only its last attempt.</p>")
    write_page(output, "Cost", body)
