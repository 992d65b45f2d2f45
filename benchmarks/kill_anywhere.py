"""Kill anywhere: SIGKILL the one-case smoke workflow inside each rule, run it again, compare with an uninterrupted run.

The campaign and the checks are those of ``drumflow/kill_anywhere.py``
(one smoke drum at Omega = 0.03, 346 grains, its fit and the campaign's
verdicts as targets). This script runs

1. the uninterrupted reference (seed 1), and again (seed 1): whether two
   uninterrupted LIGGGHTS runs give the same profiles byte for byte;
2. seeds 2 to 5: the seed-to-seed scatter of the profiles, as the largest
   and RMS pull (difference over combined standard error) between every two
   seeds, and the standard deviation of theta over the five seeds;
3. one trial per aim, each in a fresh folder: the workflow is killed with
   SIGKILL (the whole process group) a random time into the aimed rule,
   drawn uniformly over a share of that rule's duration in the reference
   run (from its Snakemake benchmark); what it left is checked (nothing that
   looks finished may be partial); it is run again (``--unlock``, then the
   same command); the final outputs are checked, and its profile compared
   with the reference's: byte for byte, and in pulls.

The aims: rendering, LIGGGHTS early (before its first restart file, most
likely) and three times late (past it, so that the run resumes),
coarse-graining, the case's fit and the campaign's fits. A kill counts as landed when Snakemake's log shows the
aimed rule still running at the kill; one that missed is tried again with
a shorter delay, up to three times.

Results: ``benchmarks/results/kill_anywhere.json``. About 15 minutes on 2
cores shared with other work.

Usage::

    .venv/bin/python benchmarks/kill_anywhere.py [--workdir /tmp/kill_anywhere] [--seed 1]
"""

from __future__ import annotations

import json
import random
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import yaml

from drumflow import kill_anywhere as kill
from drumflow_base.cli import ArgumentParser

ROOT = Path(__file__).resolve().parents[1]

AIMS = (
    ("render_deck", 0.0, 0.9),
    ("run_liggghts", 0.0, 0.25),
    ("run_liggghts", 0.4, 0.95),
    ("run_liggghts", 0.4, 0.95),
    ("run_liggghts", 0.4, 0.95),
    ("coarse_grain_profiles", 0.0, 0.9),
    ("fit_profile", 0.0, 0.9),
    ("judge_campaign", 0.0, 0.9),
)
"""(rule, lo, hi): the kill comes once the rule's job has used between lo and hi of its CPU seconds in the reference."""


def trial(index: int, rule: str, lo: float, hi: float, cpu: dict, rng: random.Random, base: Path,
          config: Path, reference: Path) -> dict:
    """One kill aimed at `rule`, the run after it and the comparison with the reference."""
    for attempt in range(3):
        workdir = base / f"trial{index}-{rule}-{attempt}"
        shutil.rmtree(workdir, ignore_errors=True)
        workdir.mkdir(parents=True)
        aim = rng.uniform(lo, hi) * cpu[rule] / (2**attempt)
        landing = kill.kill_during(workdir, config, rule, aim, "killed.log")
        if landing.landed:
            break
    after_kill = kill.unfinished_outputs(workdir, reference)
    parts = kill.part_files(workdir)
    started = time.monotonic()
    rerun = kill.run_again(workdir, config, "rerun.log")
    rerun_rules = sorted(set(kill.jobs(rerun)[0].values()))
    out = {
        "aim": rule, "attempts": attempt + 1, "kill": asdict(landing), "landed": landing.landed,
        "unfinished_after_kill": after_kill, "part_files_after_kill": parts,
        "rerun_rules": rerun_rules, "rerun_wall_s": time.monotonic() - started,
        "resumed_from": kill.resumed_from(workdir),
        "unfinished_at_end": kill.unfinished_outputs(workdir, reference),
        "profiles_identical": kill.same_bytes(workdir, reference),
        "distance": kill.profile_distance(workdir, reference),
        "theta_deg": kill.profile(workdir)[1]["theta_deg"],
    }
    print(f"trial {index} ({rule}): killed {landing.delay_s:.2f} s in ({landing.cpu_s:.2f} CPU-s), running {landing.running}, "
          f"resumed from {out['resumed_from']}, identical {out['profiles_identical']}, "
          f"max pull {out['distance']['velocity_rel_pull_max']:.2f}; "
          f"unfinished: {len(after_kill)} after the kill, {len(out['unfinished_at_end'])} at the end", flush=True)
    return out


def main(argv=None) -> int:
    parser = ArgumentParser(prog="kill_anywhere.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/kill_anywhere"),
                        help="emptied and filled with the runs: a new or empty folder, or one this script filled")
    parser.add_argument("--seed", type=int, default=1, help="seed of the random kill moments")
    parser.add_argument("--output", type=Path, default=ROOT / "benchmarks" / "results" / "kill_anywhere.json")
    args = parser.parse_args(argv)
    # Checked before the quarter of an hour of runs: the folder is deleted whole, the result written at the end.
    if args.workdir.exists() and not args.workdir.is_dir():
        parser.error(f"--workdir {args.workdir}: not a folder")
    if args.workdir.is_dir() and any(args.workdir.iterdir()) and not (args.workdir / "config-seed1.yaml").is_file():
        parser.error(f"--workdir {args.workdir}: holds files but no config-seed1.yaml, so it is not a folder this"
                     " script filled; it would be deleted whole: give a new or empty folder")
    if not args.output.parent.is_dir():
        parser.error(f"--output {args.output}: no folder {args.output.parent}")
    rng = random.Random(args.seed)
    base = args.workdir
    shutil.rmtree(base, ignore_errors=True)
    base.mkdir(parents=True)
    seeds = (1, 2, 3, 4, 5)
    configs = {seed: kill.write_config(base / f"config-seed{seed}.yaml", seed=seed) for seed in seeds}

    runs = {}
    for name, seed in [("seed1", 1), ("seed1-again", 1), *((f"seed{s}", s) for s in seeds[1:])]:
        runs[name] = base / name
        runs[name].mkdir()
        started = time.monotonic()
        kill.run_reference(runs[name], configs[seed])
        print(f"{name}: uninterrupted in {time.monotonic() - started:.0f} s", flush=True)
    reference = runs["seed1"]
    seconds = kill.rule_seconds(reference)
    cpu = kill.rule_cpu_seconds(reference)
    names = [f"seed{s}" for s in seeds]
    scatter = {f"{a}-{b}": kill.profile_distance(runs[a], runs[b]) for i, a in enumerate(names) for b in names[i + 1:]}
    theta = {name: kill.profile(runs[name])[1]["theta_deg"] for name in names}
    result = {
        "campaign": {"case": kill.CASE, "config": yaml.safe_load(configs[1].read_text())},
        "kill_moments_seed": args.seed,
        "reference_rule_seconds": seconds,
        "reference_rule_cpu_seconds": cpu,
        "uninterrupted_twice": {
            "profiles_identical": kill.same_bytes(reference, runs["seed1-again"]),
            "distance": kill.profile_distance(reference, runs["seed1-again"]),
        },
        "seed_scatter": scatter,
        "seed_theta_deg": theta,
        "seed_theta_sd_deg": float(np.std(list(theta.values()), ddof=1)),
        "reference_unfinished": kill.unfinished_outputs(reference),
        "trials": [trial(i, rule, lo, hi, cpu, rng, base, configs[1], reference)
                   for i, (rule, lo, hi) in enumerate(AIMS)],
    }
    for t in result["trials"]:
        t["theta_shift_deg"] = t.pop("theta_deg") - theta["seed1"]
    pulls = [v for d in scatter.values() for k, v in d.items() if k.endswith("_pull_max")]
    resumed = [t for t in result["trials"] if t["resumed_from"]]
    result["summary"] = {
        "stages_landed": sorted({rule for t in result["trials"] for rule in t["kill"]["running"]}),
        "unfinished_after_any_kill": sum(len(t["unfinished_after_kill"]) for t in result["trials"]),
        "unfinished_at_any_end": sum(len(t["unfinished_at_end"]) for t in result["trials"]),
        "not_resumed_and_identical": [t["profiles_identical"] for t in result["trials"] if not t["resumed_from"]],
        "resumed_identical": [t["profiles_identical"] for t in resumed],
        "seed_pull_max": max(pulls),
        "resumed_pull_max": max((v for t in resumed for k, v in t["distance"].items() if k.endswith("_pull_max")),
                                default=None),
        "seed_theta_sd_deg": result["seed_theta_sd_deg"],
        "resumed_theta_shift_deg": [t["theta_shift_deg"] for t in resumed],
    }
    args.output.write_text(json.dumps(result, indent=2) + "\n")
    hit = sorted({t["aim"] for t in result["trials"] if t["landed"]})
    print(f"wrote {args.output}: {len(result['trials'])} trials, landed in {', '.join(hit)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
