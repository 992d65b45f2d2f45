r"""The figures and tables of the campaign report.

This module owns how a campaign is shown to the physicist who judges the
model: per case, the velocity profile on linear and log axes with the fitted
model and its two regimes shaded, the volume fraction and granular
temperature and the run's diagnostics; for the
campaign, theta against Omega (Eq. 14), R against H Omega^(1/2) (Eq. 17),
the fitted parameters and the cost of each rule. Where the axes match, the
theory curves of the paper's Fig. 2 (its published gamma0 = 0.63,
lambda = 3.62, Phi_M = 27.5 deg, p = 32.6) are drawn beside this project's
fit. Figures are PNG and tables small self-contained HTML pages, which the
Snakemake report embeds.

Every function takes plain paths or data and writes one file atomically; it
never imports Snakemake. Units: z and R in grain diameters, velocities in
sqrt(g d), Omega in sqrt(g/d), temperature in g d.
"""

import html
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the backend
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from drumflow_base.cli import ArgumentParser, run_cli  # noqa: E402
from drumflow_base.errors import DrumflowError  # noqa: E402
from drumflow_base.io import atomic_open  # noqa: E402
from model import ModelError, flow_angle, flowing_layer_thickness, velocity_profile  # noqa: E402
from model.cli import PAPER  # noqa: E402

FLOWING = "#f4a259"
"""Shade of the flowing layer, -R < z < 0."""
CREEP = "#5b8fb9"
"""Shade of the creeping bed, z < -R."""
PAPER_STYLE = {"color": "0.35", "ls": "--", "lw": 1.2}
PAPER_OMEGA_MAX = 0.005
"""The largest rotation rate (sqrt(g/d)) of the paper's Fig. 2a, where its Eq. 14 line is drawn."""

_TABLE_CSS = (
    "body{font-family:sans-serif;font-size:14px;margin:12px}"
    "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
    "th{background:#eee}td:first-child,th:first-child{text-align:left}caption{font-weight:bold;margin:6px}"
    "p{max-width:60em}"
)


def _save(fig, path) -> None:
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)
    plt.close(fig)


def _write_html(path, title: str, body: str) -> None:
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{_TABLE_CSS}</style></head><body>{body}</body></html>\n")
    with atomic_open(path) as handle:
        handle.write(page)


def _number(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(value)
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def _pm(value, err, digits: int = 3) -> str:
    if value is None:
        return "&ndash;"
    if err is None:
        return _number(value, digits)
    return f"{value:.{digits}g} &plusmn; {err:.2g}"


def _table(rows: list[list], header: list[str], caption: str = "") -> str:
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _read_json(path) -> dict:
    return json.loads(Path(path).read_text())


def _shade_regimes(ax, R, z_bottom) -> None:
    """Shade the flowing layer (-R, 0) and the creeping bed (z_bottom, -R)."""
    if R is None:
        return
    ax.axhspan(-R, 0.0, color=FLOWING, alpha=0.25, lw=0, label="flowing layer (z > -R)")
    ax.axhspan(z_bottom, -R, color=CREEP, alpha=0.15, lw=0, label="creep (z < -R)")
    ax.axhline(-R, color="k", lw=0.6, ls=":")


def _paper_profile(z, H, omega):
    """The paper's Eq. 11 with its Fig. 2 gamma0 and lambda, R from Eq. 17 for this drum, or None."""
    try:
        R = flowing_layer_thickness(H=H, omega=omega, gamma0=PAPER["gamma0"])
        return velocity_profile(z, gamma0=PAPER["gamma0"], lam=PAPER["lam"], R=R), R
    except ModelError:
        return None, None


# --- one case -------------------------------------------------------------------------------


def plot_velocity_profile(profiles_csv, fit_json, output, *, case: str = "") -> None:
    """The bed-frame velocity against depth, on linear and log axes, with the fitted Eq. 11.

    The flowing layer (-R < z < 0) and the creeping bed (z < -R) of the fit
    are shaded; the rows left out of the fit are drawn hollow; the dashed
    line is the paper's Fig. 2 profile (gamma0 = 0.63, lambda = 3.62) with R
    from Eq. 17 for this drum's H and Omega.
    """
    table = pd.read_csv(profiles_csv)
    record = _read_json(fit_json)
    fit = record.get("fit") or {}
    z = table["z"].to_numpy(float)
    v = table["velocity_rel"].to_numpy(float)
    err = table["velocity_rel_err"].to_numpy(float)
    lo, hi = record.get("z_range") or (z.min(), 0.0)
    used = (z >= lo) & (z <= hi)
    R = fit.get("R")
    zz = np.linspace(max(z.min(), -record["H"] + 1e-9), 0.0, 400)
    model = None
    if fit.get("gamma0") is not None:
        model = velocity_profile(zz, gamma0=fit["gamma0"], lam=fit["lam"], R=fit["R"], form=fit["form"])
    paper, paper_R = _paper_profile(zz, record["H"], record["omega"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), sharey=True, constrained_layout=True)
    for ax, log in zip(axes, (False, True), strict=True):
        _shade_regimes(ax, R, z.min())
        shown = v > 0 if log else np.ones_like(v, bool)
        for mask, face in ((used & shown, "C0"), (~used & shown, "none")):
            ax.errorbar(v[mask], z[mask], xerr=err[mask], fmt="o", ms=3.5, mfc=face, mec="C0", ecolor="C0",
                        elinewidth=0.8, label="DEM" if face == "C0" else "DEM, not fitted")
        if model is not None:
            text = rf"fit, Eq. 11: $\dot\gamma_0$={fit['gamma0']:.3g}, $\lambda$={fit['lam']:.3g}, $R$={fit['R']:.3g}"
            ax.plot(model, zz, color="C3", lw=1.6, label=text)
        if paper is not None:
            ax.plot(paper, zz, **PAPER_STYLE, label=rf"paper Fig. 2: $\dot\gamma_0$=0.63, $\lambda$=3.62, $R_{{17}}$={paper_R:.3g}")
        if log:
            ax.set_xscale("log")
            floor = record.get("noise_floor")
            if floor:
                ax.axvline(floor, color="0.5", lw=0.8, ls="-.", label=f"noise floor {floor:.2g}")
            positive = v[v > 0]
            ax.set_xlim(max(positive.min() * 0.5, 1e-6) if positive.size else 1e-6, None)
        else:
            ax.axvline(0.0, color="0.6", lw=0.6)
        ax.set_xlabel(r"$v_x$ relative to the bed (units of $\sqrt{g d}$)" + (", log scale" if log else ""))
    axes[0].set_ylabel(r"$z$, depth below the free surface (units of $d$)")
    axes[0].set_ylim(z.min() - 0.5, 0.3)
    axes[1].legend(loc="lower right", fontsize=8)
    status = record["status"] if record["status"] == "fitted" else f"{record['status']}: {record.get('reason')}"
    fig.suptitle(f"{case}: $\\Omega$={record['omega']:g}, $H$={record['H']:g}  [{status}]"[:160], fontsize=11)
    _save(fig, output)


def plot_fields(profiles_csv, fit_json, output, *, case: str = "") -> None:
    """Volume fraction nu and granular temperature T against depth, with the fitted R marked."""
    table = pd.read_csv(profiles_csv)
    record = _read_json(fit_json)
    R = (record.get("fit") or {}).get("R")
    z = table["z"].to_numpy(float)
    fig, (ax_nu, ax_t) = plt.subplots(1, 2, figsize=(10, 5), sharey=True, constrained_layout=True)
    _shade_regimes(ax_nu, R, z.min())
    _shade_regimes(ax_t, R, z.min())
    ax_nu.errorbar(table["volume_fraction"], z, xerr=table["volume_fraction_err"], fmt="o-", ms=3, lw=0.8)
    ax_nu.axvline(0.64, color="0.4", lw=0.8, ls="--", label=r"$\nu_c^*$ = 0.64")
    ax_nu.axvline(0.55, color="0.4", lw=0.8, ls=":", label=r"$\nu_l^*$ = 0.55")
    ax_nu.set(xlabel=r"volume fraction $\nu$", ylabel=r"$z$ (units of $d$)", xlim=(0.0, 0.8))
    ax_nu.legend(loc="lower left", fontsize=8)
    temperature = table["temperature"].to_numpy(float)
    t_err = table["temperature_err"].to_numpy(float) if "temperature_err" in table else None
    ax_t.errorbar(temperature, z, xerr=t_err, fmt="o-", ms=3, lw=0.8, color="C2")
    ax_t.set_xscale("log")
    ax_t.set(xlabel=r"granular temperature $T$ (units of $g d$), log scale")
    ax_nu.set_ylim(z.min() - 0.5, 0.3)
    fig.suptitle(f"{case}: volume fraction and granular temperature at the drum centre", fontsize=11)
    _save(fig, output)


def plot_diagnostics(diagnostics_json, sidecar_json, scene_json, output, *, case: str = "") -> None:
    """The run's time series (kinetic energy, theta, wall slip) with both steady windows shaded.

    Green: the averaging phase the scene asked for (the runner's scalars);
    orange: the steady window that the profiles were averaged over (MSER on
    the dumps). Time is counted from the first turning step.
    """
    diag = _read_json(diagnostics_json)
    side = _read_json(sidecar_json)
    derived = _read_json(scene_json)["derived"]
    series = diag["series"]
    t = np.asarray(series["time"], float)
    to_time = derived["timestep_si"] / derived["time_unit_si"]
    fill = derived["steps"]["fill"]
    window = [(side["step_start"] - fill) * to_time, (side["step_end"] - fill) * to_time]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    keys = (("kinetic_energy", "kinetic energy\n($m g d$ per grain)"), ("theta_deg", r"$\theta$ (deg)"),
            ("wall_slip", "wall slip ratio"))
    for ax, (key, label) in zip(axes, keys, strict=True):
        ax.plot(t, series[key], lw=0.8, color="C0")
        ax.axvspan(*diag["steady_window"], color="C2", alpha=0.15, lw=0, label="averaging phase of the run")
        ax.axvspan(*window, color="C1", alpha=0.2, lw=0, label="steady window of the profiles (MSER)")
        ax.set_ylabel(label)
    axes[0].set_yscale("log")
    axes[1].axhline(diag["theta_deg"], color="C3", lw=0.8, ls="--")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(r"time since the drum started (units of $\sqrt{d/g}$)")
    fig.suptitle(f"{case}: run diagnostics", fontsize=11)
    _save(fig, output)


def diagnostics_table(diagnostics_json, sidecar_json, fit_json, output, *, case: str = "") -> None:
    """One HTML table of a case's checks: fill, wall slip, steady windows, time-step fractions and fit status."""
    diag = _read_json(diagnostics_json)
    side = _read_json(sidecar_json)
    fit = _read_json(fit_json)
    window = diag["steady_window"]
    rows = [
        ["grains", _number(diag["atoms"]), "constant: " + str(diag.get("atoms_constant"))],
        ["fill fraction (measured / requested)", f"{diag['fill_fraction']:.3f} / {diag['fill_fraction_requested']:.3f}",
         f"settled before turning: {diag['fill_fraction_settled']:.3f}"],
        ["wall slip ratio", _pm(diag["wall_slip_ratio"], diag["wall_slip_ratio_std"]),
         "mean tangential speed within 1 d of the wall / (&Omega; H); 1 = no slip"],
        ["bed rotation / drum rotation", _number(1.0 - side["bed_lag"] if side.get("bed_lag") is not None else None),
         "from the rigid rotation of the deep grains"],
        ["theta, bed centroid (deg)", _pm(diag["theta_deg"], diag["theta_std_deg"]), "runner, averaging phase"],
        ["theta, free surface (deg)", _pm(side["theta_deg"], side["theta_err_deg"]), "postproc, steady window"],
        ["averaging phase (&radic;(d/g))", f"{window[0]:.1f} &ndash; {window[1]:.1f}", "time since the drum started"],
        ["steady window of the profiles", f"{side['frames_used']} of {side['frames_total']} frames",
         f"method {html.escape(str(side['window']['method']))}, {side['window']['n_blocks']} blocks"],
        ["time step / Rayleigh time", f"{diag['timestep_fraction_rayleigh']:.3f}", "bound 0.2 in practice"],
        ["time step / Hertz contact time", f"{diag['timestep_fraction_hertz']:.3f}", "at the impact speed"],
        ["noise floor of v (&radic;(g d))", _number(side.get("noise_floor")), html.escape(str(side.get("noise_floor_from")))],
        ["particle-steps per second", f"{diag['particle_steps_per_second']:.3g}", f"on {diag['nprocs']} MPI rank(s)"],
        ["LIGGGHTS wall time (s)", f"{diag['wall_time_s']:.1f}", f"resumed from steps {diag['resumed_from'] or 'none'}"],
        ["profile fit", html.escape(fit["status"]), html.escape(str(fit.get("reason") or ""))],
    ]
    _write_html(output, f"{case} diagnostics", _table(rows, ["check", "value", "note"], caption=f"{html.escape(case)}: diagnostics"))


# --- the campaign -----------------------------------------------------------------------------


def plot_flow_angle(campaign_json, output) -> None:
    """theta against Omega: the DEM points, this project's Eq. 14 fit and the paper's Fig. 2a line."""
    data = _read_json(campaign_json)
    cases = [c for c in data["cases"] if c.get("theta_deg") is not None]
    fit = data["flow_angle"]
    main = fit.get("series")
    series = sorted({c.get("series") for c in cases}, key=lambda name: (name != main, str(name)))
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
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
    _save(fig, output)


def plot_thickness(campaign_json, output) -> None:
    """R against H Omega^(1/2): fitted R of every case, Eq. 17 with the shared gamma0 and with the paper's."""
    data = _read_json(campaign_json)
    rows = [c for c in data["cases"] if c.get("R_shared") is not None]
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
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
    _save(fig, output)


VERDICT_COLOURS = {"supported": "#d7f0d7", "partly supported": "#fbeec6", "not supported": "#f6d0d0",
                   "not tested": "#e8e8e8"}


def verdict_table(campaign_json, output) -> None:
    """The model's claims, each with the campaign's verdict and the numbers behind it."""
    data = _read_json(campaign_json)
    rows = []
    for item in data["verdicts"]:
        colour = VERDICT_COLOURS.get(item["verdict"], "#ffffff")
        rows.append([html.escape(item["claim"]),
                     f'<span style="background:{colour};padding:2px 6px">{html.escape(item["verdict"])}</span>',
                     html.escape(item["evidence"])])
    body = _table(rows, ["claim of the model", "verdict", "evidence from this campaign"],
                  caption="Does the DEM back the model?")
    body += ("<p>Thresholds (drumflow.campaign): the creep counts as exponential over at least 2 decades with "
             "r&sup2; &ge; 0.98, the flowing layer as linear with r&sup2; &ge; 0.99; a dependence of the slope on "
             "R, &theta; or the restitution counts when its fitted trend exceeds 3 standard errors; Eq. 14 holds "
             "when a straight line fits &theta;(&Omega;) with &chi;&sup2;/dof &le; 4, and Eq. 17 when the fitted "
             "R = c H &Omega;<sup>1/2</sup> has c within 20% of (4 / 3&gamma;&#775;<sub>0</sub>)<sup>1/2</sup>. "
             "&ldquo;Not tested&rdquo; means the campaign does not vary what the claim is about.</p>")
    _write_html(output, "Verdicts", body)


def parameter_table(campaign_json, output) -> None:
    """The fitted parameters with their errors, beside the paper's values, and one row per case."""
    data = _read_json(campaign_json)
    shared, angle, scaling = data["shared"], data["flow_angle"], data["thickness_scaling"]

    def status(part):
        return "" if part["status"] == "fitted" else f"{part['status']}: {html.escape(str(part.get('reason')))}"

    series = f"series {html.escape(str(angle.get('series')))}" if len(angle.get("by_series", {})) > 1 else ""
    angle_note = "; ".join(part for part in (series, status(angle)) if part)

    rows = [
        ["&gamma;&#775;<sub>0</sub> (&radic;(g/d)), shared", _pm(shared.get("gamma0"), shared.get("gamma0_err")), "0.63", status(shared)],
        ["&lambda; (d), shared", _pm(shared.get("lam"), shared.get("lam_err")), "3.62", status(shared)],
        ["&chi;&sup2;/dof of the shared fit", _number(shared.get("chi2_red")), "", ""],
        ["&Phi;<sub>M</sub> (deg), Eq. 14", _pm(angle.get("phi_M_deg"), angle.get("phi_M_err_deg")), "27.5", angle_note],
        ["p (rad per &radic;(g/d)), Eq. 14", _pm(angle.get("p"), angle.get("p_err")), "32.6", angle_note],
        ["c in R = c H &Omega;<sup>1/2</sup>", _pm(scaling.get("slope"), scaling.get("slope_err")),
         f"{math.sqrt(4 / (3 * PAPER['gamma0'])):.3g} (Eq. 17)", status(scaling)],
        ["&gamma;&#775;<sub>0</sub> = 4 / (3 c&sup2;)", _pm(scaling.get("gamma0_from_slope"), scaling.get("gamma0_from_slope_err")),
         "0.63", ""],
    ]
    body = _table(rows, ["parameter", "this campaign", "paper (Fig. 2)", "note"], caption="Campaign fit")
    case_rows = []
    for c in data["cases"]:
        case_rows.append([
            html.escape(c["case"]), _number(c["omega"]), _number(c["H"]), _number(c.get("restitution")),
            _pm(c.get("theta_deg"), c.get("theta_err_deg")),
            _pm(c.get("gamma0"), c.get("gamma0_err")), _pm(c.get("slope"), c.get("slope_err")),
            _pm(c.get("lam"), c.get("lam_err")), _pm(c.get("R"), c.get("R_err")),
            _pm(c.get("R_shared"), c.get("R_shared_err")), _number(c.get("R_eq17_shared"), 3), _number(c.get("chi2_red"), 3),
            html.escape(c["status"]),
        ])
    header = ["case", "&Omega;", "H", "e", "&theta; (deg)", "&gamma;&#775;<sub>0</sub>", "layer slope", "&lambda;",
              "R (own fit)", "R (shared fit)", "R (Eq. 17)", "&chi;&sup2;/dof", "own fit"]
    body += "<br>" + _table(case_rows, header, caption="Cases")
    body += ("<p>Own fit: Eq. 11 fitted to the case's bed-frame velocity alone. Layer slope: the straight-line fit "
             "of the flowing layer (the linear regime), which the verdicts on &gamma;&#775;<sub>0</sub> use; e: the "
             "restitution. Shared fit: &gamma;&#775;<sub>0</sub> and "
             "&lambda; common to every case, one R per case (the paper's Fig. 2b procedure). R (Eq. 17): "
             "H (4&Omega; / 3&gamma;&#775;<sub>0</sub>)<sup>1/2</sup> with the shared &gamma;&#775;<sub>0</sub>. "
             "Errors are one standard error, widened by the Birge ratio.</p>")
    _write_html(output, "Campaign parameters", body)


def cost_table_html(table: pd.DataFrame, output) -> None:
    """CPU and wall seconds per rule (totals) and per job, from the benchmark files."""
    totals = table.groupby("rule", sort=False)[["cpu_s", "wall_s"]].sum().reset_index()
    total_rows = [[html.escape(r.rule), f"{r.cpu_s:.1f}", f"{r.wall_s:.1f}"] for r in totals.itertuples()]
    total_rows.append(["<b>all</b>", f"<b>{totals.cpu_s.sum():.1f}</b>", f"<b>{totals.wall_s.sum():.1f}</b>"])
    body = _table(total_rows, ["rule", "CPU s", "wall s"], caption="Cost per rule, summed over cases")
    job_rows = [[html.escape(r.rule), html.escape(r.case), f"{r.cpu_s:.1f}", f"{r.wall_s:.1f}", _number(r.max_rss_mb, 4)]
                for r in table.itertuples()]
    body += "<br>" + _table(job_rows, ["rule", "case", "CPU s", "wall s", "max RSS (MB)"], caption="Cost per job")
    body += ("<p>From Snakemake's benchmark files: CPU time of the job and its child processes (LIGGGHTS' MPI ranks "
             "included), and wall time. A resumed LIGGGHTS run counts only its last attempt.</p>")
    _write_html(output, "Cost", body)


# --- checking the report in a browser -----------------------------------------------------------

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)
"""Headless Chromium as root on a machine without network: the background-networking flags keep it quiet."""

_CLICK_JS = r"""
window.__drumflow = {
  clickText(text) {
    const hits = [...document.querySelectorAll('nav a, nav li, nav span')].filter(e => e.textContent.trim() === text);
    if (!hits.length) return false;
    (hits[hits.length - 1].closest('a') || hits[hits.length - 1]).click();
    return true;
  },
  clickRow(text) {
    const cell = [...document.querySelectorAll('td')].find(e => e.textContent.trim() === text);
    if (!cell) return false;
    const link = cell.closest('tr').querySelector('a');
    if (!link) return false;
    link.click();
    return true;
  },
  home() {
    const link = document.querySelector('nav ol li a');
    if (link) link.click();
    return !!link;
  },
  shown() {
    const images = [...document.images].filter(i => i.src.startsWith('data:image/') && i.naturalWidth > 200)
      .map(i => [i.naturalWidth, i.naturalHeight]);
    const frames = [...document.querySelectorAll('iframe')].map(f => f.src.slice(0, 40));
    return {images, frames, text: document.body.innerText.slice(0, 4000)};
  },
};
true
"""


class ReportCheckError(DrumflowError):
    """The report did not show what it should, in the browser."""


class _DevTools:
    """A minimal Chrome DevTools Protocol client over ``--remote-debugging-pipe`` (no extra packages)."""

    def __init__(self, chromium: str, user_data_dir: Path, timeout: float = 60.0):
        import os
        import subprocess

        to_read, self._to_write = os.pipe()
        self._from_read, from_write = os.pipe()

        def wire():  # pragma: no cover - runs in the child
            os.dup2(to_read, 3)
            os.dup2(from_write, 4)

        self.process = subprocess.Popen(
            [chromium, *CHROMIUM_FLAGS, "--remote-debugging-pipe", f"--user-data-dir={user_data_dir}",
             "--window-size=1400,1000", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=wire, pass_fds=(3, 4), close_fds=True)
        os.close(to_read)
        os.close(from_write)
        self.timeout = timeout
        self._buffer = b""
        self._next = 0
        self.session = None

    def call(self, method: str, session: bool = True, **params):
        import os
        import select
        import time

        self._next += 1
        message = {"id": self._next, "method": method, "params": params}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self._to_write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._next:
                    if "error" in reply:
                        raise ReportCheckError(f"Chromium: {method}: {reply['error'].get('message')}")
                    return reply.get("result", {})
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_read], [], [], left)[0]:
                raise ReportCheckError(f"Chromium did not answer {method} within {self.timeout:.0f} s")
            chunk = os.read(self._from_read, 1 << 20)
            if not chunk:
                raise ReportCheckError(f"Chromium closed the pipe during {method}")
            self._buffer += chunk

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise ReportCheckError(f"JavaScript error: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def screenshot(self, path: Path) -> None:
        import base64

        data = self.call("Page.captureScreenshot", format="png")["data"]
        with atomic_open(path, "wb") as handle:
            handle.write(base64.b64decode(data))

    def close(self) -> None:
        import os

        try:
            self.call("Browser.close", session=False)
        except ReportCheckError:
            pass
        try:
            self.process.wait(timeout=10)
        except Exception:  # noqa: BLE001 - make sure it is gone
            self.process.kill()
            self.process.wait()
        os.close(self._to_write)
        os.close(self._from_read)


def check_report(report_html, screenshot_dir, *, case: str, chromium: str = "chromium") -> dict:
    """Open a Snakemake report in headless Chromium as a reader would, and screenshot what it shows.

    The check opens the report, then the ``Cases`` category, the case `case`
    and its velocity profile, then the ``Campaign`` category and its parameter
    table and theta figure, saving a screenshot of each view as
    ``report-<view>.png`` in `screenshot_dir`.

    Returns
    -------
    dict
        What each view showed: embedded images (natural sizes), frames and text.

    Raises
    ------
    ReportCheckError
        If a menu entry is missing or a view shows no figure or table.
    """
    import shutil
    import tempfile
    import time

    if not Path(report_html).is_file():
        raise ReportCheckError(f"{report_html}: no such report (make one with snakemake --report)")
    exe = shutil.which(chromium)
    if exe is None:
        raise ReportCheckError(f"{chromium} is not on PATH (Debian: apt-get install chromium)")
    url = Path(report_html).resolve().as_uri()
    screenshot_dir = Path(screenshot_dir)
    seen = {}
    with tempfile.TemporaryDirectory(prefix="drumflow-chromium-") as profile:
        tools = _DevTools(exe, Path(profile))
        try:
            target = tools.call("Target.createTarget", session=False, url="about:blank")["targetId"]
            tools.session = tools.call("Target.attachToTarget", session=False, targetId=target, flatten=True)["sessionId"]
            tools.call("Emulation.setDeviceMetricsOverride", width=1400, height=1000, deviceScaleFactor=1, mobile=False)
            tools.call("Page.navigate", url=url)

            def wait_for(expression: str, what: str, seconds: float = 30.0):
                deadline = time.monotonic() + seconds
                while time.monotonic() < deadline:
                    if tools.evaluate(expression):
                        return
                    time.sleep(0.2)
                raise ReportCheckError(f"{report_html}: {what} did not appear within {seconds:.0f} s")

            wait_for("!!document.querySelector('#app nav') && document.body.textContent.includes('Results')", "the menu")
            tools.evaluate(_CLICK_JS)
            tools.screenshot(screenshot_dir / "report-landing.png")
            seen["landing"] = tools.evaluate("__drumflow.shown()")
            steps = [
                ("case", ["Cases", case], "velocity profile", "images"),
                ("case-diagnostics", ["Cases", case], "diagnostics", "frames"),
                ("campaign-verdicts", ["Campaign"], "verdicts on the model's claims", "frames"),
                ("campaign-parameters", ["Campaign"], "fitted parameters", "frames"),
                ("campaign-theta", ["Campaign"], "theta against Omega (Eq. 14)", "images"),
                ("campaign-cost", ["Campaign"], "CPU seconds per rule", "frames"),
            ]
            for view, menu, row, kind in steps:
                tools.evaluate("__drumflow.home()")
                for entry in menu:
                    if not tools.evaluate(f"__drumflow.clickText({json.dumps(entry)})"):
                        raise ReportCheckError(f"{report_html}: no menu entry {entry!r}")
                    time.sleep(0.3)
                wait_for(f"!!__drumflow.clickRow({json.dumps(row)})", f"the result {row!r} under {' > '.join(menu)}")
                check = ("__drumflow.shown().images.length > 0" if kind == "images"
                         else "__drumflow.shown().frames.some(f => f.startsWith('data:text/html'))")
                wait_for(check, f"the {kind} of {row!r}")
                time.sleep(0.5)  # let the view paint before the screenshot
                tools.screenshot(screenshot_dir / f"report-{view}.png")
                seen[view] = tools.evaluate("__drumflow.shown()")
        finally:
            tools.close()
    return seen


def _main(argv=None) -> int:
    parser = ArgumentParser(prog="python -m drumflow.report", description="Check a report in headless Chromium.")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="open the report, click through it and keep screenshots")
    check.add_argument("report", type=Path)
    check.add_argument("--case", required=True, help="the case whose figures to open")
    check.add_argument("--screenshots", type=Path, default=Path("results"), metavar="DIR")
    args = parser.parse_args(argv)
    seen = check_report(args.report, args.screenshots, case=args.case)
    for view, shown in seen.items():
        print(f"{view}: {len(shown['images'])} figure(s), {len(shown['frames'])} table frame(s)")
    print(f"screenshots: {args.screenshots}/report-*.png")
    return 0


def main(argv=None) -> int:
    """``python -m drumflow.report check REPORT.html --case CASE --screenshots DIR``.

    A report that does not show what it should is one line on stderr and exit 2.
    """
    return run_cli(_main, argv)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
