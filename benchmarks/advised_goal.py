"""The decide campaign as given against the same campaign at the advisor's settings: CPU and verdicts.

Reads two finished workflow folders, ``config/decide.yaml``'s and
``config/decide_advised.yaml``'s, and writes
``benchmarks/results/advised/comparison.json`` and ``comparison.csv``: per
claim the verdict of each campaign and its measured value, and the total
LIGGGHTS CPU seconds of each, over the cases the campaign
judged (``diagnostics.json``'s ``cpu_time_s``, or Snakemake's benchmark
``cpu_time`` with its tail, as ``benchmarks/tradeoff.py`` counts them).

Usage::

    .venv/bin/python benchmarks/advised_goal.py /work/decide-run /work/advised-run
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import check_output_path

ROOT = Path(__file__).resolve().parents[1]


def judged(workdir: Path, name: str) -> Path:
    """The judge's file `name` (``cases.csv``, ``verdicts.csv``) in a finished campaign's workflow folder.

    Raises
    ------
    FileNotFoundError
        Naming the folder, when it holds no such file.
    """
    found = sorted((workdir / "results" / "judge_campaign").glob(f"*/{name}"))
    if not found:
        raise FileNotFoundError(f"{workdir}: no results/judge_campaign/*/{name}: not a finished campaign's folder")
    return found[0]


def campaign_cost(workdir: Path) -> tuple[float, int]:
    """Total LIGGGHTS CPU seconds of a campaign's runs (as benchmarks/tradeoff.py counts them), and how many."""
    from tradeoff import dem_cpu

    with judged(workdir, "cases.csv").open(newline="") as handle:
        cases = [row["case"] for row in csv.DictReader(handle)]
    return sum(dem_cpu(workdir, case) for case in cases), len(cases)


def verdicts(workdir: Path) -> dict:
    with judged(workdir, "verdicts.csv").open(newline="") as handle:
        return {row["claim_id"]: row for row in csv.DictReader(handle)}


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("given", type=Path, help="config/decide.yaml's workflow folder")
    parser.add_argument("advised", type=Path, help="config/decide_advised.yaml's workflow folder")
    parser.add_argument("--output-dir", type=Path, default=ROOT / "benchmarks" / "results" / "advised")
    args = parser.parse_args(argv)
    check_output_path(args.output_dir / "comparison.json")
    try:
        given, advised = verdicts(args.given), verdicts(args.advised)
        cost_given, runs_given = campaign_cost(args.given)
        cost_advised, runs_advised = campaign_cost(args.advised)
    except (OSError, KeyError, DrumflowError) as exc:
        print(f"error: advised_goal.py: not two finished campaigns: {exc}", file=sys.stderr)
        return 2
    rows = []
    for claim, row in given.items():
        other = advised.get(claim, {})
        rows.append({"claim": claim, "verdict_given": row["verdict"], "verdict_advised": other.get("verdict", ""),
                     "measured_given": row.get("measured", ""), "measured_advised": other.get("measured", ""),
                     "same": row["verdict"] == other.get("verdict")})
    summary = {"given": {"core_seconds": cost_given, "runs": runs_given},
               "advised": {"core_seconds": cost_advised, "runs": runs_advised},
               "cpu_ratio": cost_advised / cost_given,
               "same_verdicts": sum(r["same"] for r in rows), "claims": len(rows), "per_claim": rows}
    args.output_dir.mkdir(parents=True, exist_ok=True)
    (args.output_dir / "comparison.json").write_text(json.dumps(summary, indent=2) + "\n")
    with (args.output_dir / "comparison.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"given: {cost_given:,.0f} core-s over {runs_given} runs; advised: {cost_advised:,.0f} core-s over"
          f" {runs_advised} runs ({summary['cpu_ratio']:.2f}x); same verdict on {summary['same_verdicts']}"
          f" of {len(rows)} claims")
    for r in rows:
        print(f"  {r['claim']:>24}: {r['verdict_given']:>12} -> {r['verdict_advised']}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
