"""What averaging until the errors are met saves on the demo: CPU, where each run stopped, and the verdicts.

Reads two finished workflow folders: the demo as given (``config/config.yaml``)
and the demo averaging until its errors are met (``benchmarks/until_error.yaml``:
gamma0 to 5% and theta to 1%, at most the demo's 2.6 s). Up to its stop each
run of the second follows the first's trajectory step for step (the decks
differ only in ``phases.average``), so the comparison is paired. Writes
``benchmarks/results/until_error.csv`` (one row per case) and
``until_error.json`` (the totals, each claim's verdict in both, and the
saving the same rule would have given for other targets, replayed from
each run's recorded checks).

Usage::

    .venv/bin/snakemake --cores 2 --configfile config/config.yaml --directory /work/share-on
    .venv/bin/snakemake --cores 2 --configfile benchmarks/until_error.yaml --directory /work/until-error-run
    .venv/bin/python benchmarks/until_error.py /work/share-on /work/until-error-run
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import check_output_path
from drumflow_base.run_record import read_diagnostics, read_scene

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"


def _cases(workdir: Path) -> dict[str, str]:
    """The campaign's cases, by their name without the campaign prefix."""
    from advised_goal import judged

    table = judged(workdir, "cases.csv")
    campaign = table.parent.name
    with table.open(newline="") as handle:
        return {row["case"].removeprefix(campaign + "_"): row["case"] for row in csv.DictReader(handle)}


def _case_row(workdir: Path, case: str) -> dict:
    from tradeoff import dem_cpu

    run = workdir / "results" / "run_liggghts" / case
    diagnostics = read_diagnostics(run, require=("steps_done", "atoms"))
    fit = json.loads((workdir / "results" / "fit_profile" / case / "fit.json").read_text())
    values = fit.get("fit") or {}
    stop = diagnostics.average_stop or {}
    scene = read_scene(workdir / "results" / "render_deck" / case, require=("steps", "timestep_si"))
    steps = scene.steps
    average = (diagnostics.steps_done - steps.fill - steps.transient) * scene.timestep_si
    source = run / "fill_source.json"
    fill_key = json.loads(source.read_text())["fill_key"] if source.exists() else None
    fill_shared = fill_key is not None
    return {
        "fill_key": fill_key,
        "cpu_s": dem_cpu(workdir, case, diagnostics),
        # the work done, exact and free of the machine's load: grains x steps, the fill's only if run here
        "particle_steps": diagnostics.atoms * (diagnostics.steps_done - (steps.fill if fill_shared else 0)),
        "fill_particle_steps": diagnostics.atoms * steps.fill if fill_shared else 0,
        "check_cpu_s": stop.get("check_cpu_time_s", 0.0),
        "average_s": average,
        "stopped": bool(stop.get("stopped", False)),
        "met": stop.get("met"),
        "gamma0": values.get("gamma0", math.nan),
        "gamma0_err": values.get("gamma0_err", math.nan),
        "theta_deg": fit.get("theta_deg", math.nan),
        "theta_err_deg": fit.get("theta_err_deg", math.nan),
    }


REPLAY_TARGETS = [{"gamma0": g, "theta": t} for g in (0.03, 0.05, 0.1) for t in (0.01, 0.015, 0.02, 0.03)]
"""Targets the recorded checks are replayed against (each run's checks up to its stop; runs that ran to max hold
every check, so any looser target than theirs is replayed exactly)."""


def replay(diagnostics: dict, scene: dict, targets: dict, confirm: int = 2) -> int | None:
    """The step at which the runner's rule would have stopped a run for `targets`, from its recorded checks.

    None when the record cannot tell: the run stopped at its own target
    before `targets` were met, so the later checks were never made.
    """
    stop = diagnostics["average_stop"]
    total = scene["steps"]["total"]
    streak = 0
    for check in stop["checks"]:
        errors = check.get("errors") or {}
        met = check.get("steady") and all(errors.get(name) is not None and errors[name] <= limit
                                          for name, limit in targets.items())
        streak = streak + 1 if met else 0
        if streak >= confirm and check["step"] < total:
            return check["step"]
    return total if not stop["stopped"] else None


def _replayed_steps(diagnostics: dict, step: int) -> int:
    """The run's particle-steps up to `step`, from its first step (a branched case's: its shared fill's)."""
    first = max(diagnostics.get("resumed_from") or [0])
    return diagnostics["atoms"] * (step - first)


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("given", type=Path, help="the demo's workflow folder")
    parser.add_argument("until", type=Path, help="benchmarks/until_error.yaml's workflow folder")
    parser.add_argument("--output-dir", type=Path, default=OUT)
    args = parser.parse_args(argv)
    check_output_path(args.output_dir / "until_error.json")
    from advised_goal import verdicts

    try:
        given_cases, until_cases = _cases(args.given), _cases(args.until)
        missing = sorted(set(given_cases) - set(until_cases))
        if missing:
            raise ValueError(f"{args.until}: no case {', '.join(missing)} (the cases of {args.given})")
        rows = []
        for name in sorted(given_cases):
            a, b = _case_row(args.given, given_cases[name]), _case_row(args.until, until_cases[name])
            rows.append({
                "case": name,
                **{f"{k}_given": v for k, v in a.items() if k not in ("stopped", "met", "check_cpu_s")},
                "steps_ratio": b["particle_steps"] / a["particle_steps"],
                **{f"{k}_until": v for k, v in b.items()},
                "cpu_ratio": b["cpu_s"] / a["cpu_s"],
                # the full run's value against the stopped run's claimed error: within it, as it should be?
                "gamma0_shift_in_err": (b["gamma0"] - a["gamma0"]) / b["gamma0_err"],
                "theta_shift_in_err": (b["theta_deg"] - a["theta_deg"]) / b["theta_err_deg"],
            })
        given_verdicts, until_verdicts = verdicts(args.given), verdicts(args.until)
    except (OSError, KeyError, ValueError, DrumflowError) as exc:
        print(f"error: until_error.py: not two finished campaigns: {exc}", file=sys.stderr)
        return 2
    args.output_dir.mkdir(parents=True, exist_ok=True)
    with (args.output_dir / "until_error.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()} for row in rows)
    # a shared fill's work once per fill (its cases all hold the same count)
    fills = {(r["fill_key_given"], r["fill_particle_steps_given"]) for r in rows if r["fill_key_given"]}
    fill_work = sum(work for _, work in fills)
    steps_given = sum(r["particle_steps_given"] for r in rows) + fill_work
    steps_until = sum(r["particle_steps_until"] for r in rows) + fill_work
    total_given = sum(r["cpu_s_given"] for r in rows)
    total_until = sum(r["cpu_s_until"] + r["check_cpu_s_until"] for r in rows)
    claims = {claim: {"given": row["verdict"], "until": until_verdicts.get(claim, {}).get("verdict", ""),
                      "measured_given": row["measured"], "measured_until": until_verdicts.get(claim, {}).get("measured")}
              for claim, row in given_verdicts.items()}
    summary = {
        "given": str(args.given), "until": str(args.until),
        "cpu_s_given": total_given,
        "cpu_s_until": total_until,
        "check_cpu_s_until": sum(r["check_cpu_s_until"] for r in rows),
        "cpu_ratio": total_until / total_given,
        "particle_steps_given": steps_given, "particle_steps_until": steps_until,
        "particle_steps_ratio": steps_until / steps_given,
        "cases_stopped": sum(r["stopped_until"] for r in rows), "cases": len(rows),
        "same_verdicts": all(c["given"] == c["until"] for c in claims.values()),
        "claims": claims,
    }
    replays = []
    for targets in REPLAY_TARGETS:
        work, stopped, known = fill_work, 0, True
        for name in sorted(until_cases):
            case = until_cases[name]
            diagnostics = read_diagnostics(args.until / "results" / "run_liggghts" / case).data
            scene = read_scene(args.until / "results" / "render_deck" / case, require=("steps",)).derived
            step = replay(diagnostics, scene, targets)
            if step is None:
                known = False
                break
            stopped += step < scene["steps"]["total"]
            work += _replayed_steps(diagnostics, step)
        if known:
            replays.append({"targets": targets, "particle_steps": work, "particle_steps_ratio": work / steps_given,
                            "cases_stopped": stopped})
    summary["replayed"] = replays
    (args.output_dir / "until_error.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k not in ("claims", "replayed")}, indent=2))
    for entry in replays:
        print(f"replayed {entry['targets']}: work x{entry['particle_steps_ratio']:.3f},"
              f" {entry['cases_stopped']} cases stopped")
    for row in rows:
        print(f"{row['case']:32s} cpu {row['cpu_s_given']:7.1f} -> {row['cpu_s_until']:7.1f}"
              f" avg {row['average_s_given']:.2f} -> {row['average_s_until']:.2f} s"
              f" gamma0 {row['gamma0_given']:.3f} -> {row['gamma0_until']:.3f} ({row['gamma0_shift_in_err']:+.2f} err)"
              f" theta {row['theta_deg_given']:.2f} -> {row['theta_deg_until']:.2f} ({row['theta_shift_in_err']:+.2f} err)"
              f" work x{row['steps_ratio']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
