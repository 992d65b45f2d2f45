"""The saving of shared fills on the demo campaign: LIGGGHTS CPU with and without, and what the branched cases measured.

The two run folders were made one after the other on this machine (2
cores, shared with other work), from the commit that added shared fills,
with the campaign of ``config/config.yaml``::

    .venv/bin/snakemake --cores 2 --configfile config/config.yaml --directory /work/share-on
    .venv/bin/snakemake --cores 2 --configfile /work/share-off/config.yaml --directory /work/share-off

where ``/work/share-off/config.yaml`` is ``config/config.yaml`` with
``dem: {share_fills: false}`` (written by ``--write-off-config``). Then::

    .venv/bin/python benchmarks/shared_fills.py /work/share-on /work/share-off \\
        -o benchmarks/results/shared_fills.json

The LIGGGHTS CPU of a campaign is the runners' ``cpu_time_s`` in each
case's ``diagnostics.json`` (every rank, the kernel's accounting of the
reaped LIGGGHTS processes) plus, with sharing, each fill's ``cpu_time_s``
in its ``fill.json``, counted once. A case branched from a fill says so in
its ``fill_source.json`` (:func:`dem_cases.fills.fill_source`). For each
case the fitted gamma0 and theta of the two campaigns are compared by
their pull, the difference over the two errors added in quadrature.
"""

import json
import math
import re
import sys
from datetime import datetime
from pathlib import Path

import yaml

from dem_cases.fills import fill_source
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path, write_json
from drumflow_base.run_record import read_diagnostics, read_scene

REPO = Path(__file__).resolve().parents[1]


def _case_record(workdir: Path, case: str) -> dict:
    run = workdir / "results" / "run_liggghts" / case
    diagnostics = read_diagnostics(run, require=("nprocs", "wall_time_s", "resumed_from"))
    scene = read_scene(run, require=("particle_count", "steps"))
    fit = json.loads((workdir / "results" / "fit_profile" / case / "fit.json").read_text())
    source = fill_source(run)
    return {
        "case": case,
        "branched_from": Path(source["fill_dir"]).name if source else None,
        "particle_count": scene.particle_count,
        "steps_fill": scene.steps.fill,
        "steps_total": scene.steps.total,
        "nprocs": diagnostics.nprocs,
        "run_cpu_time_s": diagnostics.cpu_time_s,
        "run_wall_time_s": diagnostics.wall_time_s,
        "resumed_from": list(diagnostics.resumed_from),
        "theta_deg": fit["theta_deg"],
        "theta_err_deg": fit["theta_err_deg"],
        "gamma0": fit["fit"]["gamma0"],
        "gamma0_err": fit["fit"]["gamma0_err"],
        "fit_status": fit["status"],
    }


def _workflow_wall_s(workdir: Path) -> float | None:
    """Wall seconds of the last Snakemake run in `workdir`: from its log's name (the start) to its last write."""
    logs = sorted((workdir / ".snakemake" / "log").glob("*.snakemake.log"))
    if not logs:
        return None
    match = re.match(r"(\d{4}-\d\d-\d\dT\d{6})", logs[-1].name)
    if match is None:
        return None
    started = datetime.strptime(match[1], "%Y-%m-%dT%H%M%S").timestamp()
    return logs[-1].stat().st_mtime - started


def _verdicts(workdir: Path) -> dict:
    campaign = next((workdir / "results" / "judge_campaign").glob("*/campaign.json"))
    return {row["claim_id"]: row["verdict"] for row in json.loads(campaign.read_text())["verdicts"]}


def campaign_cost(workdir: Path) -> dict:
    """The cases, the fills and the LIGGGHTS CPU of one campaign folder."""
    cases = sorted(p.name for p in (workdir / "results" / "run_liggghts").iterdir() if p.is_dir())
    records = [_case_record(workdir, case) for case in cases]
    fills = []
    for marker in sorted((workdir / "results" / "fill_drum").glob("*/fill.json")):
        fill = json.loads(marker.read_text())
        fills.append({"fill": marker.parent.name, "fill_key": fill["fill_key"], "step": fill["step"],
                      "particle_count": fill["particle_count"], "cpu_time_s": fill["cpu_time_s"],
                      "wall_time_s": fill["wall_time_s"], "nprocs": fill["nprocs"],
                      "fill_fraction_settled": fill["fill_fraction_settled"],
                      "cases": sorted(r["case"] for r in records if r["branched_from"] == marker.parent.name)})
    run_cpu = sum(r["run_cpu_time_s"] for r in records)
    fill_cpu = sum(f["cpu_time_s"] for f in fills)
    particle_steps = sum(r["particle_count"] * (r["steps_total"] - (r["steps_fill"] if r["branched_from"] else 0))
                         for r in records) + sum(f["particle_count"] * f["step"] for f in fills)
    return {"folder": str(workdir), "cases": records, "fills": fills, "run_cpu_time_s": run_cpu,
            "fill_cpu_time_s": fill_cpu, "liggghts_cpu_time_s": run_cpu + fill_cpu,
            "particle_steps": particle_steps, "workflow_wall_s": _workflow_wall_s(workdir),
            "verdicts": _verdicts(workdir)}


def _pull(a: float | None, a_err: float | None, b: float | None, b_err: float | None) -> float | None:
    if None in (a, a_err, b, b_err) or not (a_err > 0 or b_err > 0):
        return None
    return (a - b) / math.hypot(a_err, b_err)


def compare(on: dict, off: dict) -> dict:
    """The saving, and per case the pull of gamma0 and theta with sharing against without."""
    by_case = {r["case"]: r for r in off["cases"]}
    rows = []
    for shared in on["cases"]:
        alone = by_case[shared["case"]]
        rows.append({
            "case": shared["case"], "branched_from": shared["branched_from"],
            "gamma0_shared": shared["gamma0"], "gamma0_err_shared": shared["gamma0_err"],
            "gamma0_alone": alone["gamma0"], "gamma0_err_alone": alone["gamma0_err"],
            "gamma0_pull": _pull(shared["gamma0"], shared["gamma0_err"], alone["gamma0"], alone["gamma0_err"]),
            "theta_deg_shared": shared["theta_deg"], "theta_err_deg_shared": shared["theta_err_deg"],
            "theta_deg_alone": alone["theta_deg"], "theta_err_deg_alone": alone["theta_err_deg"],
            "theta_pull": _pull(shared["theta_deg"], shared["theta_err_deg"], alone["theta_deg"],
                                alone["theta_err_deg"]),
            "identical": shared["gamma0"] == alone["gamma0"] and shared["theta_deg"] == alone["theta_deg"],
        })
    saved = off["liggghts_cpu_time_s"] - on["liggghts_cpu_time_s"]
    branched = [r for r in on["cases"] if r["branched_from"]]
    fill_share = [r["steps_fill"] / r["steps_total"] for r in branched]
    groups = []
    for fill in on["fills"]:
        shared = fill["cpu_time_s"] + sum(r["run_cpu_time_s"] for r in on["cases"] if r["case"] in fill["cases"])
        alone = sum(by_case[case]["run_cpu_time_s"] for case in fill["cases"])
        groups.append({"fill": fill["fill"], "cases": fill["cases"], "cpu_time_s_shared": shared,
                       "cpu_time_s_unshared": alone, "cpu_saved_s": alone - shared,
                       "cpu_ratio_shared_over_unshared": shared / alone})
    # The cases that fill their own drum in both campaigns run the same steps: how far apart
    # their CPU seconds are is how much the machine's load moved the measurement.
    alone_cases = [r["case"] for r in on["cases"] if not r["branched_from"]]
    control = {
        "cases": alone_cases,
        "cpu_time_s_shared_campaign": sum(r["run_cpu_time_s"] for r in on["cases"] if r["case"] in alone_cases),
        "cpu_time_s_unshared_campaign": sum(by_case[case]["run_cpu_time_s"] for case in alone_cases),
        "one_rank_cpu_time_s_shared_campaign": sum(r["run_cpu_time_s"] for r in on["cases"]
                                                   if r["case"] in alone_cases and r["nprocs"] == 1),
        "one_rank_cpu_time_s_unshared_campaign": sum(by_case[case]["run_cpu_time_s"] for case in alone_cases
                                                     if by_case[case]["nprocs"] == 1),
    }
    return {
        "liggghts_cpu_time_s_shared": on["liggghts_cpu_time_s"],
        "liggghts_cpu_time_s_unshared": off["liggghts_cpu_time_s"],
        "fill_cpu_time_s": on["fill_cpu_time_s"],
        "cpu_saved_s": saved,
        "cpu_ratio_shared_over_unshared": on["liggghts_cpu_time_s"] / off["liggghts_cpu_time_s"],
        "particle_steps_shared": on["particle_steps"],
        "particle_steps_unshared": off["particle_steps"],
        "particle_steps_ratio": on["particle_steps"] / off["particle_steps"],
        "fills_saved": len(branched) - len(on["fills"]),
        "fill_share_of_a_branched_case_steps": fill_share,
        "groups": groups,
        "control": control,
        "verdicts_differ": sorted(k for k in on["verdicts"] if on["verdicts"][k] != off["verdicts"].get(k)),
        "cases": rows,
    }


def campaign_config(share_fills: bool, groups: list[str] | None = None) -> dict:
    """``config/config.yaml`` with ``dem.share_fills`` set, and only the campaign groups labelled `groups` if given."""
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    config["dem"]["share_fills"] = share_fills
    if groups is not None:
        known = [group["label"] for group in config["campaign"]["groups"]]
        unknown = sorted(set(groups) - set(known))
        if unknown:
            raise SystemExit(f"shared_fills.py: --groups: no group labelled {', '.join(unknown)} in "
                             f"config/config.yaml (it has {', '.join(known)})")
        config["campaign"]["groups"] = [g for g in config["campaign"]["groups"] if g["label"] in groups]
    return config


def write_off_config(path: Path) -> None:
    """``config/config.yaml`` with ``dem.share_fills: false``."""
    path.write_text(yaml.safe_dump(campaign_config(False), sort_keys=False))


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("shared", type=Path, nargs="?", help="the campaign folder run with dem.share_fills true")
    parser.add_argument("unshared", type=Path, nargs="?", help="the same campaign run with dem.share_fills false")
    parser.add_argument("-o", "--output", type=Path, help="write the JSON here (default: print it)")
    parser.add_argument("--write-off-config", type=Path, metavar="YAML",
                        help="write config/config.yaml with dem.share_fills false to YAML, and stop")
    parser.add_argument("--write-configs", type=Path, metavar="DIR",
                        help="write DIR/on.yaml and DIR/off.yaml (config/config.yaml, sharing on and off), and stop")
    parser.add_argument("--groups", type=lambda text: text.split(","), metavar="LABELS",
                        help="with --write-configs: keep only these campaign groups (comma-separated labels)")
    args = parser.parse_args(argv)
    if args.write_off_config is not None:
        write_off_config(args.write_off_config)
        return 0
    if args.write_configs is not None:
        configs = {name: campaign_config(share, args.groups) for name, share in (("on", True), ("off", False))}
        args.write_configs.mkdir(parents=True, exist_ok=True)
        for name, config in configs.items():
            (args.write_configs / f"{name}.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
        return 0
    if args.shared is None or args.unshared is None:
        parser.error("give the two campaign folders")
    for folder in (args.shared, args.unshared):
        if not (folder / "results" / "run_liggghts").is_dir():
            parser.error(f"{folder}: no results/run_liggghts folder there: not a campaign's workflow folder")
    if args.output is not None:
        check_output_path(args.output)
    on, off = campaign_cost(args.shared), campaign_cost(args.unshared)
    result = {"shared": on, "unshared": off, "comparison": compare(on, off)}
    if args.output is None:
        print(json.dumps(result, indent=2))
    else:
        write_json(args.output, result)
    c = result["comparison"]
    print(f"LIGGGHTS CPU: {c['liggghts_cpu_time_s_shared']:.0f} s shared (fills {c['fill_cpu_time_s']:.0f} s),"
          f" {c['liggghts_cpu_time_s_unshared']:.0f} s unshared: ratio {c['cpu_ratio_shared_over_unshared']:.3f},"
          f" {c['cpu_saved_s']:.0f} s saved", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
