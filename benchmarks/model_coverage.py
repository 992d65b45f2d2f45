"""Coverage of model.fit_profile's 1-sigma error bars on synthetic noisy profiles.

Each trial draws true (gamma0, lam, R) uniformly from the box the tests span,
draws a profile from the model with known Gaussian errors (3% relative plus a
1e-4 floor, bins 0.5 d apart, down to where the creep meets the floor), fits
it from the default start and records whether |estimate - truth| <= error.
The fraction should be about 0.683 for an honest error bar (0.954 for
2 sigma). The errors are reported as fitted (widened by the Birge ratio
sqrt(max(1, chi2_red))) and, for comparison, without that widening.

Usage::

    .venv/bin/python benchmarks/model_coverage.py [--trials 400] [--seed 20030101] [-o CSV]

writes benchmarks/results/model_coverage.csv (one row per configuration and
parameter) and prints it. Its cheapest run, ``--trials 2 -o CSV``, takes a
second.
"""

import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path
from model import fit_profile, flowing_layer_thickness, velocity_profile
from model.synthetic import depth_grid, synthetic_profile

#: The parameter box of the tests (DEM small drum to the paper's values).
BOX = {"gamma0": (0.4, 0.9), "lam": (1.5, 4.0), "R": (3.0, 12.0)}
H = 75.0

CONFIGS = [
    # name, form, drum (lab frame, Eq. 16), error bars
    ("bed_asymptotic", "asymptotic", False, "given"),
    ("bed_full", "full", False, "given"),
    ("lab_asymptotic_eq16", "asymptotic", True, "given"),
    ("bed_asymptotic_uneven_errors", "asymptotic", False, "uneven"),
    ("bed_asymptotic_estimated_errors", "asymptotic", False, "estimated"),
]


def draw_truth(rng, drum):
    """True parameters from the box; in a drum, R follows Eq. 17 from a drawn omega."""
    gamma0 = rng.uniform(*BOX["gamma0"])
    lam = rng.uniform(*BOX["lam"])
    if drum:
        # omega such that Eq. 17 puts R inside the box
        R_target = rng.uniform(*BOX["R"])
        omega = 3.0 * gamma0 * (R_target / H) ** 2 / 4.0
        return gamma0, lam, flowing_layer_thickness(H=H, omega=omega, gamma0=gamma0), omega
    return gamma0, lam, rng.uniform(*BOX["R"]), 0.0


def one_trial(rng, form, drum, errors):
    """Return (truth, fit) for one synthetic profile."""
    gamma0, lam, R, omega = draw_truth(rng, drum)
    z = depth_grid(gamma0=gamma0, lam=lam, R=R)
    kwargs = {"omega": omega, "H": H} if drum else {}
    if errors == "uneven":
        # error bars that differ point to point by up to a factor 10, each one exact
        _, base = synthetic_profile(z, gamma0=gamma0, lam=lam, R=R, form=form, rng=rng, **kwargs)
        v_err = base * np.exp(rng.uniform(np.log(0.3), np.log(3.0), size=z.size))
        v = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form=form, **kwargs) + v_err * rng.standard_normal(z.size)
    else:
        v, v_err = synthetic_profile(z, gamma0=gamma0, lam=lam, R=R, form=form, rng=rng, **kwargs)
    fit = fit_profile(z, v, None if errors == "estimated" else v_err, form=form, **kwargs)
    return {"gamma0": gamma0, "lam": lam, "R": R}, fit


def run(trials, seed):
    rows = []
    for index, (name, form, drum, errors) in enumerate(CONFIGS):
        rng = np.random.default_rng([seed, index])
        pulls = {p: [] for p in BOX}
        failures = 0
        start = time.perf_counter()
        for _ in range(trials):
            truth, fit = one_trial(rng, form, drum, errors)
            if not fit.converged:
                failures += 1
                continue
            for p in BOX:
                err = getattr(fit, f"{p}_err")
                pulls[p].append(((getattr(fit, p) - truth[p]) / err, fit.error_scale))
        elapsed = time.perf_counter() - start
        for p, values in pulls.items():
            arr = np.array(values).reshape(-1, 2)
            pull, scale = arr[:, 0], arr[:, 1]
            n = pull.size
            cover1 = float(np.mean(np.abs(pull) <= 1.0)) if n else math.nan
            rows.append(
                {
                    "config": name,
                    "form": form,
                    "frame": "lab" if drum else "bed",
                    "errors": errors,
                    "parameter": p,
                    "trials": trials,
                    "fitted": n,
                    "failures": failures,
                    "coverage_1sigma": round(cover1, 4),
                    "coverage_1sigma_se": round(math.sqrt(cover1 * (1 - cover1) / n), 4) if n else math.nan,
                    "coverage_2sigma": round(float(np.mean(np.abs(pull) <= 2.0)), 4),
                    "coverage_1sigma_without_birge": round(float(np.mean(np.abs(pull * scale) <= 1.0)), 4),
                    "pull_mean": round(float(np.mean(pull)), 4),
                    "pull_std": round(float(np.std(pull, ddof=1)), 4),
                    "seconds": round(elapsed, 1),
                }
            )
    return rows


def main(argv=None):
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=400, help="trials per configuration (default 400)")
    parser.add_argument("--seed", type=int, default=20030101, help="random seed (default 20030101)")
    parser.add_argument("-o", "--output", default=str(Path(__file__).parent / "results" / "model_coverage.csv"))
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error(f"--trials {args.trials}: allowed: an integer >= 1")
    check_output_path(args.output)
    rows = run(args.trials, args.seed)
    with atomic_open(args.output) as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    writer = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
