"""Bonamy-Mills against local mu(I) and non-local fluidity, and the end walls' share, on profiles with stress.

Reads a campaign table in the ``judge`` input format of ``python -m drumflow
judge`` (one row per case: ``case``, ``profiles`` -- a profile CSV relative
to the table, with its JSON sidecar beside it -- ``omega`` and ``H``; an
optional ``noise_floor`` overrides the sidecar's). The profiles must carry
the stress columns of ``postproc.stress.write_stress_profile``, so that
profiles from another DEM code can be ranked too.

Writes into OUTDIR:

``comparison.csv``
    One row per case and model, with exactly the columns ``case, model,
    n_params, chi2_red, aic, bic, creep_residual``.
``comparison_detail.csv``
    The same with chi^2, its p-value, n_points, the layer residual, the
    rows in creep and layer, and the fitted parameters.
``taberlet.csv``
    Per case and depth: theta, the friction the grains carry (tau / s_zz),
    the end walls' share of the downhill load, the measured effective wall
    friction and what the narrow-channel relation of Taberlet et al. (2003)
    says with it, at the base of the Bonamy-Mills layer and below.
``rivals_profiles.png``
    Per case the velocity relative to the bed on a log scale with the three
    fitted models.
``mu_of_I.png``
    mu against I for every case and depth with a resolved stress, with each
    case's fitted local mu(I).
``wall_share.png``
    The end walls' share of the downhill load against depth.

Usage::

    .venv/bin/python benchmarks/rivals.py benchmarks/results/rivals/campaign.csv -o benchmarks/results/rivals
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drumflow_base.cli import ArgumentParser, run_cli  # noqa: E402
from drumflow_base.errors import DrumflowError  # noqa: E402
from drumflow_base.io import atomic_open  # noqa: E402
from drumflow_base.profile_table import read_profile_table  # noqa: E402
from model.rivals import (  # noqa: E402
    MODELS,
    compare_profile_file,
    local_rheology_velocity,
    mu_of_inertial_number,
    nonlocal_fluidity_velocity,
)

COMPARISON_COLUMNS = ("case", "model", "n_params", "chi2_red", "aic", "bic", "creep_residual")
LABELS = {"bonamy_mills": "Bonamy-Mills (Eq. 11)", "local_mu_I": "local mu(I)",
          "nonlocal_fluidity": "non-local fluidity"}
COLOURS = {"bonamy_mills": "tab:blue", "local_mu_I": "tab:red", "nonlocal_fluidity": "tab:green"}


class CampaignTableError(DrumflowError):
    """A campaign table that cannot be read as the judge input format."""


def read_campaign(path: Path) -> list[dict]:
    """The rows of a judge-format campaign table, with the profile paths resolved."""
    if not path.is_file():
        raise CampaignTableError(f"{path}: no such campaign table")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise CampaignTableError(f"{path}: no cases")
    for need in ("case", "profiles", "omega", "H"):
        if need not in rows[0]:
            raise CampaignTableError(f"{path}: missing column {need!r} (found: {', '.join(rows[0])})")
    cases = []
    for line, row in enumerate(rows, start=2):
        try:
            omega, H = float(row["omega"]), float(row["H"])
            floor = float(row["noise_floor"]) if row.get("noise_floor") not in (None, "") else None
        except ValueError as exc:
            raise CampaignTableError(f"{path}: line {line}: {exc}") from None
        cases.append({"case": row["case"], "profiles": (path.parent / row["profiles"]).resolve(), "omega": omega,
                      "H": H, "noise_floor": floor})
    return cases


def taberlet_rows(case: str, csv_path: Path, R: float, wall_friction: float | None) -> list[dict]:
    """The narrow-channel decomposition of tan(theta) at the layer base and below."""
    names = ("shear_stress", "normal_stress", "wall_share", "wall_share_err", "wall_shear_traction",
             "wall_pressure", "weight_downhill", "wall_load_downhill", "mu", "stress_resolved")
    table = read_profile_table(csv_path, names, require_sidecar=True)
    theta = math.radians(table.sidecar["theta_deg"])
    gap = table.sidecar["drum_thickness"]
    z = table["z"]
    out = []
    for depth in sorted({round(R * 2) / 2, 2.0, 4.0, 6.0, 8.0}):
        k = int(np.argmin(np.abs(z + depth)))
        if abs(z[k] + depth) > 0.3:
            continue
        above = (z >= z[k]) & (z <= 0.0) & (table["stress_resolved"] > 0.5) & (table["wall_pressure"] > 0)
        # Effective wall friction over the layer above: the walls' shear traction over their normal stress.
        mu_wall = float(np.sum(-table["wall_shear_traction"][above]) / np.sum(table["wall_pressure"][above]))
        mu_grains = float(table["shear_stress"][k] / table["normal_stress"][k])
        share = float(table["wall_share"][k])
        out.append({
            "case": case, "depth": float(-z[k]), "layer_base": abs(float(-z[k]) - R) < 0.3,
            "theta_deg": math.degrees(theta), "tan_theta": math.tan(theta),
            "mu_grains": mu_grains, "phi_grains_deg": math.degrees(math.atan(mu_grains)),
            "wall_share": share, "wall_share_err": float(table["wall_share_err"][k]),
            "wall_term_measured": math.tan(theta) * share,
            "mu_wall_effective": mu_wall,
            "wall_term_taberlet_effective": mu_wall * float(-z[k]) / gap,
            "wall_term_taberlet_coulomb": None if wall_friction is None else wall_friction * float(-z[k]) / gap,
            # tan(theta) = mu_grains + tan(theta) share if s_zz = cos(theta) N and the balance closes.
            "tan_theta_rebuilt": mu_grains + math.tan(theta) * share,
        })
    return out


def figures(outdir: Path, results: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results)
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 4.6), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        r = results[name]["comparison"]
        z, v, err = r["z_fit"], r["v_fit"], r["v_err_fit"]
        ax.errorbar(v, z, xerr=err, fmt="o", ms=3, color="k", label="DEM, v relative to the bed")
        fine = np.linspace(z.min(), 0.0, 300)
        bm = r["fits"]["bonamy_mills"]
        ax.plot(bm.velocity(fine), fine, color=COLOURS["bonamy_mills"], label=LABELS["bonamy_mills"])
        for model in ("local_mu_I", "nonlocal_fluidity"):
            fit = r["fits"][model]
            domain = r["z"] <= 0.0
            p = fit.parameters
            if model == "local_mu_I":
                vm = local_rheology_velocity(r["z"][domain], r["mu"][domain], r["pressure"][domain], **p)
            else:
                vm = nonlocal_fluidity_velocity(r["z"][domain], r["mu"][domain], r["pressure"][domain], **p)
            ax.plot(np.clip(vm, 1e-7, None), r["z"][domain], color=COLOURS[model], label=LABELS[model])
        ax.axhline(r["layer_base"], color="0.6", lw=0.8, ls="--")
        ax.set_ylim(float(z.min()) - 1.0, 0.5)
        ax.set_xscale("log")
        ax.set_xlim(max(1e-5, 0.3 * float(np.min(v[v > 0]))), 2.0 * float(v.max()))
        ax.set_title(f"{name} (theta {results[name]['theta_deg']:.1f} deg)")
        ax.set_xlabel("v (sqrt(g d))")
        scores = {s.model: s for s in r["scores"]}
        ax.text(0.98, 0.02, "\n".join(f"{LABELS[m]}: AIC {scores[m].aic:.0f}, creep {scores[m].creep_residual:.1f}"
                                      for m in MODELS), transform=ax.transAxes, fontsize=7, va="bottom", ha="right")
    axes[0][0].set_ylabel("z (d)")
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(outdir / "rivals_profiles.png", dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    for k, name in enumerate(names):
        table = read_profile_table(results[name]["profiles"], ("mu", "mu_err", "inertial_number",
                                                               "inertial_number_err", "stress_resolved"))
        ok = (table["stress_resolved"] > 0.5) & (table["inertial_number"] > 0) & (table["z"] <= 0)
        colour = f"C{k}"
        ax.errorbar(table["inertial_number"][ok], table["mu"][ok], xerr=table["inertial_number_err"][ok],
                    yerr=table["mu_err"][ok], fmt="o", ms=3, color=colour, alpha=0.8, label=name)
        p = results[name]["comparison"]["fits"]["local_mu_I"].parameters
        grid = np.geomspace(1e-6, 3.0, 200)
        ax.plot(grid, mu_of_inertial_number(grid, **p), color=colour, lw=1.0, ls="--")
    ax.set_xscale("log")
    ax.set_xlabel("I = gamma_dot d / sqrt(P / rho_p)")
    ax.set_ylabel("mu = tau / P")
    ax.set_title("mu against I, every case and depth (dashed: fitted local mu(I))")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(outdir / "mu_of_I.png", dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.0, 4.6))
    for k, name in enumerate(names):
        table = read_profile_table(results[name]["profiles"], ("wall_share", "wall_share_err", "weight_downhill"))
        ok = (table["z"] < -0.5) & (table["weight_downhill"] > 0) & (table["z"] > table["z"].min() + 2.5)
        ax.errorbar(table["wall_share"][ok], table["z"][ok], xerr=table["wall_share_err"][ok], fmt="o-", ms=3,
                    color=f"C{k}", label=f"{name} (theta {results[name]['theta_deg']:.1f} deg)")
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("end walls' share of the downhill weight above z")
    ax.set_ylabel("z (d)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(outdir / "wall_share.png", dpi=130)
    plt.close(fig)


def _format(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return json.dumps({k: (round(v, 6) if isinstance(v, float) else v) for k, v in value.items()})
    return value


def write_csv(path: Path, rows: list[dict], columns) -> None:
    with atomic_open(path) as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _format(v) for k, v in row.items()})


def main(argv=None) -> int:
    parser = ArgumentParser(prog="benchmarks/rivals.py", description=__doc__.splitlines()[0])
    parser.add_argument("campaign", type=Path, help="campaign CSV in the judge input format")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    parser.add_argument("--smoothing", type=float, default=2.0, help="running mean of the stress (d), default 2")
    args = parser.parse_args(argv)
    cases = read_campaign(args.campaign)
    results, comparison, detail, taberlet = {}, [], [], []
    for case in cases:
        r = compare_profile_file(case["profiles"], noise_floor=case["noise_floor"], smoothing=args.smoothing)
        sidecar = json.loads(case["profiles"].with_suffix(".json").read_text())
        wall_friction = sidecar.get("stress", {}).get("coulomb_limit", {}).get("wall")
        results[case["case"]] = {"comparison": r, "profiles": case["profiles"], "theta_deg": sidecar["theta_deg"]}
        for s in r["scores"]:
            comparison.append({"case": case["case"], **s.to_dict()})
            detail.append({"case": case["case"], **s.to_dict(), "layer_base": r["layer_base"]})
        taberlet += taberlet_rows(case["case"], case["profiles"], r["fits"]["bonamy_mills"].R, wall_friction)
    args.output.mkdir(parents=True, exist_ok=True)
    write_csv(args.output / "comparison.csv", comparison, COMPARISON_COLUMNS)
    write_csv(args.output / "comparison_detail.csv", detail,
              ("case", "model", "n_params", "n_points", "chi2", "chi2_red", "p_value", "aic", "bic",
               "creep_residual", "layer_residual", "creep_rows", "layer_rows", "layer_base", "parameters"))
    write_csv(args.output / "taberlet.csv", taberlet, list(taberlet[0]))
    figures(args.output, results)
    for row in comparison:
        print(", ".join(f"{k}={_format(row[k])}" for k in COMPARISON_COLUMNS))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
