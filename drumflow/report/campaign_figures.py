r"""The report's campaign figures and tables.

For the campaign: theta against Omega (Eq. 14), R against H Omega^(1/2)
(Eq. 17), the verdicts on the model's claims (and the report's front page's
verdict table, :func:`verdict_landing`), the fitted parameters beside the
paper's with each case's R/lambda, and the cost of each rule.

Every function takes plain paths or data and writes one file atomically.
"""

import csv
import html
import math
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow.campaign.verdicts import VERDICT_COLUMNS
from drumflow.report._figures import PAPER_STYLE, new_figure, read_json, save_figure
from drumflow.report.html import format_number, format_pm, html_table, write_fragment, write_page
from drumflow_base.errors import DrumflowError
from model import finite_lambda_thickness, flow_angle
from model.paper import PAPER

__all__ = ["R_over_lambda", "cost_table_html", "parameter_table", "plot_flow_angle", "plot_thickness", "read_verdicts",
           "reference_table", "verdict_badge", "verdict_landing", "verdict_rows_html", "verdict_table"]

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


VERDICT_BADGES = {
    "holds": ("&#10003;", "#d7f0d7", "#14532d", "1px solid"),
    "fails": ("&#10007;", "#f6d0d0", "#7f1d1d", "2px solid"),
    "inconclusive": ("?", "#fbeec6", "#713f12", "1px dashed"),
    "not tested": ("&#8211;", "#ececec", "#374151", "1px dotted"),
}
"""Each verdict's mark, background, text colour and border: told apart by the word, the mark and the border, not by
the colour alone (dark text on a light ground, contrast above 7:1)."""

LANDING_ID = "drumflow-verdicts"
"""The id of the front page's verdict table (:func:`verdict_landing`), which the Chromium check looks for."""

VERDICT_HEAD = (("claim", "claim"), ("verdict", "verdict"), ("domain", "judged in (R/&lambda; of its cases)"),
                ("decide_with", "what would decide it"))
"""The first columns of every verdict table: the column of verdicts.csv and its heading."""

_LANDING_CSS = (
    f"#{LANDING_ID}{{font-size:13px;line-height:1.35;margin:0 0 1.2em 0}}"
    f"#{LANDING_ID} table{{border-collapse:collapse;width:100%;margin:0}}"
    f"#{LANDING_ID} caption{{font-weight:bold;text-align:left;margin:4px 0}}"
    f"#{LANDING_ID} th,#{LANDING_ID} td{{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}}"
    f"#{LANDING_ID} th{{background:#eee}}"
    f"#{LANDING_ID} tr.evidence td{{border-top:none;background:#fafafa;padding:1px 6px 3px 18px}}"
    f"#{LANDING_ID} summary{{cursor:pointer;color:#1d4ed8}}"
    f"#{LANDING_ID} dt{{font-weight:bold;margin-top:4px}}#{LANDING_ID} dd{{margin:0 0 0 1em}}"
    f"#{LANDING_ID} p{{margin:4px 0}}"
    f"#{LANDING_ID} code::before,#{LANDING_ID} code::after{{content:none}}"
    # Snakemake keeps its front page's text to 32rem (Tailwind's max-w-lg): room for the table's four columns.
    f".max-w-lg:has(#{LANDING_ID}){{max-width:min(64rem,calc(100vw - 24rem))}}"
    # and centres it in a scrolling box, which cuts off the top of a page taller than the window: start at the top.
    f".h-screen.items-center:has(#{LANDING_ID}){{align-items:flex-start;justify-content:flex-start}}"
)
"""The front page's table is part of the report's own page, not a frame: its style is scoped to its id."""


def _text(value) -> str:
    """A text column of a verdict row: empty for a missing or blank cell."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return str(value).strip()


def _number(value):
    """A number column of a verdict row: None for a missing, blank or non-numeric cell."""
    if value is None or isinstance(value, bool):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def read_verdicts(path) -> list[dict]:
    """The verdict rows of ``verdicts.csv`` or of ``campaign.json``'s ``verdicts``, by the judge's columns.

    Every row has every column of ``VERDICT_COLUMNS``; a column the file
    lacks (a table from before ``assumptions`` and ``domain``) is empty.

    Raises
    ------
    drumflow_base.errors.DrumflowError
        If a row has no ``claim_id`` or no ``verdict``.
    """
    path = Path(path)
    if path.suffix == ".json":
        items = read_json(path).get("verdicts") or []
    else:
        with open(path, newline="", encoding="utf-8") as handle:
            items = list(csv.DictReader(handle))
    rows = []
    for item in items:
        missing = [name for name in ("claim_id", "verdict") if not _text(item.get(name))]
        if missing:
            raise DrumflowError(f"{path}: a verdict row has no {' or '.join(missing)}")
        row = {name: _text(item.get(name)) for name in VERDICT_COLUMNS}
        for name in ("measured", "uncertainty", "prediction", "tolerance"):
            row[name] = _number(item.get(name))
        rows.append(row)
    return rows


def verdict_badge(verdict: str) -> str:
    """The verdict as a badge: its mark and its word, on its colour, with its border."""
    mark, background, colour, border = VERDICT_BADGES.get(verdict, ("", "#ffffff", "#111111", "1px solid"))
    mark_html = f'<span aria-hidden="true">{mark}</span> ' if mark else ""
    slug = html.escape(verdict.replace(" ", "-"))
    return (f'<span class="verdict verdict-{slug}" style="background:{background};color:{colour};'
            f'border:{border} {colour};border-radius:3px;padding:1px 6px;white-space:nowrap;font-weight:bold">'
            f"{mark_html}{html.escape(verdict)}</span>")


def _measured(row: dict) -> str:
    text = format_number(row["measured"], 3)
    if row["measured"] is not None and row["uncertainty"] is not None:
        text += f" &plusmn; {row['uncertainty']:.2g}"
    return text


def _evidence(row: dict) -> str:
    """What a verdict rests on, for its disclosure: the criterion, the numbers, the assumptions, the evidence."""
    numbers = (f"measured {_measured(row)} (95%), prediction {format_number(row['prediction'], 3)}, "
               f"tolerance {format_number(row['tolerance'], 3)}")
    parts = [("criterion", html.escape(row["criterion"]) or "&ndash;"), ("numbers", numbers)]
    if row["assumptions"]:
        parts.append(("what its derivation assumes", html.escape(row["assumptions"])))
    parts.append(("evidence from this campaign", html.escape(row["evidence"]) or "&ndash;"))
    return "<dl>" + "".join(f"<dt>{name}</dt><dd>{text}</dd>" for name, text in parts) + "</dl>"


def verdict_rows_html(rows: list[dict], *, numbers: bool = False, caption: str = "") -> str:
    """The verdict table: claim, verdict, domain, what would decide it, each claim's evidence in a disclosure.

    Each claim is a row of :data:`VERDICT_HEAD` (with the measured value,
    prediction and tolerance after them when `numbers`), followed by a row
    holding a closed ``<details>`` with its criterion, numbers, assumptions
    and evidence: a click away, never in the visible cells.
    """
    head = list(VERDICT_HEAD)
    if numbers:
        head += [("measured", "measured (&plusmn; 95%)"), ("prediction", "prediction"), ("tolerance", "tolerance")]
    header = "".join(f'<th scope="col" data-column="{key}">{text}</th>' for key, text in head)
    body = []
    for row in rows:
        claim_id = html.escape(row["claim_id"])
        cells = [f"<code>{claim_id}</code><br>{html.escape(row['claim'])}", verdict_badge(row["verdict"]),
                 html.escape(row["domain"]), html.escape(row["decide_with"])]
        if numbers:
            cells += [_measured(row), format_number(row["prediction"], 3), format_number(row["tolerance"], 3)]
        tds = "".join(f'<td data-column="{key}">{cell}</td>' for (key, _), cell in zip(head, cells, strict=True))
        body.append(f'<tr class="claim" data-claim="{claim_id}" data-verdict="{html.escape(row["verdict"])}">{tds}</tr>'
                    f'<tr class="evidence" data-claim="{claim_id}"><td colspan="{len(head)}"><details>'
                    f"<summary>evidence and criterion of <code>{claim_id}</code></summary>{_evidence(row)}"
                    "</details></td></tr>")
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f'<table class="verdicts">{cap}<thead><tr>{header}</tr></thead><tbody>{"".join(body)}</tbody></table>'


_VERDICT_RULE = (
    "A claim <b>holds</b> when the 95% interval of the measured quantity lies within the tolerance of the "
    "prediction, <b>fails</b> when it lies outside, and is <b>inconclusive</b> when it straddles the boundary; "
    "<b>not tested</b> means the campaign has no case that tests it (it does not vary what the claim is about, or "
    "no case lies in the domain the claim's derivation assumes). The domain is the range of R/&lambda; of the "
    "cases the claim was judged on."
)


def verdict_landing(verdicts, output) -> None:
    """The front page's verdict table: an HTML fragment for workflow/report/workflow.rst to take in.

    One row per claim: the claim, its verdict, the domain it was judged in
    (its cases' R/lambda) and what would decide it; the criterion and the
    evidence one click away, in a ``<details>`` under each row.

    Parameters
    ----------
    verdicts : path-like
        ``verdicts.csv`` (or ``campaign.json``) of the judge; a table without
        the ``domain`` column shows empty cells.
    output : path-like
        The fragment to write.
    """
    rows = read_verdicts(verdicts)
    counts = {verdict: sum(row["verdict"] == verdict for row in rows) for verdict in VERDICT_BADGES}
    tally = ", ".join(f"{n} {verdict}" for verdict, n in counts.items() if n)
    body = (f'<div id="{LANDING_ID}"><style>{_LANDING_CSS}</style>'
            f"{verdict_rows_html(rows, caption=f'Does the DEM back the model? {len(rows)} claims: {tally}')}"
            f"<p>{_VERDICT_RULE} Open a claim's evidence for its criterion, its numbers and the cases behind it; "
            "the full table is Campaign &gt; verdicts on the model's claims (docs/verdicts.md).</p></div>")
    write_fragment(output, body)


def verdict_table(campaign_json, output) -> None:
    """The model's claims: the front page's columns, the measured value, prediction and tolerance, and the evidence.

    The same rows as ``verdicts.csv`` (python -m drumflow judge); `campaign_json`
    may be either file. Each claim's criterion and evidence are in a
    ``<details>`` under its row.
    """
    body = ("<style>table.verdicts td,table.verdicts th{text-align:left;vertical-align:top}"
            "table.verdicts summary{cursor:pointer}"
            "table.verdicts dt{font-weight:bold}table.verdicts dd{margin:0 0 4px 1em;max-width:60em}</style>"
            + verdict_rows_html(read_verdicts(campaign_json), numbers=True, caption="Does the DEM back the model?"))
    body += (f"<p>{_VERDICT_RULE} Errors come "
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
            format_number(R_over_lambda(c), 3),
            format_pm(c.get("R_shared"), c.get("R_shared_err")), format_number(c.get("R_eq17_shared"), 3), format_number(c.get("chi2_red"), 3),
            html.escape(c["status"]), html.escape(str(c.get("form_used", ""))), _steady(c), _preconditions(c),
        ])
    header = ["case", "&Omega;", "H", "e", "&theta; (deg)", "&gamma;&#775;<sub>0</sub>", "layer slope", "&lambda;",
              "R (own fit)", "R/&lambda;", "R (shared fit)", "R (Eq. 17)", "&chi;&sup2;/dof", "own fit", "form used", "steady",
              "preconditions"]
    body += "<br>" + html_table(case_rows, header, caption="Cases")
    body += ("<p>Own fit: Eq. 11 fitted to the case's bed-frame velocity alone. Layer slope: the straight-line fit "
             "of the flowing layer (the linear regime), which the verdicts on &gamma;&#775;<sub>0</sub> use; e: the "
             "restitution. R/&lambda;: the own fit's, the ratio the model's derivation (Eqs. 9-12, 17) assumes "
             "large; the verdicts judge a claim on the cases in its domain. Shared fit: &gamma;&#775;<sub>0</sub> and "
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
        ["R / Eq. 17", _eq17_ratios(cases), "about 1 (Fig. 2b)", "",
         "Eq. 17 is the leading order in &lambda;/R of the flux condition Q = 0; with the Eq. 11 profile that"
         " condition is R&sup2; + &lambda;R + &lambda;&sup2;/2 = R<sub>17</sub>&sup2;, which removes about"
         " &lambda;/2 from R: the ratio to it is the model's own prediction at the cases' R/&lambda;"],
        ["creep decay length (d)", format_number(mean_length, 3) + (f" (mean of {len(lengths)} cases)" if lengths else ""),
         "&lambda;/2 = 1.81", f"{EXPERIMENTS['creep_orpe_khakhar']:g} (Orpe &amp; Khakhar 2007); about"
         f" {EXPERIMENTS['creep_komatsu']:g}, whatever the flow rate (Komatsu et al. 2001)",
         "the verdicts creep_length and creep_exponential judge it against &lambda;/2 of each case"],
    ]
    body = html_table(rows, ["quantity", "this campaign", "paper (Bonamy &amp; Mills 2003)", "drum experiments",
                             "what explains the difference"], caption="Reference values")
    write_page(output, "Reference values", body)


def _eq17_ratios(cases: list[dict]) -> str:
    """The range over `cases` of R over Eq. 17's leading order and over its finite-lambda form, each from the case's own fit."""
    leading, finite = [], []
    for c in cases:
        R, lam, g0 = _number(c.get("R")), _number(c.get("lam")), _number(c.get("gamma0"))
        H, omega = _number(c.get("H")), _number(c.get("omega"))
        if None in (R, lam, g0, H, omega) or g0 <= 0 or omega <= 0:
            continue
        R17 = H * math.sqrt(4.0 * omega / (3.0 * g0))
        leading.append(R / R17)
        finite.append(R / finite_lambda_thickness(R17, lam))
    if not leading:
        return "-"

    def span(values):
        return f"{min(values):.3g}" if len(values) == 1 else f"{min(values):.3g}-{max(values):.3g}"

    return f"{span(leading)} of the leading order, {span(finite)} of the finite-&lambda; form ({len(leading)} cases)"


def R_over_lambda(case: dict) -> float | None:
    """A case's R/lambda: the judge's ``R_over_lambda``, or R / lam of its own fit when the row has none."""
    ratio = _number(case.get("R_over_lambda"))
    if ratio is not None:
        return ratio
    R, lam = _number(case.get("R")), _number(case.get("lam"))
    return R / lam if R is not None and lam else None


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
