"""What a cheaper DEM run costs in accuracy: time step, grain stiffness and the run-to-run scatter.

Reads the campaign of ``benchmarks/accuracy_tradeoff.yaml`` (the default drum
at Omega = 0.02 with the time step at 0.03-0.18 of the Rayleigh time, grains
ten times stiffer, and three seeds of the deck's own settings) and writes,
per case,

* the cost: LIGGGHTS steps, wall seconds and core-seconds;
* what the model is fitted to: the flowing layer's slope (gamma0), the flow
  angle theta, the creep's decay length and the decades it spans, the noise
  floor, the wall slip and the fill;
* ``*_shift``: each quantity's distance from the mean of the three seeds of
  the deck's settings, in units of the standard deviation of the three
  seeds and the case's own error added in quadrature. A shift below about 2
  is within what another seed would give.

Results: ``benchmarks/results/accuracy_tradeoff.csv`` and ``.png``.

Usage::

    .venv/bin/snakemake --cores 2 --configfile benchmarks/accuracy_tradeoff.yaml \\
        --directory /tmp/tradeoff -s Snakefile
    .venv/bin/python benchmarks/accuracy_tradeoff.py /tmp/tradeoff
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REFERENCE = "tradeoff_dt_timestep_fraction0.06"
"""The deck's own settings (seed 1); the replicas add seeds 2 and 3."""
REPLICAS = (REFERENCE, "tradeoff_replica_seed2", "tradeoff_replica_seed3")
QUANTITIES = {
    "slope": ("slope_err", r"layer slope $\dot\gamma_0$ ($\sqrt{g/d}$)"),
    "theta_deg": ("theta_err_deg", r"flow angle $\theta$ (deg)"),
    "decay_length": ("decay_length_err", "creep decay length (d)"),
}


def collect(workdir: Path) -> pd.DataFrame:
    """One row per case of the campaign under `workdir`: cost, fitted quantities and run checks."""
    campaign = json.loads((workdir / "results" / "judge_campaign" / "tradeoff" / "campaign.json").read_text())
    rows = []
    for case in campaign["cases"]:
        name = case["case"]
        diagnostics = json.loads((workdir / "results" / "run_liggghts" / name / "diagnostics.json").read_text())
        sidecar = json.loads((workdir / "results" / "coarse_grain_profiles" / name / "profiles.json").read_text())
        scene = json.loads((workdir / "results" / "render_deck" / name / "scene.json").read_text())
        rows.append({
            "case": name,
            "timestep_fraction": diagnostics["timestep_fraction_rayleigh"],
            "timestep_fraction_hertz": diagnostics["timestep_fraction_hertz"],
            "youngs_modulus_pa": scene["scene"]["grains"]["youngs_modulus_pa"],
            "seed": scene["scene"]["seed"],
            "steps": diagnostics["steps_total"],
            "wall_s": diagnostics["wall_time_s"],
            "core_s": diagnostics["wall_time_s"] * diagnostics["nprocs"],
            "particle_steps_per_second": diagnostics["particle_steps_per_second"],
            "slope": case["slope"], "slope_err": case["slope_err"],
            "theta_deg": case["theta_deg"], "theta_err_deg": case["theta_err_deg"],
            "decay_length": case["decay_length"], "decay_length_err": case["decay_length_err"],
            "creep_decades": case["creep_decades"],
            "noise_floor": sidecar["noise_floor"],
            "wall_slip_ratio": diagnostics["wall_slip_ratio"],
            "fill_fraction": diagnostics["fill_fraction"],
        })
    return pd.DataFrame(rows).set_index("case")


def add_shifts(table: pd.DataFrame) -> pd.DataFrame:
    """Each quantity's distance from the replicas' mean, in units of their scatter."""
    missing = [name for name in REPLICAS if name not in table.index]
    if missing:
        raise ValueError(f"no case {missing[0]}; run benchmarks/accuracy_tradeoff.yaml")
    replicas = table.loc[list(REPLICAS)]
    out = table.copy()
    for quantity, (error, _) in QUANTITIES.items():
        mean, scatter = replicas[quantity].mean(), replicas[quantity].std(ddof=1)
        out[f"{quantity}_replica_mean"] = mean
        out[f"{quantity}_replica_std"] = scatter
        out[f"{quantity}_shift"] = (table[quantity] - mean) / np.hypot(scatter, table[error])
    out["cost_ratio"] = table["core_s"] / table.loc[REFERENCE, "core_s"]
    return out


def plot(table: pd.DataFrame, output: Path) -> None:
    """Each fitted quantity against the LIGGGHTS core-seconds, with the seeds' band."""
    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(13, 4.2), constrained_layout=True)
    for ax, (quantity, (error, label)) in zip(axes, QUANTITIES.items(), strict=True):
        mean, scatter = table[f"{quantity}_replica_mean"].iloc[0], table[f"{quantity}_replica_std"].iloc[0]
        ax.axhspan(mean - scatter, mean + scatter, color="0.85", label="3 seeds of the deck: mean +- std")
        for kind, marker, colour in (("dt", "o", "C0"), ("replica", "s", "C2"), ("stiff", "D", "C3")):
            rows = table[table.index.str.startswith(f"tradeoff_{kind}_")]
            ax.errorbar(rows["core_s"], rows[quantity], yerr=rows[error], fmt=marker, color=colour,
                        label={"dt": "time step 0.03-0.18 Rayleigh", "replica": "seeds 2, 3",
                               "stiff": "E x 10"}[kind])
            if kind == "dt":
                for name, row in rows.iterrows():
                    ax.annotate(f"{row['timestep_fraction']:g}", (row["core_s"], row[quantity]),
                                textcoords="offset points", xytext=(5, 5), fontsize=8)
        ax.set(xlabel="LIGGGHTS core-seconds", ylabel=label)
    axes[0].legend(fontsize=8, loc="lower right")
    fig.suptitle("Default drum, Omega = 0.02: what a cheaper run changes (labels: time step / Rayleigh time)")
    fig.savefig(output, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("workdir", type=Path, help="the --directory the tradeoff campaign ran in")
    parser.add_argument("--output-dir", type=Path, default=ROOT / "benchmarks" / "results")
    args = parser.parse_args(argv)
    try:
        table = add_shifts(collect(args.workdir))
    except (OSError, KeyError, ValueError) as exc:
        print(f"error: {args.workdir}: not a finished tradeoff campaign ({exc})", file=sys.stderr)
        return 2
    args.output_dir.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.output_dir / "accuracy_tradeoff.csv", float_format="%.6g")
    plot(table, args.output_dir / "accuracy_tradeoff.png")
    columns = ["timestep_fraction", "youngs_modulus_pa", "seed", "core_s", "cost_ratio", "slope", "slope_shift",
               "theta_deg", "theta_deg_shift", "decay_length", "decay_length_shift", "creep_decades", "wall_slip_ratio"]
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table[columns].round(3).to_string())
    print(f"wrote {args.output_dir / 'accuracy_tradeoff.csv'} and .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
