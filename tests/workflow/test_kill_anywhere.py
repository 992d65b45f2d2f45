"""Kill anywhere: the one-case smoke workflow, SIGKILLed in LIGGGHTS and again in the profiles or a fit.

The checks and the campaign are in ``drumflow/kill_anywhere.py``. An
uninterrupted run is the reference; a second run of the same config and
seed is killed with SIGKILL at a random point of run_liggghts, started again
and killed at a random point of coarse_grain_profiles or fit_profile, then
run to the end. A point is a fraction of the CPU seconds the rule's job
used in the reference, so that it falls inside the job whatever else the
machine is running. After each kill nothing under results/ may look finished
that is not; at the end the profile must equal the reference's byte for
byte when LIGGGHTS ran from step 0 in one go (it is deterministic: two
uninterrupted runs give the same bytes), and lie within the seed-to-seed
scatter when it resumed from a restart (a resumed run departs from the
uninterrupted one in the rounding, then chaotically). The moments are drawn
afresh each run; ``DRUMFLOW_KILL_SEED`` repeats one. The six-trial version
covering rendering and the campaign's fits too is ``benchmarks/kill_anywhere.py``.
"""

import os
import random

import pytest

from drumflow import kill_anywhere as kill
from drumflow_base.profile_table import PROFILE_COLUMNS

pytestmark = [pytest.mark.workflow, pytest.mark.dem]

PULL_MAX = 5.0
"""Largest pull (difference over combined standard error) of a resumed run's velocity or volume fraction, per depth.

Measured (benchmarks/results/kill_anywhere.json, 21 depths): between two of
five seeds up to 4.5; resumed against uninterrupted up to 3.1.
"""
THETA_PULL_MAX = 3.0
"""Largest pull of a resumed run's theta: between seeds up to 2.97, resumed up to 0.37."""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("kill-reference")
    config = kill.write_config(workdir / "config.yaml")
    kill.run_reference(workdir, config)
    assert kill.unfinished_outputs(workdir) == []
    return workdir, config


def test_killed_in_liggghts_and_in_the_profiles_or_a_fit_it_leaves_nothing_half_done_and_the_same_profile(
        reference, tmp_path):
    ref, config = reference
    seed = int(os.environ.get("DRUMFLOW_KILL_SEED", random.SystemRandom().randrange(2**31)))
    rng = random.Random(seed)
    cpu = kill.rule_cpu_seconds(ref)
    where = f"(DRUMFLOW_KILL_SEED={seed} repeats these moments)"

    first = kill.kill_during(tmp_path, config, "run_liggghts", rng.uniform(0.05, 0.7) * cpu["run_liggghts"],
                             "first.log")
    assert first.landed, f"run_liggghts had ended before the kill: {first} {where}"
    assert not first.survivors, f"processes outlived the kill: {first.survivors} {where}"
    assert kill.unfinished_outputs(tmp_path, ref) == [], where

    later = rng.choice(("coarse_grain_profiles", "fit_profile"))
    second = kill.kill_during(tmp_path, config, later, rng.uniform(0.0, 0.6) * cpu[later], "second.log")
    assert second.landed, f"{later} had ended before the kill: {second} {where}"
    assert kill.unfinished_outputs(tmp_path, ref) == [], where

    kill.run_again(tmp_path, config, "third.log")
    assert kill.unfinished_outputs(tmp_path, ref) == [], where
    if not kill.resumed_from(tmp_path):
        assert kill.same_bytes(tmp_path, ref), f"LIGGGHTS ran from step 0, yet the profile differs {where}"
    else:
        distance = kill.profile_distance(tmp_path, ref)
        assert distance["rows"] >= 0.9 * distance["rows_b"], distance
        for name, limit in (("velocity_rel_pull_max", PULL_MAX), ("volume_fraction_pull_max", PULL_MAX),
                            ("theta_pull", THETA_PULL_MAX)):
            assert distance[name] <= limit, f"{name} = {distance[name]:.2f}: {distance} {where}"


def test_the_check_finds_each_kind_of_half_done_file(tmp_path):
    """unfinished_outputs itself can fail: a cut JSON, a profile without its sidecar, a run short of its steps, a deck
    without its files, a cut table."""
    results = tmp_path / "results"
    for folder in ("render_deck/c", "run_liggghts/c/dumps", "coarse_grain_profiles/c", "fit_profile/c",
                   "judge_campaign/k", "benchmarks/fit_profile"):
        (results / folder).mkdir(parents=True)
    (results / "render_deck/c/scene.json").write_text("{}")
    (results / "run_liggghts/c/diagnostics.json").write_text('{"steps_done": 10, "steps_total": 20}')
    (results / "coarse_grain_profiles/c/profiles.csv").write_text(",".join(PROFILE_COLUMNS) + "\n" + ",".join(["1"] * 9))
    (results / "fit_profile/c/fit.json").write_text('{"status": "fit')
    (results / "judge_campaign/k/verdicts.csv").write_text("claim_id,verdict\ncreep_length\n")
    (results / "benchmarks/fit_profile/c.tsv").write_text("s\th:m:s\n")
    (results / "fit_profile/c/.fit.json.abc.part").write_text("{")
    problems = "\n".join(kill.unfinished_outputs(tmp_path))
    for expected in ("fit.json: not whole JSON", "profiles.json: no such sidecar", "diagnostics.json: 10 of 20 steps",
                     "scene.json: written, but in.drum is missing", "verdicts.csv: not a whole table",
                     "c.tsv: not a whole table", "finished, but its dumps do not read"):
        assert expected in problems, problems
    assert ".part" not in problems and kill.part_files(tmp_path) == ["results/fit_profile/c/.fit.json.abc.part"]
