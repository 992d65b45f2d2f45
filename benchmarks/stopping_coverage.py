"""Coverage of the errors of runs that stop averaging at their errors (``phases.average.until_error``).

A run that stops at the first check where its error falls below a target
reports an error that is, more often than not, on the low side: of the
checks, the one that stops is the one whose estimate dipped. This measures
how much that costs in coverage, on stationary synthetic series with a
known mean, through the same machinery as the profiles' flow angle
(:func:`postproc.steady.find_steady_window`, then
:func:`postproc.steady.block_mean` over the window's blocks): AR(1) series
of the correlation times the demo runs show, checked every tenth of the
maximum, against the same series averaged for a fixed length.

    .venv/bin/python benchmarks/stopping_coverage.py [--replicates 1000] [--seed 1]

writes ``benchmarks/results/stopping_coverage.csv`` (one row per
correlation time, target and rule: ``confirm`` checks in a row; ``-o`` to
change it) and prints it. ``--replicates 5`` is its cheapest run, a few
seconds.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow.campaign.stopping import sequential_coverage
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path

OUT = Path(__file__).parent / "results" / "stopping_coverage.csv"


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-o", "--output", type=Path, default=OUT)
    args = parser.parse_args(argv)
    if args.replicates < 1:
        parser.error(f"--replicates {args.replicates}: allowed: an integer >= 1")
    check_output_path(args.output)
    rows = []
    rng = np.random.default_rng(args.seed)
    # The demo runs: 75 frames of averaging, theta's correlation time 2-6 frames.
    for tau in (1.0, 3.0, 6.0):
        for target_at in (0.25, 0.5, 0.75):
            for confirm in (1, 2):  # stop at the first check that meets the target, or at two in a row
                row = sequential_coverage(rng, replicates=args.replicates, frames=100, checks=10, tau=tau,
                                          target_at=target_at, confirm=confirm)
                rows.append({"confirm": confirm, **row})
            print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()}, file=sys.stderr)
    table = pd.DataFrame(rows)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.output, index=False, float_format="%.4g")
    print(table.to_string(index=False))
    return 0 if math.isfinite(table["coverage_stopped"].min()) else 1


if __name__ == "__main__":
    sys.exit(run_cli(main))
