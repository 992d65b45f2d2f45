"""The command line of the model package: ``python -m model fit`` and ``paper-figure``.

This module owns reading the profile CSV written by postproc (and its sidecar
JSON), the layout of FIT.json, and the redrawing of the paper's Fig. 2. Errors
in the input are reported in one line on stderr with exit status 2 (see
:mod:`drumflow_base.cli`); nothing is written then.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from drumflow_base.io import atomic_open, write_json
from drumflow_base.profile_table import PROFILE_COLUMNS
from model.equations import _drum_term, flow_angle, flowing_layer_thickness, velocity_profile
from model.errors import ModelError, ParameterError, ProfileFormatError, UsageError
from model.fitting import MIN_POINTS, fit_profile
from model.paper import PAPER, PAPER_OMEGAS
from model.regimes import resolved_depths

FRAME_COLUMNS = {"bed": ("velocity_rel", "velocity_rel_err"), "lab": ("velocity", "velocity_err")}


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
    fit.add_argument("--omega", type=float, help="drum rotation rate in sqrt(g/d) (default: 'omega' of the sidecar PROFILES.json)")
    fit.add_argument("--H", type=float, help="drum radius in grain diameters (default: 'drum_radius' of the sidecar)")
    fit.add_argument("--form", choices=("asymptotic", "full"), default="asymptotic", help="profile form (default: asymptotic, the paper's Eqs. 11/16)")
    fit.add_argument("--frame", choices=("bed", "lab"), default="bed", help=FRAME_HELP)
    fit.add_argument("--noise-floor", type=float, metavar="V",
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


# --- reading --------------------------------------------------------------------------------


def read_sidecar(csv_path):
    """The sidecar ``PROFILES.json`` beside ``PROFILES.csv`` as a dict, or None if absent."""
    path = Path(csv_path).with_suffix(".json")
    if not path.is_file():
        return None, None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        msg = f"{path}: not readable as JSON ({exc})"
        raise ProfileFormatError(msg) from None
    if not isinstance(data, dict):
        msg = f"{path}: expected a JSON object, got {type(data).__name__}"
        raise ProfileFormatError(msg)
    return data, path


def _sidecar_number(sidecar, path, key):
    if sidecar is None or sidecar.get(key) is None:
        return None
    value = sidecar[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        msg = f"{path}: key {key!r} must be a finite number, got {value!r}"
        raise ProfileFormatError(msg)
    return float(value)


def read_profile_csv(path, columns):
    """Read `columns` of a profile CSV as float64 arrays, checking every value.

    Raises
    ------
    ProfileFormatError
        Naming the file and the column (and line) at fault: missing file or
        column, non-numeric, NaN or inf values, too few rows, z > 0 or error
        bars <= 0.
    """
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        msg = f"{path}: no such file"
        raise ProfileFormatError(msg)
    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except pd.errors.EmptyDataError:
        msg = f"{path}: empty file; expected a header with the columns {', '.join(PROFILE_COLUMNS)}"
        raise ProfileFormatError(msg) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        msg = f"{path}: not a valid CSV ({first})"
        raise ProfileFormatError(msg) from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        msg = f"{path}: missing column {missing[0]!r} (found: {', '.join(map(str, table.columns))})"
        raise ProfileFormatError(msg)
    if len(table) < MIN_POINTS:
        msg = f"{path}: {len(table)} data row(s), a fit needs at least {MIN_POINTS}"
        raise ProfileFormatError(msg)
    out = {}
    for column in columns:
        text = table[column].astype(str).str.strip()
        values = np.empty(len(text))
        for i, item in enumerate(text):
            try:
                values[i] = float(item)
            except ValueError:
                shown = item if item else "(empty)"
                msg = f"{path}: column {column!r} has a non-numeric value {shown!r} on line {i + 2}"
                raise ProfileFormatError(msg) from None
            if not math.isfinite(values[i]):
                msg = f"{path}: column {column!r} has {item!r} on line {i + 2}; every value must be finite"
                raise ProfileFormatError(msg)
        out[column] = values
    # Rows above the free surface (z > 0: the saltating grains) lie outside
    # the model's domain and are left out of the fit, not refused.
    below = out["z"] <= 0.0
    if np.count_nonzero(below) < MIN_POINTS:
        msg = (f"{path}: {int(np.count_nonzero(below))} row(s) with z <= 0 below the free surface,"
               f" a fit needs at least {MIN_POINTS}")
        raise ProfileFormatError(msg)
    lines = np.flatnonzero(below) + 2
    out = {column: values[below] for column, values in out.items()}
    out["rows_above_surface"] = int(np.count_nonzero(~below))
    for column in columns:
        if column.endswith("_err") and not np.all(out[column] > 0.0):
            i = int(np.argmin(out[column]))
            msg = f"{path}: column {column!r} has {float(out[column][i])!r} on line {lines[i]}; error bars must be > 0"
            raise ProfileFormatError(msg)
    return out


# --- fit ------------------------------------------------------------------------------------


def _summary(fit, omega, H, sidecar):
    """Verdict-friendly comparison of the model fit with its model-free regimes."""
    exp, lin = fit.regimes.exponential, fit.regimes.linear
    if fit.degenerate:
        verdict = "degenerate"
    elif not fit.converged:
        verdict = "not converged"
    else:
        verdict = "fitted"
    out = {"verdict": verdict, "reason": fit.reason}
    model_decay = None if fit.lam is None else fit.lam / 2.0
    out["decay_length_model"] = model_decay
    out["decay_length_measured"] = None if exp is None else exp.decay_length
    out["decay_length_ratio"] = None if (exp is None or model_decay is None) else exp.decay_length / model_decay
    out["slope_model"] = fit.gamma0
    out["slope_measured"] = None if lin is None else lin.slope
    out["slope_ratio"] = None if (lin is None or not fit.gamma0) else lin.slope / fit.gamma0
    R17 = None
    if fit.gamma0 and omega and H:
        try:
            R17 = flowing_layer_thickness(H=H, omega=omega, gamma0=fit.gamma0)
        except ParameterError:
            R17 = None
    out["R_eq17"] = R17
    out["R_over_R_eq17"] = None if (R17 is None or fit.R is None) else fit.R / R17
    if sidecar is not None:
        for key in ("theta_deg", "theta_err_deg", "bed_omega"):
            if isinstance(sidecar.get(key), int | float) and not isinstance(sidecar.get(key), bool):
                out[key] = float(sidecar[key])
    return out


def _run_fit(args):
    sidecar, sidecar_path = read_sidecar(args.profiles)
    omega, omega_source = args.omega, "flag" if args.omega is not None else None
    if omega is None:
        omega = _sidecar_number(sidecar, sidecar_path, "omega")
        omega_source = "sidecar" if omega is not None else None
    H, H_source = args.H, "flag" if args.H is not None else None
    if H is None:
        H = _sidecar_number(sidecar, sidecar_path, "drum_radius")
        H_source = "sidecar" if H is not None else None
    if args.frame == "lab" and (omega is None or H is None):
        msg = "--frame lab needs --omega and --H (or 'omega' and 'drum_radius' in the sidecar JSON)"
        raise UsageError(msg)
    v_col, err_col = FRAME_COLUMNS[args.frame]
    data = read_profile_csv(args.profiles, ("z", v_col, err_col))
    floor, floor_source = args.noise_floor, "flag" if args.noise_floor is not None else None
    if floor is None:
        floor = _sidecar_number(sidecar, sidecar_path, "noise_floor")
        floor_source = "sidecar" if floor is not None else None
    rows_below_floor = 0
    if floor:
        if floor < 0.0:
            raise UsageError(f"--noise-floor {floor!r}: allowed: a velocity >= 0 (sqrt(g d))")
        y = data[v_col] - (_drum_term(data["z"], omega, H) if args.frame == "lab" else 0.0)
        keep = resolved_depths(data["z"], y, data[err_col], noise_floor=floor)
        rows_below_floor = int(np.count_nonzero(~keep))
        if np.count_nonzero(keep) < MIN_POINTS:
            msg = (f"{args.profiles}: only {int(np.count_nonzero(keep))} row(s) resolve the profile above the"
                   f" noise floor {floor:.3g}; a fit needs {MIN_POINTS} (lower --noise-floor, or 0 to keep all)")
            raise ProfileFormatError(msg)
        data = {key: (value[keep] if isinstance(value, np.ndarray) else value) for key, value in data.items()}
    try:
        if args.frame == "lab":
            fit = fit_profile(data["z"], data[v_col], data[err_col], omega=omega, H=H, form=args.form)
        else:
            # Eq. 11 needs no drum radius; the depth to the wall may exceed H when the
            # surface lies above the axis, which a bound z >= -H would refuse.
            fit = fit_profile(data["z"], data[v_col], data[err_col], form=args.form)
    except ModelError as exc:
        raise type(exc)(f"{args.profiles}: {exc}") from None
    equation = "Eq. 16" if args.frame == "lab" else "Eq. 11"
    result = {
        "input": str(args.profiles),
        "sidecar": None if sidecar_path is None else str(sidecar_path),
        "frame": args.frame,
        "form": args.form,
        "equation": equation + (" (full form)" if args.form == "full" else ""),
        "velocity_column": v_col,
        "rows_above_surface": data["rows_above_surface"],
        "noise_floor": floor,
        "noise_floor_source": floor_source,
        "rows_below_noise_floor": rows_below_floor,
        "z_fit_min": float(data["z"].min()),
        "omega": omega,
        "omega_source": omega_source,
        "H": H,
        "H_source": H_source,
    }
    fitted = fit.to_dict()
    for key in ("form", "omega", "H"):
        fitted.pop(key)
    result.update(fitted)
    result["summary"] = _summary(fit, omega, H, sidecar)
    write_json(args.output, result)
    if fit.gamma0 is None:
        print(f"{args.profiles}: degenerate: {fit.reason} -> {args.output}")
    else:
        print(
            f"{args.profiles}: gamma0={fit.gamma0:.4g}+-{fit.gamma0_err:.2g} lam={fit.lam:.4g}+-{fit.lam_err:.2g} "
            f"R={fit.R:.4g}+-{fit.R_err:.2g} chi2_red={fit.chi2_red:.3g} converged={fit.converged} -> {args.output}"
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
