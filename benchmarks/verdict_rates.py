"""How often the default tolerances give a wrong verdict: false fails on model-true campaigns, false holds on broken ones.

Synthetic campaigns (drumflow.campaign.synthetic) in two layouts, with
DEM-like errors (2% of v plus a floor of 2e-4 sqrt(g d), theta to 0.2 deg)
and a seed component (each case's gamma0 off by 3.5% rms, the scatter
between seeds measured on the default drum, benchmarks/results/seed_coverage.json),
are judged with the default Settings:

- ``demo``: the default drum's layout (Omega = 0.01-0.04 at H = 20 d,
  H = 15 and 30 d at Omega = 0.02, restitution 0.3 and 0.9 at Omega = 0.02),
  R/lambda about 1-2, outside the domain of most claims;
- ``paper_domain``: the paper's drum (gamma0 0.63, lambda 2.8) at
  Omega = 0.008-0.018 and H = 75 d, H = 60 d at 0.014, restitution 0.3 and
  0.9 at 0.014: R/lambda 3-5.

For each: model-true campaigns, where every "fails" is a false fail; and
campaigns that break one claim (gamma0 rising 30% over the Omega range,
theta = Phi_M + p Omega^(1/2), R at Eq. 17's leading order, a layer whose
shear falls by half, a Gaussian creep, the full form of the profile), where
a "holds" of the broken claim is a false hold.

Writes benchmarks/results/verdict_rates.csv (one row per layout, truth and
claim: the fraction of holds, fails, inconclusive and not tested) and prints
it. ``--smoke`` judges one campaign of each truth and writes nothing.

    .venv/bin/python benchmarks/verdict_rates.py --true 40 --broken 10
"""

import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import pandas as pd

from drumflow.campaign.judge import judge_campaign, read_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path

LAYOUTS = {
    "demo": ([{"omega": w, "H": 20.0} for w in (0.01, 0.02, 0.03, 0.04)]
             + [{"omega": 0.02, "H": h} for h in (15.0, 30.0)]
             + [{"omega": 0.02, "H": 20.0, "restitution": e} for e in (0.3, 0.9)], {}),
    "paper_domain": ([{"omega": w, "H": 75.0} for w in (0.008, 0.011, 0.014, 0.018)]
                     + [{"omega": 0.014, "H": 60.0}]
                     + [{"omega": 0.014, "H": 75.0, "restitution": e} for e in (0.3, 0.9)],
                     {"gamma0": 0.63, "lam": 2.8}),
}
"""Each layout's cases and the truth's parameters on its drum."""
SEED_SCATTER = 0.035
"""Relative scatter of gamma0 between seeds of the default drum (seed_coverage.json: 1.45 times a 2.4% error)."""
BROKEN = {
    "gamma0 +30% over Omega": ({"gamma0_rise": 0.3}, ("gamma0_vs_R", "gamma0_vs_theta")),
    "theta ~ Omega^(1/2)": ({"theta_alpha": 0.5}, ("theta_linear_in_omega",)),
    "R at Eq. 17's leading order": ({"R_order": "leading"}, ("R_scaling",)),
    "layer shear falls by half": ({"layer_shear_fall": 0.5}, ("layer_linear",)),
    "Gaussian creep": ({"creep_form": "gaussian"}, ("creep_exponential",)),
    "full form": ({"form": "full"}, ("surface_shear",)),
}


def run(layout: list[dict], truth: Truth, n: int, seed0: int) -> list[dict]:
    counts = []
    for i in range(n):
        with tempfile.TemporaryDirectory(prefix="drumflow-rates-") as tmp:
            path = write_synthetic_campaign(Path(tmp), layout, truth, seed=seed0 + i)
            counts.append({v["claim_id"]: v["verdict"] for v in judge_campaign(read_case_table(path))["verdicts"]})
        if (i + 1) % max(1, n // 4) == 0:
            print(f"  {i + 1}/{n}", file=sys.stderr, flush=True)
    return counts


def summarise(layout, label, claims, outcomes):
    rows = []
    for claim in claims:
        tally = Counter(o[claim] for o in outcomes)
        rows.append({"layout": layout, "truth": label, "claim_id": claim, "campaigns": len(outcomes),
                     **{v: tally.get(v, 0) / len(outcomes) for v in ("holds", "fails", "inconclusive", "not tested")}})
    return rows


def _write(rows, path):
    with atomic_open(path) as handle:
        pd.DataFrame(rows).to_csv(handle, index=False, float_format="%.3f")


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--true", type=int, default=40, help="model-true campaigns per layout")
    parser.add_argument("--broken", type=int, default=10, help="campaigns per broken truth and layout")
    parser.add_argument("--smoke", action="store_true", help="one campaign of each truth, nothing written")
    parser.add_argument("-o", "--output", type=Path, default=Path("benchmarks/results/verdict_rates.csv"))
    args = parser.parse_args(argv)
    if args.true < 1 or args.broken < 1:
        print("verdict_rates.py: --true and --broken: allowed: integers >= 1", file=sys.stderr)
        return 2
    if not args.smoke:
        check_output_path(args.output)
    n_true, n_broken = (1, 1) if args.smoke else (args.true, args.broken)
    started = time.monotonic()
    rows = []
    for l_index, (layout, (cases, drum)) in enumerate(LAYOUTS.items()):
        print(f"{layout}, model-true: {n_true} campaigns", file=sys.stderr)
        truth = Truth(**drum, seed_scatter=SEED_SCATTER)
        rows += summarise(layout, "model true", list(CLAIMS), run(cases, truth, n_true, 1000 + 100000 * l_index))
        if not args.smoke:
            _write(rows, args.output)  # after each truth, so that a stopped run keeps what it measured
        for index, (label, (change, claims)) in enumerate(BROKEN.items()):
            print(f"{layout}, {label}: {n_broken} campaigns", file=sys.stderr)
            truth = Truth(**{**drum, **change}, seed_scatter=SEED_SCATTER)
            rows += summarise(layout, label, claims, run(cases, truth, n_broken, 5000 + 1000 * index + 100000 * l_index))
            if not args.smoke:
                _write(rows, args.output)
    print(pd.DataFrame(rows).to_string(index=False))
    where = "nothing written (--smoke)" if args.smoke else str(args.output)
    print(f"{len(LAYOUTS) * (n_true + len(BROKEN) * n_broken)} campaigns in {time.monotonic() - started:.0f} s -> {where}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
