"""``python -m drumflow judge CAMPAIGN.csv -o OUTDIR``: the verdicts on the model's claims from any profiles.

CAMPAIGN.csv is a case table (:mod:`drumflow.campaign.judge`): one row per
case with its profile CSV, Omega and H. Bad input is one line on stderr and
exit 2, and nothing is written.
"""

import sys
from pathlib import Path

import yaml

from drumflow.campaign.errors import CampaignError
from drumflow.campaign.judge import judge_campaign_file
from drumflow.campaign.verdicts import Settings
from drumflow_base.cli import ArgumentParser, run_cli
from model.profile_fit import DEFAULT_WALL_MARGIN


def _settings(path: Path | None) -> tuple[Settings, float | None]:
    """The verdicts block and the fit's wall margin of a workflow config, if one is given."""
    if path is None:
        return Settings(), None
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise CampaignError(f"{path}: not readable as YAML ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise CampaignError(f"{path}: expected a mapping with a 'verdicts' block")
    fit = data.get("fit") or {}
    return Settings.from_config(data.get("verdicts")), fit.get("wall_margin")


def _main(argv=None) -> int:
    parser = ArgumentParser(prog="python -m drumflow", description="Judge the model's claims on a campaign's profiles.")
    sub = parser.add_subparsers(dest="command", required=True)
    judge = sub.add_parser("judge", help="fit every case, judge every claim, write verdicts.csv and campaign.json")
    judge.add_argument("cases", type=Path, metavar="CAMPAIGN.csv",
                       help="case table: case, profiles, omega, H[, restitution, series, family, theta_deg, ...]")
    judge.add_argument("-o", "--output", type=Path, required=True, metavar="OUTDIR")
    judge.add_argument("--config", type=Path, metavar="CONFIG.yaml",
                       help="a workflow config whose 'verdicts' block sets the tolerances (and 'fit.wall_margin')")
    judge.add_argument("--wall-margin", type=float, metavar="D",
                       help=f"depth (d) above the deepest row left out of the fits (default {DEFAULT_WALL_MARGIN:g},"
                            " or the config's fit.wall_margin)")
    args = parser.parse_args(argv)
    settings, margin = _settings(args.config)
    margin = args.wall_margin if args.wall_margin is not None else (margin if margin is not None else DEFAULT_WALL_MARGIN)
    if not (margin >= 0.0):
        raise CampaignError(f"--wall-margin {margin!r}: allowed: a depth >= 0 (grain diameters)")
    result = judge_campaign_file(args.cases, args.output, wall_margin=float(margin), settings=settings)
    width = max(len(v["claim_id"]) for v in result["verdicts"])
    for row in result["verdicts"]:
        print(f"{row['claim_id']:<{width}}  {row['verdict']}")
    print(f"-> {args.output / 'verdicts.csv'}, {args.output / 'campaign.json'}")
    return 0


def main(argv=None) -> int:
    """Entry point; see :func:`drumflow_base.cli.run_cli` for the error contract."""
    return run_cli(_main, argv)


if __name__ == "__main__":
    sys.exit(main())
