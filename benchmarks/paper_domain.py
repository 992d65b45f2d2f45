"""Size the paper-drum campaign before it runs, and collect its finished cases into the committed record.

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

``--collect WORKDIR`` copies every finished case of the campaign run in
WORKDIR (its profile CSV and sidecar, its stress profile, its analysis
variants, its ``scene.json`` and ``diagnostics.json``) into
``OUT/cases/<case>/`` and writes ``OUT/cases.csv``, the case table
``python -m drumflow judge`` reads, with each case's ``cpu_s`` (the
runner's ``cpu_time_s``) and ``particle_steps``. A case is finished when its
LIGGGHTS run and its profiles are; the others are named and left out.

Usage::

    .venv/bin/python benchmarks/paper_domain.py --size [--config config/paper_domain.yaml]
        [--rate 1.6e6] [--budget-core-hours 4] [--cores 2]
    .venv/bin/python benchmarks/paper_domain.py --collect WORKDIR [-o benchmarks/results/paper_domain]
    .venv/bin/python -m drumflow judge benchmarks/results/paper_domain/cases.csv -o benchmarks/results/paper_domain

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
from dem_cases.fills import fill_key, group_by_fill
from dem_cases.regimes import FROUDE_CASCADING
from dem_cases.schedule import plan_schedule
from drumflow.campaign.cases import load_campaign_config
from drumflow.campaign.errors import CampaignError

HERE = Path(__file__).resolve().parent

PAPER_DRUM_LAMBDA = 3.8
"""lambda (d) measured on the paper's drum at Omega = 0.0125-0.016 (benchmarks/results/archive/paper_domain_first: 3.54-3.93)."""
PAPER_DRUM_GAMMA0 = 0.735
"""gamma0 (sqrt(g/d)) measured on the paper's drum at those rates (0.731-0.742)."""
DOMAIN = R_OVER_LAMBDA_MIN
"""R/lambda from which the dropped e^(-R/lambda) terms of Eqs. 9-12 are 5% (dem_cases.domain)."""


def shared_fill_cases(checked: dict) -> set[str]:
    """The cases of a checked config that start from a shared fill: the workflow's groups (``dem.share_fills``).

    As ``workflow/rules/common.smk`` groups them, with :func:`dem_cases.fills.group_by_fill` over the cases
    that are not branched from another case's bed.
    """
    if not checked["config"]["dem"].get("share_fills", True):
        return set()
    groups = group_by_fill({name: case.scene for name, case in checked["cases"].items() if case.branch_from is None})
    return {name for names in groups.values() for name in names}


def size_campaign(config_path: Path, rate: float, lam: float, gamma0: float) -> tuple[list[dict], float]:
    """One row per case (its cost and predicted R/lambda) and the campaign's core-hours, shared fills once."""
    checked = load_campaign_config(config_path, base_dir=config_path.resolve().parent.parent)
    cases = list(checked["cases"].values())
    sharing = shared_fill_cases(checked)
    rows, seen, total = [], set(), 0.0
    for case in cases:
        scene = case.scene
        schedule = plan_schedule(scene)
        grains = schedule.insertion.particle_count
        key = fill_key(scene, schedule)
        shared = case.name in sharing
        # a branched case starts from its parent's flowing bed, not a fill; a shared fill counts once
        fill_counted = case.branch_from is None and not (shared and key in seen)
        if shared:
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
            "fill": "branch" if case.branch_from else "shared" if shared else "own",
        })
    return rows, total


def collect_campaign(workdir: Path, config_path: Path, outdir: Path) -> tuple[list[dict], list[str]]:
    """Copy the finished cases of the campaign in `workdir` into `outdir` and write its case table.

    Returns the case table's rows and the names of the cases left out, each with why.
    """
    import shutil

    from drumflow.campaign.cases import scene_family
    from drumflow.campaign.judge import write_case_table
    from drumflow_base.run_record import RunRecordError, read_diagnostics

    checked = load_campaign_config(config_path, base_dir=config_path.resolve().parent.parent)
    results = workdir / "results"
    rows, missing = [], []
    shared_fill = shared_fill_cases(checked)
    for name, case in sorted(checked["cases"].items()):
        plain = results / "coarse_grain_profiles" / name / "profiles.csv"
        stress = results / "coarse_grain_stress" / name / "profiles.csv"
        diagnostics = results / "run_liggghts" / name / "diagnostics.json"
        if not (plain.is_file() and plain.with_suffix(".json").is_file() and diagnostics.is_file()):
            missing.append(f"{name}: its run or its profiles are not finished")
            continue
        try:
            run = read_diagnostics(diagnostics)
        except RunRecordError as exc:
            missing.append(f"{name}: {exc}")
            continue
        folder = outdir / "cases" / name
        folder.mkdir(parents=True, exist_ok=True)
        copies = {plain: "profiles.csv", plain.with_suffix(".json"): "profiles.json", diagnostics: "diagnostics.json",
                  results / "render_deck" / name / "scene.json": "scene.json"}
        if stress.is_file() and stress.with_suffix(".json").is_file():
            copies.update({stress: "stress.csv", stress.with_suffix(".json"): "stress.json"})
        variants = []
        for variant in sorted(checked["config"].get("analysis_variants") or {}):
            path = results / "coarse_grain_variant" / name / variant / "profiles.csv"
            if path.is_file() and path.with_suffix(".json").is_file():
                copies.update({path: f"{variant}.csv", path.with_suffix(".json"): f"{variant}.json"})
                variants.append(f"cases/{name}/{variant}.csv")
        for source, target in copies.items():
            if source.is_file():
                shutil.copyfile(source, folder / target)
        judged = "stress.csv" if (folder / "stress.csv").is_file() else "profiles.csv"
        data = run.data
        # The run's own steps times its grains: from the fill step for a case that started from a shared
        # fill or another case's bed, from step 0 (its own fill) otherwise. Not LIGGGHTS' loop counts: a
        # run stopped at its errors ends its last loop early, and LIGGGHTS still reports the planned steps.
        start = plan_schedule(case.scene).fill if (case.branch_from or name in shared_fill) else 0
        steps = int(data["atoms"]) * (int(data["steps_done"]) - start)
        rows.append({"case": name, "profiles": f"cases/{name}/{judged}", "omega": case.omega, "H": case.radius,
                     "restitution": case.scene.grains.restitution, "series": case.series,
                     "family": scene_family(case.scene.to_dict()), "cpu_s": run.cpu_time_s,
                     "particle_steps": steps, "variants": variants or None, "flow_regime": run.flow_regime})
    if rows:
        write_case_table(outdir / "cases.csv", rows)
    return rows, missing


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--size", action="store_true", help="size the campaign before it runs")
    mode.add_argument("--collect", type=Path, metavar="WORKDIR",
                      help="copy the finished cases of the campaign run in WORKDIR and write their case table")
    parser.add_argument("-o", "--output", type=Path, default=HERE / "results/paper_domain",
                        help="where --collect writes (default benchmarks/results/paper_domain)")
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
    if args.collect is not None:
        if not (args.collect / "results").is_dir():
            print(f"paper_domain.py: --collect {args.collect}: no results/ folder (run the campaign there first)",
                  file=sys.stderr)
            return 2
        try:
            rows, missing = collect_campaign(args.collect, args.config, args.output)
        except (CampaignError, OSError) as exc:
            print(f"paper_domain.py: {exc}", file=sys.stderr)
            return 2
        for line in missing:
            print(f"left out: {line}", file=sys.stderr)
        if not rows:
            print(f"paper_domain.py: --collect {args.collect}: no finished case", file=sys.stderr)
            return 2
        print(f"{len(rows)} case(s) into {args.output / 'cases.csv'}")
        return 0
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
