"""Is a case branched from a neighbouring rate the same as one run from the fill? One judged campaign says.

A branched case (a group's ``branch_from``, :mod:`dem_cases.branches`)
starts from the steady bed of a finished case at another rate instead of
turning its own fill. If its transient was long enough, it is one more
realisation of the case at its own rate, as a second seed is. This script
sets its fits (``campaign.json`` of ``python -m drumflow judge``) beside
those of cases at the same rate run from their fills:

* for each quantity (gamma0, lambda, R, theta, the creep decay length), the
  difference d = branched - mean(from the fill), its standard error from the
  cases' own errors, widened by the Birge ratio of the from-fill cases about
  their mean when they scatter more than their errors (the seed-to-seed
  scatter), its 95% interval, and the two-sided p-value of d = 0;
* a verdict of equivalence: ``holds`` when the 95% interval of d, relative
  to the mean, lies within the tolerance (5% for the lengths and gamma0, the
  campaign's ``until_error`` target, 1% for theta), ``fails`` when it lies
  outside, else ``inconclusive`` (:func:`drumflow_base.stats.verdict_from_bounds`);
* the same for the from-fill cases against each other (two seeds: the
  yardstick of what "the same" can mean at these errors).

Usage::

    .venv/bin/python benchmarks/branch_equivalence.py benchmarks/results/paper_domain/campaign.json
        --branched paperdomain_h75c_omega0.0187
        --from-fill paperdomain_h75_omega0.0187 paperdomain_seed2_omega0.0187
        [-o benchmarks/results/paper_domain/branch_equivalence.csv]
"""

import argparse
import csv
import json
import math
import sys
from pathlib import Path

from scipy import stats

from drumflow_base.stats import birge_scale, verdict_from_bounds

QUANTITIES = {"gamma0": 0.05, "lam": 0.05, "R": 0.05, "decay_length": 0.05, "theta_deg": 0.01}
"""Quantity to its relative tolerance: the campaign's until_error targets (gamma0 5%, theta 1%), 5% for the lengths."""

ERRORS = {"theta_deg": "theta_err_deg"}
"""A quantity's error column when it is not ``<quantity>_err``."""

COLUMNS = ("comparison", "quantity", "value", "err", "reference", "reference_err", "difference", "difference_err",
           "lo95", "hi95", "relative_lo95", "relative_hi95", "tolerance", "p_value", "birge_scale", "verdict")


class CompareError(Exception):
    """A campaign or case that cannot be compared; the message names it."""


def _value(case: dict, quantity: str) -> tuple[float, float]:
    value, err = case.get(quantity), case.get(ERRORS.get(quantity, f"{quantity}_err"))
    if not isinstance(value, (int, float)) or not isinstance(err, (int, float)) or not (err > 0):
        return math.nan, math.nan
    return float(value), float(err)


def compare(branched: dict, references: list[dict], quantity: str, tolerance: float) -> dict:
    """One quantity of `branched` against the mean of `references` (see the module docstring)."""
    value, err = _value(branched, quantity)
    pairs = [_value(case, quantity) for case in references]
    if not pairs or any(math.isnan(v) for v, _ in pairs) or math.isnan(value):
        return {"quantity": quantity, "value": value, "err": err, "verdict": "not tested", "tolerance": tolerance}
    n = len(pairs)
    mean = sum(v for v, _ in pairs) / n
    mean_err = math.sqrt(sum(e * e for _, e in pairs)) / n
    chi2 = sum(((v - mean) / e) ** 2 for v, e in pairs)
    scale = birge_scale(chi2, n - 1) if n > 1 else 1.0
    difference = value - mean
    difference_err = math.sqrt(err**2 + (scale * mean_err) ** 2)
    z = stats.norm.ppf(0.975)
    lo, hi = difference - z * difference_err, difference + z * difference_err
    return {"quantity": quantity, "value": value, "err": err, "reference": mean, "reference_err": scale * mean_err,
            "difference": difference, "difference_err": difference_err, "lo95": lo, "hi95": hi,
            "relative_lo95": lo / mean, "relative_hi95": hi / mean, "tolerance": tolerance,
            "p_value": float(2 * stats.norm.sf(abs(difference) / difference_err)), "birge_scale": scale,
            "verdict": verdict_from_bounds(lo / mean, hi / mean, 0.0, tolerance)}


def read_cases(path: Path, names: list[str]) -> list[dict]:
    """The named cases of a judged campaign.json, in the order named."""
    try:
        data = json.loads(path.read_text())
        cases = {case["case"]: case for case in data["cases"]}
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as exc:
        raise CompareError(f"{path}: not a judged campaign.json ({exc})") from None
    missing = [name for name in names if name not in cases]
    if missing:
        raise CompareError(f"{path}: no case {missing[0]!r} (its cases: {', '.join(sorted(cases))})")
    return [cases[name] for name in names]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaign", type=Path, help="campaign.json of python -m drumflow judge")
    parser.add_argument("--branched", required=True, help="the branched case")
    parser.add_argument("--from-fill", nargs="+", required=True, help="cases at its rate run from their fills")
    parser.add_argument("-o", "--output", type=Path, default=None, help="CSV to write (default: print only)")
    args = parser.parse_args(argv)
    try:
        branched, *references = read_cases(args.campaign, [args.branched, *args.from_fill])
    except CompareError as exc:
        print(f"branch_equivalence: {exc}", file=sys.stderr)
        return 2
    rows = []
    comparisons = [(f"{args.branched} vs {' + '.join(args.from_fill)}", branched, references)]
    if len(references) == 2:
        comparisons.append((f"{args.from_fill[0]} vs {args.from_fill[1]}", references[0], references[1:]))
    for label, case, against in comparisons:
        for quantity, tolerance in QUANTITIES.items():
            rows.append({"comparison": label, **compare(case, against, quantity, tolerance)})
    for row in rows:
        if row["verdict"] == "not tested":
            print(f"{row['comparison']}: {row['quantity']}: not tested (no value with an error)")
            continue
        print(f"{row['comparison']}: {row['quantity']}: {row['value']:.4g} vs {row['reference']:.4g},"
              f" difference {100 * row['difference'] / row['reference']:+.2f}%"
              f" [{100 * row['relative_lo95']:+.2f}%, {100 * row['relative_hi95']:+.2f}%] (p = {row['p_value']:.2g});"
              f" within +-{100 * row['tolerance']:g}%: {row['verdict']}")
    if args.output is not None:
        with args.output.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
