"""How often the default tolerances give a wrong verdict: false fails on model-true campaigns, false holds on broken ones.

Synthetic campaigns (drumflow.campaign.synthetic) with the demo's layout
(Omega = 0.01-0.04 at H = 20 d, H = 15 and 30 d at Omega = 0.02, restitution
0.3 and 0.9 at Omega = 0.02) and DEM-like errors (2% of v plus a floor of
2e-4 sqrt(g d), theta to 0.2 deg) are judged with the default Settings:

- model-true campaigns: every "fails" is a false fail;
- campaigns that break one claim (gamma0 rising 30% over the Omega range,
  theta = Phi_M + p Omega^(1/2), R proportional to Omega^(1/4), T falling by
  e^2 through the layer, the full form of the profile): a "holds" of the
  broken claim is a false hold.

Writes benchmarks/results/verdict_rates.csv (one row per truth and claim:
the fraction of holds, fails, inconclusive and not tested) and prints it.

    .venv/bin/python benchmarks/verdict_rates.py --true 100 --broken 20
"""

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import pandas as pd

from drumflow.campaign.judge import judge_campaign, read_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS
from drumflow_base.io import atomic_open

LAYOUT = ([{"omega": w, "H": 20.0} for w in (0.01, 0.02, 0.03, 0.04)]
          + [{"omega": 0.02, "H": h} for h in (15.0, 30.0)]
          + [{"omega": 0.02, "H": 20.0, "restitution": e} for e in (0.3, 0.9)])
BROKEN = {
    "gamma0 +30% over Omega": (Truth(gamma0_rise=0.3), ("gamma0_vs_R", "gamma0_vs_theta")),
    "theta ~ Omega^(1/2)": (Truth(theta_alpha=0.5), ("theta_linear_in_omega",)),
    "R ~ Omega^(1/4)": (Truth(R_omega_exponent=0.25), ("R_scaling",)),
    "T falls by e^2 in the layer": (Truth(temperature_log_span=2.0), ("temperature_constant",)),
    "full form": (Truth(form="full", lam=1.2), ("surface_shear",)),
}


def run(truth: Truth, n: int, seed0: int) -> list[dict]:
    counts = []
    for i in range(n):
        with tempfile.TemporaryDirectory(prefix="drumflow-rates-") as tmp:
            path = write_synthetic_campaign(Path(tmp), LAYOUT, truth, seed=seed0 + i)
            counts.append({v["claim_id"]: v["verdict"] for v in judge_campaign(read_case_table(path))["verdicts"]})
        if (i + 1) % max(1, n // 4) == 0:
            print(f"  {i + 1}/{n}", file=sys.stderr, flush=True)
    return counts


def summarise(label, claims, outcomes):
    rows = []
    for claim in claims:
        tally = Counter(o[claim] for o in outcomes)
        rows.append({"truth": label, "claim_id": claim, "campaigns": len(outcomes),
                     **{v: tally.get(v, 0) / len(outcomes) for v in ("holds", "fails", "inconclusive", "not tested")}})
    return rows


def _write(rows, path):
    with atomic_open(path) as handle:
        pd.DataFrame(rows).to_csv(handle, index=False, float_format="%.3f")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--true", type=int, default=100, help="model-true campaigns")
    parser.add_argument("--broken", type=int, default=20, help="campaigns per broken truth")
    parser.add_argument("-o", "--output", type=Path, default=Path("benchmarks/results/verdict_rates.csv"))
    args = parser.parse_args(argv)
    started = time.monotonic()
    print(f"model-true: {args.true} campaigns", file=sys.stderr)
    rows = summarise("model true", list(CLAIMS), run(Truth(), args.true, 1000))
    _write(rows, args.output)  # after each truth, so that a stopped run keeps what it measured
    for index, (label, (truth, claims)) in enumerate(BROKEN.items()):
        print(f"{label}: {args.broken} campaigns", file=sys.stderr)
        rows += summarise(label, claims, run(truth, args.broken, 5000 + 1000 * index))
        _write(rows, args.output)
    print(pd.DataFrame(rows).to_string(index=False))
    print(f"{args.true + len(BROKEN) * args.broken} campaigns in {time.monotonic() - started:.0f} s -> {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
