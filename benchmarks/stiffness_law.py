"""What the DEM's creep and lambda would be at steel's stiffness, from the measured Young's-modulus sweep.

The scenes run at E = 5e6 Pa, 4.6 decades softer than the steel of the
paper's drum (2e11 Pa), because the time step scales as E^(-1/2)
(docs/tradeoff.md). The trade-off study measured the creep decay length and
lambda at E = 5e5, 5e6 (the reference), 5e7 and 5e8 Pa on the default drum
(``benchmarks/results/tradeoff.csv``, rows ``youngs_modulus_pa`` and
``reference``). This script fits two laws to each quantity against
x = log10(E / Pa), weighted by the measured errors:

* a power law, log q = a + k x (a straight line in log-log);
* a law that bends, log q = a + k x + c x^2 (one degree of freedom left);

gives each fit's chi^2 p-value with its real degrees of freedom, the
likelihood ratio of the bent law against the power law, and the prediction
at 2e11 Pa with its 95% interval (Birge-widened when the scatter exceeds the
errors), also as a ratio to the value at 5e6 Pa. The power law is the one
that extrapolates without a turning point; where the data prefer the bent
law, the power law's prediction is an upper bound on the lengthening.

Usage::

    .venv/bin/python benchmarks/stiffness_law.py [--table benchmarks/results/tradeoff.csv]
        [-o benchmarks/results/stiffness_law.json]
"""

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from drumflow_base.stats import birge_scale, chi2_pvalue, json_safe, weighted_polynomial

HERE = Path(__file__).resolve().parent
STEEL_PA = 2.0e11
"""Young's modulus of the paper's steel beads."""
SCENE_PA = 5.0e6
"""Young's modulus of every scene (dem_cases/scenes/default.yaml)."""
QUANTITIES = ("decay_length", "lam")


class LawError(Exception):
    """A table that cannot be fitted: the message names the file and what is wrong."""


def read_sweep(path: Path, quantity: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E (Pa), the quantity and its error, from the reference row and the Young's-modulus rows of `path`."""
    try:
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise LawError(f"{path}: cannot read the table ({exc.strerror})") from None
    points = []
    for row in rows:
        if row.get("knob") == "reference":
            modulus = SCENE_PA
        elif row.get("knob") == "youngs_modulus_pa":
            modulus = row.get("value")
        else:
            continue
        try:
            modulus, value, err = float(modulus), float(row[quantity]), float(row[f"{quantity}_err"])
        except (KeyError, TypeError, ValueError):
            raise LawError(f"{path}: row {row.get('knob')}={row.get('value')} has no number in {quantity} or"
                           f" {quantity}_err") from None
        if math.isfinite(value) and math.isfinite(err) and value > 0 and err > 0 and modulus > 0:
            points.append((modulus, value, err))
    if len(points) < 4:
        raise LawError(f"{path}: {len(points)} measured Young's moduli for {quantity}; at least 4 are needed")
    E, q, e = (np.array(column) for column in zip(*sorted(points)))
    return E, q, e


def fit_law(E, q, err, degree: int, at: float) -> dict:
    """Fit log q as a polynomial of `degree` in log10 E; the prediction at `at` Pa with its 95% interval."""
    x, y, sy = np.log10(E), np.log(q), err / q
    coef, cov, chi2, dof = weighted_polynomial(x, y, sy, degree)
    scale = birge_scale(chi2, dof) if dof > 0 else 1.0
    basis = np.array([math.log10(at) ** k for k in range(degree + 1)])
    mean = float(basis @ coef)
    sd = float(math.sqrt(basis @ cov @ basis)) * scale
    z = stats.norm.ppf(0.975)
    return {"degree": degree, "coefficients": coef.tolist(), "chi2": chi2, "dof": dof,
            "p_value": chi2_pvalue(chi2, dof), "birge_scale": scale,
            "prediction": math.exp(mean), "ci95": [math.exp(mean - z * sd), math.exp(mean + z * sd)]}


def stiffness_law(path: Path, quantity: str, at: float = STEEL_PA) -> dict:
    """Both laws for one quantity, their likelihood ratio and their predictions at `at` Pa."""
    E, q, err = read_sweep(path, quantity)
    reference = float(q[np.argmin(np.abs(np.log(E / SCENE_PA)))])
    power, bent = fit_law(E, q, err, 1, at), fit_law(E, q, err, 2, at)
    for law in (power, bent):
        law["ratio_to_scene"] = law["prediction"] / reference
        law["ratio_ci95"] = [v / reference for v in law["ci95"]]
    drop = power["chi2"] - bent["chi2"]
    return {"quantity": quantity, "moduli_pa": E.tolist(), "values": q.tolist(), "errors": err.tolist(),
            "at_pa": at, "scene_pa": SCENE_PA, "value_at_scene": reference,
            "power_law": power, "bent_law": bent,
            "likelihood_ratio_bent_vs_power": math.exp(drop / 2.0),
            "likelihood_ratio_p_value": float(stats.chi2.sf(drop, 1))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", type=Path, default=HERE / "results" / "tradeoff.csv")
    parser.add_argument("-o", "--output", type=Path, default=None, help="JSON to write (default: print only)")
    args = parser.parse_args(argv)
    try:
        laws = {quantity: stiffness_law(args.table, quantity) for quantity in QUANTITIES}
    except LawError as exc:
        print(f"stiffness_law: {exc}", file=sys.stderr)
        return 2
    for quantity, law in laws.items():
        for name in ("power_law", "bent_law"):
            fit = law[name]
            lo, hi = fit["ratio_ci95"]
            print(f"{quantity} {name}: x{fit['ratio_to_scene']:.3f} [{lo:.3f}, {hi:.3f}] at {STEEL_PA:.0e} Pa"
                  f" against {SCENE_PA:.0e}; chi2 {fit['chi2']:.2f} on {fit['dof']} dof"
                  f" (p = {fit['p_value'] if fit['p_value'] is not None else float('nan'):.3g})")
        print(f"{quantity}: likelihood ratio, bent against power law, {law['likelihood_ratio_bent_vs_power']:.3g}"
              f" (p = {law['likelihood_ratio_p_value']:.3g})")
    if args.output is not None:
        args.output.write_text(json.dumps(json_safe(laws), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
