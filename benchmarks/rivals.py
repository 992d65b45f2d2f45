"""Bonamy-Mills against local mu(I) and non-local fluidity, and the end walls' share, on profiles with stress.

Reads a campaign table in the ``judge`` input format of ``python -m drumflow
judge`` (one row per case: ``case``, ``profiles`` -- a profile CSV relative
to the table, with its JSON sidecar beside it -- ``omega`` and ``H``; an
optional ``noise_floor`` overrides the sidecar's). The profiles must carry
the stress columns of ``postproc.stress.write_stress_profile``, so that
profiles from another DEM code can be ranked too. The ranking is
``drumflow.campaign.rivals`` and the figures ``drumflow.report.rival_figures``,
which the workflow's ``rank_rivals`` rule calls too.

Writes into OUTDIR:

``comparison.csv``
    One row per case and model, with exactly the columns ``case, model,
    n_params, chi2_red, aic, bic, creep_residual``.
``comparison_detail.csv``
    The same with chi^2, its p-value, n_points, the layer residual, the
    rows in creep and layer, the fitted parameters and, for a case that could
    not be compared, the reason.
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
``comparison.html``
    The comparison as the report's table.

Usage::

    .venv/bin/python benchmarks/rivals.py benchmarks/results/rivals/campaign.csv -o benchmarks/results/rivals
"""

from __future__ import annotations

import sys
from pathlib import Path

from drumflow.campaign.rivals import (
    COMPARISON_COLUMNS,
    comparison_rows,
    rank_campaign_file,
)
from drumflow.report import rival_figures
from drumflow_base.cli import ArgumentParser, run_cli


def main(argv=None) -> int:
    parser = ArgumentParser(prog="benchmarks/rivals.py", description=__doc__.splitlines()[0])
    parser.add_argument("campaign", type=Path, help="campaign CSV in the judge input format")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    parser.add_argument("--smoothing", type=float, default=2.0, help="running mean of the stress (d), default 2")
    args = parser.parse_args(argv)
    rankings = rank_campaign_file(args.campaign, args.output, smoothing=args.smoothing)
    rival_figures.plot_rival_profiles(rankings, args.output / "rivals_profiles.png")
    rival_figures.plot_mu_of_I(rankings, args.output / "mu_of_I.png")
    rival_figures.plot_wall_share(rankings, args.output / "wall_share.png")
    rival_figures.comparison_table(rankings, args.output / "comparison.html")
    for row in comparison_rows(rankings):
        print(", ".join(f"{k}={'' if row[k] is None else f'{row[k]:.6g}' if isinstance(row[k], float) else row[k]}"
                        for k in COMPARISON_COLUMNS))
    for ranking in rankings:
        if ranking.reason:
            print(f"{ranking.case}: not compared: {ranking.reason}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
