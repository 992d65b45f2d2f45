"""One paper-scale case at the advised settings: its cost against the goal's 1.5 core-hours, and what it measured.

Reads a finished workflow folder of one case (``benchmarks/paper_until_error.yaml``
or ``benchmarks/paper_advised.yaml``) and writes one JSON: the estimates of
``python -m dem_cases check`` for the scene as run and as ``config/paper.yaml``
gives it, the CPU the run took (the runner's ``cpu_time_s``, LIGGGHTS and its
ranks from the kernel's accounting) in core-hours, where an averaging run that
stops at its errors stopped, whether the profile was steady, and the fitted
quantities with their errors.

Usage (the run takes about 45 min alone on two cores)::

    .venv/bin/snakemake --cores 2 --configfile benchmarks/paper_until_error.yaml \\
        --set-threads run_liggghts=2 --directory /work/paper-until-error \\
        results/judge_campaign/paperuntil/campaign.json
    .venv/bin/python benchmarks/paper_case.py /work/paper-until-error benchmarks/paper_until_error.yaml \\
        -o benchmarks/results/advised/paper_until_error.json
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path, write_json
from drumflow_base.run_record import read_diagnostics, read_scene

ROOT = Path(__file__).resolve().parents[1]
GOAL_CORE_HOURS = 1.5
"""The goal of issue 11: one paper-scale case within 1.5 core-hours."""


def _estimate(scene_dict: dict) -> float:
    from dem_cases.regimes import estimate_cost
    from dem_cases.spec import parse_scene

    return estimate_cost(parse_scene(scene_dict)).core_hours


def _as_given(case_scene: dict) -> dict:
    """The same case with config/paper.yaml's own phases and time step (the settings the advice replaced)."""
    import yaml

    from dem_cases.spec import builtin_scene
    from drumflow.campaign.cases import apply_overrides

    paper = yaml.safe_load((ROOT / "config" / "paper.yaml").read_text())
    [group] = paper["campaign"]["groups"]
    given = {dotted: value for dotted, value in (group.get("set") or {}).items()
             if dotted.startswith("phases.") or dotted == "numerics.timestep_fraction"}
    base = yaml.safe_load(builtin_scene(group["scene"]).read_text())
    given.setdefault("numerics.timestep_fraction", base["numerics"]["timestep_fraction"])
    return apply_overrides(case_scene, given, source="config/paper.yaml")


def summarize(workdir: Path, config: str) -> dict:
    """The summary of the single case of a finished workflow folder."""
    runs = sorted((workdir / "results" / "run_liggghts").glob("*/diagnostics.json"))
    if len(runs) != 1:
        raise SystemExit(f"paper_case.py: {workdir}: expected one finished run_liggghts case, found {len(runs)}")
    case = runs[0].parent.name
    diagnostics = read_diagnostics(runs[0], require=("cpu_time_s", "atoms", "steps_done", "steps_total",
                                                        "wall_time_s", "nprocs"))
    scene = read_scene(workdir / "results" / "render_deck" / case).as_dict()
    fit_path = workdir / "results" / "fit_profile" / case / "fit.json"
    if fit_path.exists():  # the case's own fit (Eq. 11)
        fit = json.loads(fit_path.read_text())
        values = fit.get("fit") or {}
        creep = (values.get("regimes") or {}).get("exponential") or {}
    else:  # a run to the campaign's verdicts only: the judge's record of the case
        judged = [c for path in sorted((workdir / "results" / "judge_campaign").glob("*/campaign.json"))
                  for c in json.loads(path.read_text())["cases"] if c["case"] == case]
        if len(judged) != 1:
            raise SystemExit(f"paper_case.py: {workdir}: no {fit_path.relative_to(workdir)} and"
                             f" {len(judged)} judged campaigns hold {case}: fit or judge the case first")
        fit = values = creep = judged[0]
    stop = diagnostics.average_stop or {}
    cpu = diagnostics.cpu_time_s
    bench = workdir / "results" / "benchmarks" / "run_liggghts" / f"{case}.tsv"
    try:
        with bench.open(newline="") as handle:
            snakemake_cpu = float(list(csv.DictReader(handle, delimiter="\t"))[-1]["cpu_time"])
    except (OSError, IndexError, KeyError, ValueError) as exc:
        raise SystemExit(f"paper_case.py: {bench}: not a Snakemake benchmark with a cpu_time ({exc!r})") from None
    work = diagnostics.atoms * diagnostics.steps_done
    return {
        "config": config,
        "case": case,
        "phases": scene["scene"]["phases"],
        "estimate_core_hours_most": _estimate(scene["scene"]),
        "as_given_estimate_core_hours": _estimate(_as_given(scene["scene"])),
        "goal_core_hours": GOAL_CORE_HOURS,
        "cpu_time_s": cpu,
        "core_hours": cpu / 3600.0,
        "within_goal": cpu / 3600.0 <= GOAL_CORE_HOURS,
        "snakemake_benchmark_cpu_time": snakemake_cpu,
        "wall_time_s": diagnostics.wall_time_s,
        "particle_steps": work,
        "particle_steps_per_core_second": work / cpu,
        "nprocs": diagnostics.nprocs,
        "atoms": diagnostics.atoms,
        "steps_done": diagnostics.steps_done,
        "steps_total": diagnostics.steps_total,
        "average_stop": {k: stop.get(k) for k in ("until_error", "met", "stopped", "average_time", "average_time_max",
                                                  "check_cpu_time_s")} if stop else None,
        "checks": [{k: c.get(k) for k in ("step", "frames", "frames_used", "steady", "stop", "errors")} for c in stop.get("checks", [])],
        "flow_regime": diagnostics.flow_regime,
        "steady": fit.get("steady"),
        "steady_reason": fit.get("steady_reason"),
        "status": fit.get("status"),
        # what the fit did not give is null in the JSON
        "gamma0": values.get("gamma0"),
        "gamma0_err": values.get("gamma0_err"),
        "lam": values.get("lam"),
        "lam_err": values.get("lam_err"),
        "theta_deg": fit.get("theta_deg"),
        "theta_err_deg": fit.get("theta_err_deg"),
        "decay_length": creep.get("decay_length"),
        "decay_length_err": creep.get("decay_length_err"),
    }


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("workdir", type=Path, help="the finished workflow folder of one case")
    parser.add_argument("config", help="the campaign config it ran (recorded, not read)")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    check_output_path(args.output)
    summary = summarize(args.workdir, args.config)
    write_json(args.output, summary)
    print(f"{summary['case']}: {summary['core_hours']:.3f} core-hours (goal {GOAL_CORE_HOURS}), steady "
          f"{summary['steady']}, fit {summary['status']}, gamma0 {summary['gamma0']} +- {summary['gamma0_err']}, "
          f"theta {summary['theta_deg']} +- {summary['theta_err_deg']} deg")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
