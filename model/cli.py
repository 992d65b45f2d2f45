"""The command line of the model package: ``python -m model fit`` and ``paper-figure``.

``fit`` writes the fit record of :func:`model.profile_fit.fit_profile_file`,
the same record the workflow's ``fit_profile`` rule writes; ``paper-figure``
redraws the theory curves of the paper's Fig. 2. Bad input (a malformed
profile, a bad flag, an output that cannot be written: a path under a
regular file, a full disk) is one line on stderr with exit status 2 (see
:mod:`drumflow_base.cli`), and nothing is written then; a profile that reads
but cannot be fitted (too few rows resolve it) writes its record with
``status: failed`` and exits with 1.
"""

import argparse
import math
import sys

import numpy as np

from drumflow_base.io import atomic_open, check_output_path, write_json
from model.equations import flow_angle, flowing_layer_thickness, velocity_profile
from model.errors import ParameterError, UsageError
from model.paper import PAPER, PAPER_OMEGAS
from model.profile_fit import DEFAULT_WALL_MARGIN, fit_profile_file

FRAME_HELP = (
    "velocity frame to fit (default: bed). 'bed' fits velocity_rel, the lab velocity minus the measured "
    "rigid rotation of the bed, with Eq. 11: the rotation is measured rather than modelled, and removing it "
    "exposes the exponential creep over its decades. 'lab' fits the lab velocity with Eq. 16, whose rotation "
    "term -omega (z^2 + H^2)/(2H) is the paper's first-order closure; it makes v negative deep in the bed, "
    "where it swamps the creep, and needs --omega and --H."
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one-line project errors (exit 2 via run_cli)."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def build_parser():
    """The ``python -m model`` argument parser."""
    parser = _Parser(prog="python -m model", description="Fit the Bonamy-Mills model to depth profiles, or redraw the paper's Fig. 2.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{fit,paper-figure}")

    fit = sub.add_parser("fit", help="fit gamma0, lam and R to a profile CSV and write FIT.json")
    fit.add_argument("profiles", metavar="PROFILES.csv", help="profile CSV from postproc (z, velocity, velocity_err, ..., velocity_rel, velocity_rel_err)")
    fit.add_argument("--omega", type=_positive, help="drum rotation rate in sqrt(g/d) (default: 'omega' of the sidecar PROFILES.json)")
    fit.add_argument("--H", type=_positive, help="drum radius in grain diameters (default: 'drum_radius' of the sidecar)")
    fit.add_argument("--form", choices=("asymptotic", "full"), default="asymptotic", help="profile form (default: asymptotic, the paper's Eqs. 11/16)")
    fit.add_argument("--frame", choices=("bed", "lab"), default="bed", help=FRAME_HELP)
    fit.add_argument("--wall-margin", type=_depth, default=DEFAULT_WALL_MARGIN, metavar="D",
                     help=f"depth (d) above the deepest row left out of the fit: the grains there slip on the drum wall"
                          f" (default: {DEFAULT_WALL_MARGIN:g}, as the workflow's fit.wall_margin)")
    fit.add_argument("--noise-floor", type=_velocity_floor, metavar="V",
                     help="velocity (sqrt(g d)) below which the creep is not resolved; the fit stops at the first"
                          " depth where v falls to 3 floors (default: 'noise_floor' of the sidecar; 0 keeps every row)")
    fit.add_argument("-o", "--output", required=True, metavar="FIT.json", help="output JSON, written atomically")
    fit.set_defaults(handler=_run_fit)

    fig = sub.add_parser("paper-figure", help="redraw the theory curves of the paper's Fig. 2 from its published values")
    fig.add_argument("-o", "--output", required=True, metavar="FIG.png", help="output PNG, written atomically")
    fig.add_argument("--omega", type=float, nargs="+", default=list(PAPER_OMEGAS), help=f"rotation rates in sqrt(g/d) (default: {' '.join(map(str, PAPER_OMEGAS))})")
    fig.add_argument("--form", choices=("asymptotic", "full"), default="asymptotic", help="profile form (default: asymptotic, as in the paper)")
    fig.set_defaults(handler=_run_paper_figure)
    return parser


def main(argv=None):
    """Entry point; see :func:`drumflow_base.cli.run_cli` for the error contract."""
    args = build_parser().parse_args(argv)
    return args.handler(args)


# --- fit ------------------------------------------------------------------------------------


def _finite(allowed: str, *, positive: bool):
    """An argparse type: a finite number, > 0 when `positive` else >= 0, `allowed` naming it in the message."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
            raise argparse.ArgumentTypeError(f"{text!r}: allowed: {allowed}")
        return value

    return parse


_velocity_floor = _finite("a finite velocity >= 0 (sqrt(g d)), 0 keeps every row", positive=False)
"""--noise-floor."""
_depth = _finite("a finite depth >= 0 (grain diameters)", positive=False)
"""--wall-margin."""
_positive = _finite("a finite number > 0", positive=True)
"""--omega and --H."""


def _run_fit(args):
    check_output_path(args.output)
    try:
        record = fit_profile_file(args.profiles, omega=args.omega, H=args.H, form=args.form, frame=args.frame,
                                  wall_margin=args.wall_margin, noise_floor=args.noise_floor)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    write_json(args.output, record)
    fit = record["fit"]
    if record["status"] == "failed":
        print(f"{args.profiles}: failed: {record['reason']} -> {args.output}")
        return 1
    if fit["gamma0"] is None:
        print(f"{args.profiles}: {record['status']}: {record['reason']} -> {args.output}")
    else:
        print(
            f"{args.profiles}: gamma0={fit['gamma0']:.4g}+-{fit['gamma0_err']:.2g} lam={fit['lam']:.4g}+-{fit['lam_err']:.2g} "
            f"R={fit['R']:.4g}+-{fit['R_err']:.2g} chi2_red={fit['chi2_red']:.3g} status={record['status']} -> {args.output}"
        )
    return 0


# --- paper figure ---------------------------------------------------------------------------


def paper_figure_values(omegas, form="asymptotic"):
    """R (Eq. 17) and theta (Eq. 14) for each rotation rate, from the paper's published values."""
    phi_M = math.radians(PAPER["phi_M_deg"])
    rows = []
    for omega in omegas:
        if not (isinstance(omega, float) and math.isfinite(omega) and omega > 0.0):
            msg = f"omega={omega!r} must be > 0 (sqrt(g/d))"
            raise ParameterError(msg)
        R = flowing_layer_thickness(H=PAPER["H"], omega=omega, gamma0=PAPER["gamma0"], lam=PAPER["lam"], form=form)
        theta = flow_angle(omega, phi_M=phi_M, p=PAPER["p"])
        rows.append({"omega": omega, "R": R, "theta": theta, "theta_deg": math.degrees(theta)})
    return rows


def _run_paper_figure(args):
    import matplotlib
    from matplotlib.figure import Figure

    check_output_path(args.output)
    rows = paper_figure_values(args.omega, args.form)
    g0, lam, H, p = PAPER["gamma0"], PAPER["lam"], PAPER["H"], PAPER["p"]
    phi_M = math.radians(PAPER["phi_M_deg"])

    fig = Figure(figsize=(13.5, 4.2), layout="constrained")
    ax_a, ax_b, ax_c = fig.subplots(1, 3)
    w = np.linspace(0.0, 1.15 * max(args.omega), 200)
    ax_a.plot(w, flow_angle(w, phi_M=phi_M, p=p), color="k", lw=1.5, label=rf"Eq. 14, $p$={p:g}, $\Phi_M$={PAPER['phi_M_deg']:g}$^\circ$")
    R_top = max(r["R"] for r in rows)
    z = np.linspace(-max(15.0, 3.0 * R_top), 0.0, 600)  # lab frame: the flowing layer and the bed below it
    z_deep = np.linspace(-(R_top + 14.0 * lam), 0.0, 800)  # creep down to ~1e-5
    colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(rows)))
    for row, color in zip(rows, colors, strict=True):
        ax_a.plot(row["omega"], row["theta"], "o", color=color)
        label = rf"$\Omega$={row['omega']:g}, $R$={row['R']:.2f}"
        v = velocity_profile(z, gamma0=g0, lam=lam, R=row["R"], omega=row["omega"], H=H, form=args.form)
        ax_b.plot(v, z, color=color, label=label)
        shear = velocity_profile(z_deep, gamma0=g0, lam=lam, R=row["R"], form=args.form)
        ax_c.semilogx(shear, z_deep, color=color, label=label)
        ax_c.axhline(-row["R"], color=color, lw=0.6, ls=":")
    ax_a.set(xlabel=r"$\Omega$ (units of $\sqrt{g/d}$)", ylabel=r"$\theta$ (rad)", title="(a) flow angle, Eq. 14")
    ax_a.legend(loc="upper left", fontsize=8)
    ax_b.axvline(0.0, color="0.6", lw=0.6)
    ax_b.set(xlabel=r"$v_x$ (units of $\sqrt{g d}$)", ylabel=r"$z$ (units of $d$)", title="(b) velocity in the lab frame, Eq. 16")
    ax_b.legend(loc="lower right", fontsize=8)
    ax_c.set(xlabel=r"$v_x + \Omega (z^2 + H^2)/2H$ (log scale)", ylabel=r"$z$ (units of $d$)", title="(c) shear part, Eq. 11: linear layer and creep")
    ax_c.set_xlim(1e-5, None)
    ax_c.set_ylim(-(R_top + 0.5 * lam * math.log(0.5 * g0 * lam / 1e-5)) - 2.0, 1.0)
    fig.suptitle(
        rf"Bonamy & Mills Fig. 2 theory: $\dot\gamma_0$={g0:g}, $\lambda$={lam:g}, $H$={H:g}, $R$ from Eq. 17"
        + (" (full form)" if args.form == "full" else ""),
        fontsize=11,
    )
    with atomic_open(args.output, "wb") as handle:
        fig.savefig(handle, format="png", dpi=130)

    print(f"Fig. 2 theory curves: p={p:g}, Phi_M={PAPER['phi_M_deg']:g} deg, gamma0={g0:g}, lam={lam:g}, H={H:g}, R from Eq. 17 ({args.form})")
    print(f"{'omega':>10} {'R':>10} {'theta_rad':>10} {'theta_deg':>10}")
    for row in rows:
        print(f"{row['omega']:>10.4g} {row['R']:>10.4f} {row['theta']:>10.5f} {row['theta_deg']:>10.3f}")
    print(f"-> {args.output}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from drumflow_base.cli import run_cli

    sys.exit(run_cli(main))
