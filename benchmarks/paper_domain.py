"""Size a campaign before it runs: particle-steps, core-hours and R/lambda per case.

For each case of a workflow config (``config/paper_domain.yaml`` by
default) this prints what ``python -m dem_cases check`` would, in one table:
its grains, its steps per phase (fill, transient, the longest averaging),
its core-hours at a measured LIGGGHTS rate, and its flowing layer predicted
from the model's finite-lambda flux condition (R^2 + lambda R + lambda^2/2 =
R_17^2, ``model.equations.finite_lambda_thickness`` through
``dem_cases.domain.layer_thickness``) with the lambda and
gamma0 measured on this drum. Cases that share a fill (``dem_cases.fills``)
count their fill once. It ends with the campaign's total against the budget
and exits 1 when the campaign does not fit it.

Usage::

    .venv/bin/python benchmarks/paper_domain.py --size [--config config/paper_domain.yaml]
        [--rate 1.6e6] [--budget-core-hours 4] [--cores 2]

The rate is LIGGGHTS' particle-steps per core-second while the bed flows
(``benchmarks/dem_throughput.py --from-run`` on a flowing restart,
``docs/benchmarks.md``); the averaging is counted at its ``max``, so the
total is an upper bound for a campaign that stops at its errors.
"""

import argparse
import math
import sys
from pathlib import Path

from dem_cases.domain import R_OVER_LAMBDA_MIN, layer_thickness
from dem_cases.fills import fill_key
from dem_cases.regimes import FROUDE_CASCADING
from dem_cases.schedule import plan_schedule
from drumflow.campaign.cases import load_campaign_config
from drumflow.campaign.errors import CampaignError

HERE = Path(__file__).resolve().parent

PAPER_DRUM_LAMBDA = 2.85
"""lambda (d) measured on the paper's drum (benchmarks/results/advised/paper_goal.json: 2.93 +- 0.07 and 2.86)."""
PAPER_DRUM_GAMMA0 = 0.63
"""gamma0 (sqrt(g/d)) measured on the paper's drum (paper_goal.json: 0.627 +- 0.016)."""
DOMAIN = R_OVER_LAMBDA_MIN
"""R/lambda from which the dropped e^(-R/lambda) terms of Eqs. 9-12 are 5% (dem_cases.domain)."""


def size_campaign(config_path: Path, rate: float, lam: float, gamma0: float) -> tuple[list[dict], float]:
    """One row per case (its cost and predicted R/lambda) and the campaign's core-hours, shared fills once."""
    checked = load_campaign_config(config_path, base_dir=config_path.resolve().parent.parent)
    cases = list(checked["cases"].values())
    share = checked["config"]["dem"].get("share_fills", True)
    keys: dict[str, list[str]] = {}
    for case in cases:
        keys.setdefault(fill_key(case.scene), []).append(case.name)
    rows, seen, total = [], set(), 0.0
    for case in cases:
        scene = case.scene
        schedule = plan_schedule(scene)
        grains = schedule.insertion.particle_count
        key = fill_key(scene, schedule)
        shared = share and len(keys[key]) > 1
        fill_counted = not (shared and key in seen)
        seen.add(key)
        steps = schedule.transient + schedule.average + (schedule.fill if fill_counted else 0)
        core_hours = grains * steps / rate / 3600.0
        total += core_hours
        layer = layer_thickness(scene.drum.omega, scene.drum.radius, gamma0=gamma0, lam=lam)
        R17, R = layer.R_17, layer.R
        rows.append({
            "case": case.name, "grains": grains, "omega": scene.drum.omega, "H": scene.drum.radius,
            "fill_steps": schedule.fill if fill_counted else 0, "transient_steps": schedule.transient,
            "average_steps_max": schedule.average, "core_hours": core_hours,
            "froude": scene.drum.omega**2 * scene.drum.radius, "R_17": R17, "R": R, "R_over_lambda": R / lam,
            "fill": "shared" if shared else "own",
        })
    return rows, total


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", action="store_true", required=True, help="size the campaign (the only mode)")
    parser.add_argument("--config", type=Path, default=HERE.parent / "config/paper_domain.yaml")
    parser.add_argument("--rate", type=float, default=1.6e6,
                        help="LIGGGHTS particle-steps per core-second while the bed flows")
    parser.add_argument("--lam", type=float, default=PAPER_DRUM_LAMBDA, help="lambda (d) for R/lambda")
    parser.add_argument("--gamma0", type=float, default=PAPER_DRUM_GAMMA0, help="gamma0 for R_17")
    parser.add_argument("--budget-core-hours", type=float, default=4.0)
    parser.add_argument("--cores", type=int, default=2)
    args = parser.parse_args(argv)
    for name in ("rate", "lam", "gamma0", "budget_core_hours"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            print(f"paper_domain.py: --{name.replace('_', '-')}={value!r}: allowed: a finite number > 0",
                  file=sys.stderr)
            return 2
    if args.cores < 1:
        print(f"paper_domain.py: --cores={args.cores}: allowed: an integer >= 1", file=sys.stderr)
        return 2
    try:
        rows, total = size_campaign(args.config, args.rate, args.lam, args.gamma0)
    except (CampaignError, OSError) as exc:
        print(f"paper_domain.py: {exc}", file=sys.stderr)
        return 2
    print(f"{args.config}: {len(rows)} cases at {args.rate:.3g} particle-steps per core-second,"
          f" lambda = {args.lam:g} d, gamma0 = {args.gamma0:g}")
    print(f"{'case':34s} {'grains':>7s} {'Omega':>6s} {'H':>5s} {'Fr':>6s} {'R':>5s} {'R/lam':>6s}"
          f" {'fill':>6s} {'core-h':>7s}")
    for r in rows:
        flag = "" if r["R_over_lambda"] >= DOMAIN else "  (outside R/lambda >= 3)"
        flag += "" if r["froude"] <= FROUDE_CASCADING else "  (not rolling)"
        print(f"{r['case']:34s} {r['grains']:7d} {r['omega']:6.4g} {r['H']:5.0f} {r['froude']:6.4f} {r['R']:5.2f}"
              f" {r['R_over_lambda']:6.2f} {r['fill']:>6s} {r['core_hours']:7.3f}{flag}")
    wall = total / args.cores
    print(f"total: {total:.2f} core-hours (averaging at its max), about {wall:.2f} h of wall on {args.cores} cores;"
          f" budget {args.budget_core_hours:g} core-hours")
    return 0 if total <= args.budget_core_hours else 1


if __name__ == "__main__":
    sys.exit(main())
