r"""The report's per-case figures and table.

Per case: the velocity profile on linear and log axes with the fitted model
and its two regimes shaded, the volume fraction and granular temperature, the
run's time series and a table of its diagnostics. Where the axes match, the
theory curves of the paper's Fig. 2 (its published gamma0 = 0.63,
lambda = 3.62) are drawn beside this project's fit.

Every function takes plain paths and writes one file atomically. Units: z and
R in grain diameters, velocities in sqrt(g d), Omega in sqrt(g/d),
temperature in g d.
"""

import html

import numpy as np
import pandas as pd

from drumflow.report._figures import PAPER_STYLE, new_figure, paper_profile, read_json, save_figure, shade_regimes
from drumflow.report.html import format_number, format_pm, html_table, write_page
from drumflow_base.run_record import read_diagnostics, read_scene
from model import velocity_profile

__all__ = ["diagnostics_table", "plot_diagnostics", "plot_fields", "plot_velocity_profile"]


def plot_velocity_profile(profiles_csv, fit_json, output, *, case: str = "") -> None:
    """The bed-frame velocity against depth, on linear and log axes, with the fitted Eq. 11.

    The flowing layer (-R < z < 0) and the creeping bed (z < -R) of the fit
    are shaded; the rows left out of the fit are drawn hollow; the dashed
    line is the paper's Fig. 2 profile (gamma0 = 0.63, lambda = 3.62) with R
    from Eq. 17 for this drum's H and Omega.
    """
    table = pd.read_csv(profiles_csv)
    record = read_json(fit_json)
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
    paper, paper_R = paper_profile(zz, record["H"], record["omega"])
    fig, axes = new_figure(1, 2, figsize=(11, 5.2), sharey=True)
    for ax, log in zip(axes, (False, True), strict=True):
        shade_regimes(ax, R, z.min())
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
    save_figure(fig, output)


def plot_fields(profiles_csv, fit_json, output, *, case: str = "") -> None:
    """Volume fraction nu and granular temperature T against depth, with the fitted R marked."""
    table = pd.read_csv(profiles_csv)
    record = read_json(fit_json)
    R = (record.get("fit") or {}).get("R")
    z = table["z"].to_numpy(float)
    fig, (ax_nu, ax_t) = new_figure(1, 2, figsize=(10, 5), sharey=True)
    shade_regimes(ax_nu, R, z.min())
    shade_regimes(ax_t, R, z.min())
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
    save_figure(fig, output)


def plot_diagnostics(diagnostics_json, sidecar_json, scene_json, output, *, case: str = "") -> None:
    """The run's time series (kinetic energy, theta, wall slip) with both steady windows shaded.

    Green: the averaging phase the scene asked for (the runner's scalars);
    orange: the steady window that the profiles were averaged over (MSER on
    the dumps). Time is counted from the first turning step.
    """
    diag = read_diagnostics(diagnostics_json, require=("series", "steady_window", "theta_deg")).data
    side = read_json(sidecar_json)
    scene = read_scene(scene_json, require=("steps", "timestep_si", "time_unit_si"))
    series = diag["series"]
    t = np.asarray(series["time"], float)
    to_time = scene.timestep_si / scene.time_unit_si
    fill = scene.steps.fill
    window = [(side["step_start"] - fill) * to_time, (side["step_end"] - fill) * to_time]
    fig, axes = new_figure(3, 1, figsize=(9, 7), sharex=True)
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
    save_figure(fig, output)


def diagnostics_table(diagnostics_json, sidecar_json, fit_json, output, *, case: str = "") -> None:
    """One HTML table of a case's checks: fill, wall slip, steady windows, time-step fractions and fit status."""
    diag = read_diagnostics(diagnostics_json).data
    side = read_json(sidecar_json)
    fit = read_json(fit_json)
    window = diag["steady_window"]
    rows = [
        ["grains", format_number(diag["atoms"]), "constant: " + str(diag.get("atoms_constant"))],
        ["fill fraction (measured / requested)", f"{diag['fill_fraction']:.3f} / {diag['fill_fraction_requested']:.3f}",
         f"settled before turning: {diag['fill_fraction_settled']:.3f}"],
        ["wall slip ratio", format_pm(diag["wall_slip_ratio"], diag["wall_slip_ratio_std"]),
         "mean tangential speed within 1 d of the wall / (&Omega; H); 1 = no slip"],
        ["bed rotation / drum rotation", format_number(1.0 - side["bed_lag"] if side.get("bed_lag") is not None else None),
         "from the rigid rotation of the deep grains"],
        ["theta, bed centroid (deg)", format_pm(diag["theta_deg"], diag["theta_std_deg"]), "runner, averaging phase"],
        ["theta, free surface (deg)", format_pm(side["theta_deg"], side["theta_err_deg"]), "postproc, steady window"],
        ["averaging phase (&radic;(d/g))", f"{window[0]:.1f} &ndash; {window[1]:.1f}", "time since the drum started"],
        ["steady window of the profiles", f"{side['frames_used']} of {side['frames_total']} frames",
         f"method {html.escape(str(side['window']['method']))}, {side['window']['n_blocks']} blocks"],
        ["time step / Rayleigh time", f"{diag['timestep_fraction_rayleigh']:.3f}", "bound 0.2 in practice"],
        ["time step / Hertz contact time", f"{diag['timestep_fraction_hertz']:.3f}", "at the impact speed"],
        ["noise floor of v (&radic;(g d))", format_number(side.get("noise_floor")), html.escape(str(side.get("noise_floor_from")))],
        ["particle-steps per second", f"{diag['particle_steps_per_second']:.3g}", f"on {diag['nprocs']} MPI rank(s)"],
        ["LIGGGHTS wall time (s)", f"{diag['wall_time_s']:.1f}", f"resumed from steps {diag['resumed_from'] or 'none'}"],
        ["profile fit", html.escape(fit["status"]), html.escape(str(fit.get("reason") or ""))],
    ]
    write_page(output, f"{case} diagnostics", html_table(rows, ["check", "value", "note"], caption=f"{html.escape(case)}: diagnostics"))
