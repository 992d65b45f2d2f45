"""What config/paper.yaml would decide: its layout judged on synthetic campaigns that follow the model.

The paper campaign (H = 75 d, Omega = 0.001-0.004, 10 s of averaging) has
not run here: it is the cluster campaign. Its power is estimated instead on
synthetic campaigns of its layout whose truth is the model with the values
the one paper-scale case that did run measured (benchmarks/results/paper_check:
gamma0 = 0.65, lambda = 2.85, theta = 37.65 deg at Omega = 0.004, taken with
Phi_M = 34 deg) and its errors scaled from 2 s to 10 s of averaging (1.3% of
v in the layer to 0.6%, theta to 0.1 deg). The fraction of holds per claim
is then the chance that the campaign decides for the model if the model is
right. Writes benchmarks/results/verdicts/paper_power.csv (``-o`` to change
it); ``--campaigns 1`` is its cheapest run, a few seconds.

    .venv/bin/python benchmarks/paper_power.py --campaigns 20
"""

import math
import sys
import tempfile
from collections import Counter
from pathlib import Path

import pandas as pd

from drumflow.campaign.judge import judge_campaign, read_case_table
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path

LAYOUT = [{"omega": w, "H": 75.0} for w in (0.001, 0.002, 0.003, 0.004)]
TRUTH = Truth(gamma0=0.65, lam=2.85, phi_M_deg=34.0, p=math.radians(37.65 - 34.0) / 0.004,
              relative_error=0.006, floor=5e-6, theta_err_deg=0.1)


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaigns", type=int, default=20)
    parser.add_argument("-o", "--output", type=Path, default=Path("benchmarks/results/verdicts/paper_power.csv"))
    args = parser.parse_args(argv)
    if args.campaigns < 1:
        parser.error(f"--campaigns {args.campaigns}: allowed: an integer >= 1")
    check_output_path(args.output)
    outcomes = []
    for i in range(args.campaigns):
        with tempfile.TemporaryDirectory(prefix="drumflow-paper-") as tmp:
            path = write_synthetic_campaign(Path(tmp), LAYOUT, TRUTH, seed=7000 + i)
            outcomes.append({v["claim_id"]: v["verdict"] for v in judge_campaign(read_case_table(path))["verdicts"]})
    rows = []
    for claim in CLAIMS:
        tally = Counter(o[claim] for o in outcomes)
        rows.append({"claim_id": claim, "campaigns": len(outcomes),
                     **{v: tally.get(v, 0) / len(outcomes) for v in ("holds", "fails", "inconclusive", "not tested")}})
    table = pd.DataFrame(rows)
    with atomic_open(args.output) as handle:
        table.to_csv(handle, index=False, float_format="%.3f")
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
