"""Coverage of the per-case intervals the verdicts rest on, on model-true synthetic profiles.

For N synthetic cases (drumflow.campaign.synthetic, Omega = 0.02, H = 20 d,
errors 2% of v plus 2e-4 sqrt(g d)), each is fitted and measured as the
judge does (drumflow.campaign.shapes), and the fraction of 95% intervals
(statistical and window-systematic errors together) that cover the truth is
counted: 0 for the layer's and the creep's curvature, 1 for the creep length
over lambda/2, and the true gamma0 for the layer slope. Writes
benchmarks/results/verdict_coverage.csv (``-o`` to change it); ``--cases 2``
is its cheapest run, a few seconds.

    .venv/bin/python benchmarks/verdict_coverage.py --cases 300
"""

import sys
from pathlib import Path

from drumflow.campaign.synthetic import interval_coverage
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("-o", "--output", type=Path, default=Path("benchmarks/results/verdict_coverage.csv"))
    args = parser.parse_args(argv)
    if args.cases < 1:
        parser.error(f"--cases {args.cases}: allowed: an integer >= 1")
    check_output_path(args.output)
    table = interval_coverage(args.cases)
    with atomic_open(args.output) as handle:
        table.to_csv(handle, index=False, float_format="%.4g")
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
