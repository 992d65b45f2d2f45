"""The smoke campaign end to end: killed mid-run and resumed, then its report, checked in Chromium.

One module-scoped run serves every test here: Snakemake is started on the
smoke campaign, interrupted (SIGINT to its process group, as Ctrl-C does)
once one case has finished and another is part-way through LIGGGHTS with a
restart file it can resume from, and started again; the second run must
finish without recomputing the finished case and must resume the
interrupted one from its restart file. How long it takes is measured in
benchmarks, not asserted here.
"""

import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from dem_cases.runner import merged_rows, newest_complete_restart, previous_logs
from tests.workflow.workflow_helpers import CONFIG_DIR, run_snakemake, snakemake_command

pytestmark = [pytest.mark.workflow, pytest.mark.dem]

CONFIG = CONFIG_DIR / "smoke.yaml"
RULES = ("render_deck", "run_liggghts", "coarse_grain_profiles", "draw_drum", "fit_profile", "plot_case")


def _finished_runs(log_text: str) -> list[str]:
    """Cases whose run_liggghts job Snakemake reported finished, from its log."""
    cases, finished = {}, set()
    for block in re.split(r"\n(?=\[)", log_text):
        job = re.search(r"jobid: (\d+)", block)
        if "rule run_liggghts:" in block and job and "case=" in block:
            cases[job[1]] = re.search(r"wildcards: case=(\S+)", block)[1]
        finished.update(re.findall(r"Finished jobid: (\d+) \(Rule: run_liggghts\)", block))
    return sorted(cases[j] for j in finished if j in cases)


def resumable_step(rundir: Path, rows=None) -> int | None:
    """The step a run folder would resume from if stopped now: its newest complete restart, by the runner's rule.

    A restart file counts only once LIGGGHTS has logged a thermo line at or
    after its step (:func:`dem_cases.runner.newest_complete_restart`): a run
    stopped before that starts again from step 0. What is on disk now stays
    on disk through the interrupt, so a step seen here is one the resumed
    run starts from (or later). `rows` are the folder's logged thermo rows,
    if already read.
    """
    rows = merged_rows(previous_logs(rundir))[0] if rows is None else rows
    restart = newest_complete_restart(rundir, rows[-1].step if rows else -1)
    return None if restart is None else restart[0]


def _interruptible(rundir: Path) -> bool:
    """True when a run folder has a restart to resume from and is at most 80% through its steps.

    A case close to its end may finish while the interrupt is on its way (as
    happened under two xdist workers), so only one well short of it is
    interrupted.
    """
    try:
        total = json.loads((rundir / "scene.json").read_text())["derived"]["steps"]["total"]
    except (OSError, ValueError, KeyError):
        return False
    rows, _, _ = merged_rows(previous_logs(rundir))
    return bool(rows) and rows[-1].step < 0.8 * total and resumable_step(rundir, rows) is not None


def _interrupt_mid_run(workdir: Path, timeout: float = 240.0) -> dict:
    """Start the smoke campaign and interrupt it once a case is done and another one half-way.

    A case counts as done once Snakemake has logged its run_liggghts job as
    finished: one whose diagnostics.json has just appeared may still be
    caught by the interrupt and then, rightly, run again. A case counts as
    half-way once it has a restart file to resume from (:func:`resumable_step`);
    interrupted before that, under load, it started again from step 0 and
    the resume test failed for want of a restart rather than of a resume.
    """
    command = snakemake_command(workdir, "--cores", "2", "--configfile", str(CONFIG))
    log_path = workdir / "first-run.log"
    log = log_path.open("w")
    process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, cwd=workdir)
    runs = workdir / "results" / "run_liggghts"
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            done = _finished_runs(log_path.read_text())
            running = [p for p in runs.glob("*") if p.name not in done and not (p / "diagnostics.json").exists()
                       and _interruptible(p)]
            if done and running:
                os.killpg(process.pid, signal.SIGINT)
                process.wait(timeout=60)
                # A running case may still finish while the interrupt is on its way.
                finished = _finished_runs(log_path.read_text())
                interrupted = [p.name for p in running if p.name not in finished]
                assert interrupted, f"every running case finished before the interrupt: {finished}"
                return {"done": finished, "interrupted": interrupted[0],
                        "mtimes": {c: (runs / c / "diagnostics.json").stat().st_mtime_ns for c in finished}}
            if process.poll() is not None:
                pytest.fail(f"the first run ended (status {process.returncode}) before it could be interrupted")
            time.sleep(0.25)
        pytest.fail("no case was part-way through LIGGGHTS within the time-out")
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        log.close()


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("smoke")
    first = _interrupt_mid_run(workdir)
    second = run_snakemake(workdir, "--cores", "2", "--configfile", str(CONFIG), timeout=300)
    (workdir / "second-run.log").write_text(second.stdout)
    assert second.returncode == 0, second.stdout[-5000:]
    report = run_snakemake(workdir, "--cores", "2", "--configfile", str(CONFIG), "--report", "results/report.html")
    assert report.returncode == 0, report.stdout[-3000:]
    return {"workdir": workdir, "first": first, "second": second.stdout}


def test_finished_cases_are_not_run_again(smoke):
    runs = smoke["workdir"] / "results" / "run_liggghts"
    for case, mtime in smoke["first"]["mtimes"].items():
        assert (runs / case / "diagnostics.json").stat().st_mtime_ns == mtime
    assert smoke["second"].count("rule run_liggghts:") == 3 - len(smoke["first"]["done"])


def test_the_interrupted_case_resumes_from_its_restart(smoke):
    case = smoke["first"]["interrupted"]
    run = smoke["workdir"] / "results" / "run_liggghts" / case
    assert "resuming from step" in (smoke["workdir"] / "logs" / "run_liggghts" / f"{case}.log").read_text()
    diagnostics = json.loads((run / "diagnostics.json").read_text())
    assert diagnostics["resumed_from"], "the run started again from step 0"
    assert diagnostics["steps_done"] == diagnostics["steps_total"]
    frames = sorted(run.glob("dumps/drum.*.bin"))
    steps = sorted(int(p.name.split(".")[1]) for p in frames)
    assert steps[0] <= diagnostics["resumed_from"][0], "frames written before the interruption were lost"


def test_every_case_has_its_outputs_under_results_rule_case(smoke):
    results = smoke["workdir"] / "results"
    cases = sorted(p.name for p in (results / "render_deck").iterdir())
    assert len(cases) == 3
    for rule in RULES:
        for case in cases:
            assert any((results / rule / case).iterdir()), f"results/{rule}/{case} is empty"
            assert (smoke["workdir"] / "logs" / rule / f"{case}.log").is_file()
            assert (results / "benchmarks" / rule / f"{case}.tsv").is_file()
    campaign = json.loads((results / "judge_campaign" / "smoke" / "campaign.json").read_text())
    assert [row["case"] for row in campaign["cases"]] == cases


FIT_STATUSES = ("fitted", "degenerate", "not converged", "failed")


def test_every_case_is_fitted_or_degenerate_with_its_reason(smoke):
    """The fit of each case, not only the campaign's flow-angle fit, must have worked or said why not."""
    results = smoke["workdir"] / "results"
    for case in sorted(p.name for p in (results / "render_deck").iterdir()):
        record = json.loads((results / "fit_profile" / case / "fit.json").read_text())
        assert record["status"] in FIT_STATUSES, f"{case}: unknown fit status {record['status']!r}"
        assert record["status"] in ("fitted", "degenerate"), f"{case}: {record['status']}: {record['reason']}"
        if record["status"] == "degenerate":
            assert isinstance(record["reason"], str) and record["reason"].strip(), f"{case}: degenerate, no reason"


CLAIM_IDS = ("creep_exponential", "creep_length", "layer_linear", "gamma0_vs_R", "gamma0_vs_theta",
             "gamma0_vs_restitution", "theta_linear_in_omega", "R_scaling", "nu_two_plateaus",
             "temperature_constant", "surface_shear", "creep_needs_nonlocal")
"""The claims of the model that the verdict table judges."""


def test_every_claim_of_the_verdict_table_is_judged(smoke):
    from drumflow.campaign.verdicts import CLAIMS

    assert sorted(CLAIMS) == sorted(CLAIM_IDS)
    campaign = json.loads((smoke["workdir"] / "results" / "judge_campaign" / "smoke" / "campaign.json").read_text())
    verdicts = {row["claim_id"]: row for row in campaign["verdicts"]}
    assert sorted(verdicts) == sorted(CLAIMS)
    assert len(campaign["verdicts"]) == len(CLAIMS), "a claim is judged twice"
    for claim_id, row in verdicts.items():
        assert row["verdict"] in ("holds", "fails", "inconclusive", "not tested"), f"{claim_id}: {row['verdict']!r}"


def test_the_report_is_self_contained_and_holds_every_figure(smoke):
    report = (smoke["workdir"] / "results" / "report.html").read_text()
    assert "src=\"http" not in report and "href=\"http" not in report.replace('href="https://snakemake', "")
    for case in sorted(p.name for p in (smoke["workdir"] / "results" / "render_deck").iterdir()):
        assert case in report
    for label in ("velocity profile", "volume fraction and temperature", "drum coloured by speed", "diagnostics",
                  "theta against Omega (Eq. 14)", "R against H Omega^1/2 (Eq. 17)", "fitted parameters",
                  "CPU seconds per rule", "Fig. 2 theory curves"):
        assert label in report, label


def test_the_report_shows_its_figures_and_tables_in_chromium(smoke, chromium):
    from drumflow.report.browser_check import check_report

    workdir = smoke["workdir"]
    case = sorted(p.name for p in (workdir / "results" / "render_deck").iterdir())[-1]
    seen = check_report(workdir / "results" / "report.html", workdir / "results", case=case, chromium=chromium)
    assert seen["case"]["images"] and seen["campaign-theta"]["images"]
    assert seen["campaign-parameters"]["frames"] and seen["case-diagnostics"]["frames"]
    for view in ("landing", "case", "campaign-parameters"):
        assert (workdir / "results" / f"report-{view}.png").stat().st_size > 10_000
