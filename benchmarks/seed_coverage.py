"""Does one run's gamma0 error bar cover what another seed of the same setting gives?

Two measurements, both on runs already made:

1. **Between seeds.** From the trade-off campaign's runs
   (``benchmarks/results/tradeoff_runs.csv``: each run's gamma0 and the fit's
   claimed error), every run of a setting with three or more seeds is
   compared with the mean of that setting's other seeds. Its pull is the
   difference over the claimed error of the run combined with that of the
   others' mean. Honest errors give pulls of rms 1, 95% within 1.96.
2. **Within a run.** Each run's steady window (from its profile sidecar) is
   cut into four equal sub-windows; each is coarse-grained
   (``python -m postproc profiles --start-frame --stop-frame``, with the
   settings in the run's profile sidecar) and fitted (``python -m model fit``,
   with the form and wall margin of the run's fit). The standard error of the sub-windows' mean
   gamma0 (and theta), sd / 2, is set against the whole window's claimed
   error: that checks the block errors of the time average alone.

Usage::

    .venv/bin/python benchmarks/seed_coverage.py \\
        --runs /work/tradeoff-timestep-run 'tradeoff_timestep_timestep_fraction0.15_seed*'

writes benchmarks/results/seed_coverage.json (``-o`` to change it). With no
``--runs`` only the first measurement is made, in a second. The sub-window
profiles go to a temporary folder.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow.campaign.tradeoff import seed_pulls
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path, write_json

REPO = Path(__file__).resolve().parents[1]
RUNS_CSV = REPO / "benchmarks" / "results" / "tradeoff_runs.csv"
OUTPUT = REPO / "benchmarks" / "results" / "seed_coverage.json"
SUB_WINDOWS = 4


def _scatter_over_claimed(values: np.ndarray, claimed: np.ndarray) -> float:
    """The values' standard deviation over the rms of their claimed errors: about 1 when the errors are whole."""
    return float(np.std(values, ddof=1) / math.sqrt(np.mean(np.square(claimed))))


def between_seeds(runs: pd.DataFrame) -> dict:
    """Leave-one-out pulls of each run's gamma0 from its setting's other seeds, in the claimed errors."""
    pulls, settings = [], []
    for (knob, value), group in runs.groupby(["knob", "value"], sort=True):
        group = group.dropna(subset=["gamma0", "gamma0_claimed_err"])
        n = len(group)
        if n < 3:
            continue
        x = group["gamma0"].to_numpy(float)
        err = group["gamma0_claimed_err"].to_numpy(float)
        pulls.extend(seed_pulls(x, err))
        settings.append({"knob": knob, "value": str(value), "seeds": n,
                         "scatter_over_claimed": _scatter_over_claimed(x, err)})
    pulls = np.asarray(pulls)
    ratios = np.array([s["scatter_over_claimed"] for s in settings])
    return {
        "source": str(RUNS_CSV.relative_to(REPO)),
        "settings": len(settings), "runs": int(pulls.size),
        "rms_pull": float(np.sqrt(np.mean(pulls**2))),
        "coverage_95": float(np.mean(np.abs(pulls) < 1.96)),
        "coverage_68": float(np.mean(np.abs(pulls) < 1.0)),
        "scatter_over_claimed_median": float(np.median(ratios)),
        "scatter_over_claimed_rms": float(np.sqrt(np.mean(ratios**2))),
        "per_setting": settings,
    }


def _run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()
        sys.exit(f"seed_coverage: {' '.join(command[:4])} ... failed: {tail[-1] if tail else done.returncode}")


#: The coarse-graining settings of a profile sidecar that ``python -m postproc profiles`` takes as flags.
SETTING_FLAGS = ("strip_half_width", "kernel", "kernel_width", "spacing", "deep_depth", "wall_clearance",
                 "rotation_fit", "fit_half_length", "column_width", "surface_reference", "z_top")


def _fit(dumps: Path, rundir: Path, start: int, stop: int, out: Path, settings: dict, fit: dict) -> dict:
    """Coarse-grain frames start..stop with the run's own settings and fit as its workflow did: gamma0 and theta."""
    python = sys.executable
    flags = [f"--{name.replace('_', '-')}={settings[name]}" for name in SETTING_FLAGS if settings.get(name) is not None]
    _run([python, "-m", "postproc", "profiles", str(dumps), "--scene", str(rundir), *flags,
          "--start-frame", str(start), "--stop-frame", str(stop), "-o", str(out.with_suffix(".csv")), "-q"])
    _run([python, "-m", "model", "fit", str(out.with_suffix(".csv")), "-o", str(out.with_suffix(".fit.json")),
          f"--form={fit['form']}", f"--wall-margin={fit['wall_margin']}"])
    fitted = json.loads(out.with_suffix(".fit.json").read_text())["fit"]
    if fitted is None:
        sys.exit(f"seed_coverage: {out.with_suffix('.csv')} could not be fitted")
    sidecar = json.loads(out.with_suffix(".json").read_text())
    return {"gamma0": fitted["gamma0"], "gamma0_err": fitted["gamma0_err"],
            "theta_deg": sidecar["theta_deg"], "theta_err_deg": sidecar["theta_err_deg"]}


def _fit_settings(results: Path, case: str) -> dict:
    """The form and wall margin the workflow fitted `case` with: from its fit record, else from its campaign's judge."""
    fitted = results / "fit_profile" / case / "fit.json"
    if fitted.is_file():
        return json.loads(fitted.read_text())
    for campaign in sorted((results / "judge_campaign").glob("*/campaign.json")):
        judged = json.loads(campaign.read_text())
        if any(c.get("case") == case for c in judged.get("cases", [])):
            return {"form": judged["form"], "wall_margin": judged["wall_margin"]}
    sys.exit(f"seed_coverage: neither {fitted} nor a judged campaign holding {case}: fit the run first")


def within_runs(workdir: Path, pattern: str) -> dict:
    """Sub-window scatter of gamma0 and theta against the whole window's claimed errors, run by run."""
    results = workdir / "results"
    cases = sorted(p.name for p in (results / "run_liggghts").glob(pattern) if p.is_dir())
    if not cases:
        sys.exit(f"seed_coverage: no run folder matches {pattern!r} under {results / 'run_liggghts'}")
    rows = []
    with tempfile.TemporaryDirectory(prefix="seed-coverage-") as tmp:
        for k, case in enumerate(cases, 1):
            sidecar = results / "coarse_grain_profiles" / case / "profiles.json"
            if not sidecar.is_file():
                sys.exit(f"seed_coverage: {sidecar} is missing: coarse-grain the run first")
            meta = json.loads(sidecar.read_text())
            fit = _fit_settings(results, case)
            start, stop = int(meta["window"]["start_frame"]), int(meta["window"]["stop_frame"])
            rundir = results / "run_liggghts" / case
            args = (meta["settings"], fit)
            whole = _fit(rundir / "dumps", rundir, start, stop, Path(tmp) / f"{case}.whole", *args)
            bounds = [start + (stop - start) * j // SUB_WINDOWS for j in range(SUB_WINDOWS + 1)]
            subs = [_fit(rundir / "dumps", rundir, a, b, Path(tmp) / f"{case}.{j}", *args)
                    for j, (a, b) in enumerate(itertools.pairwise(bounds))]
            row = {"case": case, "frames": [start, stop], **whole}
            for name, err in (("gamma0", "gamma0_err"), ("theta_deg", "theta_err_deg")):
                values = [sub[name] for sub in subs]
                row[f"sub_window_{name}"] = values
                row[f"sub_window_{name}_se_over_claimed"] = float(np.std(values, ddof=1) / math.sqrt(SUB_WINDOWS)
                                                                   / whole[err])
            rows.append(row)
            print(f"[{k}/{len(cases)}] {case}: gamma0 {whole['gamma0']:.4f} +- {whole['gamma0_err']:.4f},"
                  f" theta {whole['theta_deg']:.2f} +- {whole['theta_err_deg']:.2f} deg; the sub-windows' scatter"
                  f" is {row['sub_window_gamma0_se_over_claimed']:.2f} and"
                  f" {row['sub_window_theta_deg_se_over_claimed']:.2f} of those errors", flush=True)
    summary = {"runs": str(workdir), "pattern": pattern, "sub_windows": SUB_WINDOWS, "per_run": rows}
    for name, err in (("gamma0", "gamma0_err"), ("theta_deg", "theta_err_deg")):
        ratios = np.array([r[f"sub_window_{name}_se_over_claimed"] for r in rows])
        values = np.array([r[name] for r in rows])
        claimed = np.array([r[err] for r in rows])
        summary[f"{name}_sub_window_se_over_claimed_rms"] = float(np.sqrt(np.mean(ratios**2)))
        summary[f"{name}_seed_scatter_over_claimed"] = _scatter_over_claimed(values, claimed) if len(rows) > 1 else None
    return summary


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs=2, metavar=("WORKDIR", "PATTERN"),
                        help="a workflow folder and a glob of its run folders, for the sub-window measurement")
    parser.add_argument("-o", "--output", type=Path, default=OUTPUT)
    args = parser.parse_args(argv)
    if not RUNS_CSV.is_file():
        parser.error(f"{RUNS_CSV} is missing")
    if args.runs and not (Path(args.runs[0]) / "results" / "run_liggghts").is_dir():
        parser.error(f"--runs {args.runs[0]}: no results/run_liggghts folder there")
    check_output_path(args.output)
    summary = {"between_seeds": between_seeds(pd.read_csv(RUNS_CSV))}
    b = summary["between_seeds"]
    print(f"between seeds: {b['runs']} runs of {b['settings']} settings; rms pull {b['rms_pull']:.2f},"
          f" {b['coverage_95']:.0%} within 1.96 (95% if the claimed errors were whole)")
    if args.runs:
        workdir, pattern = Path(args.runs[0]), args.runs[1]
        summary["within_runs"] = w = within_runs(workdir, pattern)
        for name in ("gamma0", "theta_deg"):
            seeds = w[f"{name}_seed_scatter_over_claimed"]
            print(f"within runs, {name}: sub-window scatter / claimed error, rms"
                  f" {w[f'{name}_sub_window_se_over_claimed_rms']:.2f} over {len(w['per_run'])} run(s)"
                  + ("" if seeds is None else f"; their seed scatter / claimed {seeds:.2f}"))
    write_json(args.output, summary)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
