"""The stress and the rivals in the workflow: a two-case campaign with the contact lists on for one case only.

The smoke drum at Omega = 0.03 with a 0.5 s transient and a 0.6 s average
(as drumflow/kill_anywhere.py runs it), once with ``output.contacts``
and once without. A dry run of the whole campaign must plan a
``coarse_grain_stress`` job for the first case only, one ``rank_rivals``,
and a judge that reads the first case's stress profile; a dry run of a
campaign without contacts must plan neither. Then the contact case alone is
run for real up to ``rank_rivals`` (one LIGGGHTS run, about 17 s): its
stress profile must carry the stress columns after the profile's own, with
the profile's numbers (the judge reads it in place of the profile), and
``comparison.csv`` the issue's columns and one row per model. The report of
that run must show the Rivals views in Chromium.
"""

import csv
import json
from pathlib import Path

import pytest
import yaml

from drumflow.campaign.judge import read_case_table
from drumflow.campaign.rivals import COMPARISON_COLUMNS, DETAIL_COLUMNS
from model.rivals import MODELS
from postproc.stress import STRESS_COLUMNS
from tests.workflow.workflow_helpers import CONFIG_DIR, planned_jobs, run_snakemake

pytestmark = [pytest.mark.workflow, pytest.mark.dem]

CAMPAIGN = "stress"
CONTACTS = "stress_contacts_omega0.03"
PLAIN = "stress_plain_omega0.03"
PNG = b"\x89PNG\r\n\x1a\n"


def write_config(path: Path) -> Path:
    """config/smoke.yaml with the two cases, short phases."""
    config = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())
    config["campaign"] = {
        "name": CAMPAIGN,
        "set": {"phases.transient": {"seconds": 0.5}, "phases.average": {"seconds": 0.6}},
        "groups": [
            {"scene": "smoke", "label": "contacts", "set": {"output.contacts": True}, "sweep": {"drum.omega": [0.03]}},
            {"scene": "smoke", "label": "plain", "sweep": {"drum.omega": [0.03]}},
        ],
    }
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("stress")
    config = str(write_config(workdir / "config.yaml"))
    dry = run_snakemake(workdir, "--cores", "2", "--configfile", config, "--dry-run", timeout=120)
    assert dry.returncode == 0, dry.stdout[-3000:]
    # The targets before --configfile, which takes every word after it.
    run = run_snakemake(workdir, f"results/rank_rivals/{CAMPAIGN}/comparison.csv",
                        f"results/coarse_grain_profiles/{CONTACTS}/profiles.csv", "--cores", "2", "--configfile", config,
                        timeout=300)
    (workdir / "run.log").write_text(run.stdout)
    assert run.returncode == 0, run.stdout[-5000:]
    return {"workdir": workdir, "jobs": planned_jobs(dry.stdout), "run": run.stdout}


def test_only_the_case_with_contacts_gets_a_stress_job_and_the_judge_reads_its_stress(campaign):
    jobs = campaign["jobs"]
    stress = [job["wildcards"] for job in jobs if job["rule"] == "coarse_grain_stress"]
    assert stress == [f"case={CONTACTS}"]
    assert [job["rule"] for job in jobs].count("rank_rivals") == 1
    assert [job["rule"] for job in jobs].count("run_liggghts") == 2
    (judge,) = [job for job in jobs if job["rule"] == "judge_campaign"]
    assert f"results/coarse_grain_stress/{CONTACTS}/profiles.csv" in judge["input"]
    assert f"results/coarse_grain_profiles/{PLAIN}/profiles.csv" in judge["input"]
    assert f"results/coarse_grain_profiles/{CONTACTS}/profiles.csv" not in judge["input"]
    # Only what the real run asked for ran: the contact case, no job of the plain case.
    assert "rule coarse_grain_stress:" in campaign["run"] and PLAIN not in campaign["run"]


def test_a_campaign_without_contacts_plans_no_stress_and_no_ranking(tmp_path):
    dry = run_snakemake(tmp_path, "--cores", "2", "--configfile", str(CONFIG_DIR / "smoke.yaml"), "--dry-run",
                        timeout=120)
    assert dry.returncode == 0, dry.stdout[-3000:]
    rules = {job["rule"] for job in planned_jobs(dry.stdout)}
    assert "judge_campaign" in rules
    assert not rules & {"coarse_grain_stress", "rank_rivals"}


def read_csv(path: Path) -> tuple[list[str], list[dict]]:
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        return list(reader.fieldnames), list(reader)


def test_the_stress_profile_is_the_profile_with_the_stress_columns_appended(campaign):
    results = campaign["workdir"] / "results"
    header, rows = read_csv(results / "coarse_grain_stress" / CONTACTS / "profiles.csv")
    plain_header, plain_rows = read_csv(results / "coarse_grain_profiles" / CONTACTS / "profiles.csv")
    assert header == plain_header + list(STRESS_COLUMNS)
    assert len(rows) == len(plain_rows) > 10
    for row, plain in zip(rows, plain_rows, strict=True):
        assert {k: float(row[k]) for k in plain_header} == {k: float(plain[k]) for k in plain_header}
    assert sum(float(row["stress_resolved"]) for row in rows) > 0.5 * len(rows)
    sidecar = json.loads((results / "coarse_grain_stress" / CONTACTS / "profiles.json").read_text())
    plain_sidecar = json.loads((results / "coarse_grain_profiles" / CONTACTS / "profiles.json").read_text())
    assert sidecar["theta_deg"] == plain_sidecar["theta_deg"] and sidecar["noise_floor"] == plain_sidecar["noise_floor"]
    assert sidecar["stress"]["frames_used"] >= 4 and sidecar["stress"]["end_walls"] == "measured"
    provenance = ("reader", "dump_files", "dump_first", "dump_last", "atoms")
    assert {k: sidecar[k] for k in provenance} == {k: plain_sidecar[k] for k in provenance}
    assert (campaign["workdir"] / "logs" / "coarse_grain_stress" / f"{CONTACTS}.log").is_file()
    assert (results / "benchmarks" / "coarse_grain_stress" / f"{CONTACTS}.tsv").is_file()


def test_python_dash_m_postproc_stress_gives_the_workflows_stress_profile(campaign, tmp_path):
    import subprocess
    import sys

    results = campaign["workdir"] / "results"
    settings = yaml.safe_load((CONFIG_DIR / "smoke.yaml").read_text())["coarse_grain"]
    flags = [f"--{key.replace('_', '-')}={value}" for key, value in settings.items()]
    out = tmp_path / "stress.csv"
    run = subprocess.run([sys.executable, "-m", "postproc", "stress", str(results / "run_liggghts" / CONTACTS),
                          "-o", str(out), *flags], capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert read_csv(out) == read_csv(results / "coarse_grain_stress" / CONTACTS / "profiles.csv")
    # A run folder without contact lists is one line and writes nothing.
    bad = subprocess.run([sys.executable, "-m", "postproc", "stress", str(tmp_path), "-o", str(tmp_path / "x.csv")],
                         capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "not a drumflow run folder" in bad.stderr
    assert not (tmp_path / "x.csv").exists()


def test_comparison_csv_has_the_issues_columns_and_a_row_per_model(campaign):
    out = campaign["workdir"] / "results" / "rank_rivals" / CAMPAIGN
    header, rows = read_csv(out / "comparison.csv")
    assert tuple(header) == COMPARISON_COLUMNS
    assert [(r["case"], r["model"]) for r in rows] == [(CONTACTS, m) for m in MODELS]
    assert [r["n_params"] for r in rows] == ["3", "3", "4"]
    header, detail = read_csv(out / "comparison_detail.csv")
    assert tuple(header) == DETAIL_COLUMNS
    for row in detail:  # numbers, or the reason there are none (this short run may resolve too few rows)
        assert (row["aic"] != "") != (row["reason"] != ""), row
    assert [c["case"] for c in read_case_table(out / "cases.csv")] == [CONTACTS]  # the judge input format
    for name in ("rivals_profiles.png", "mu_of_I.png", "wall_share.png"):
        assert (out / name).read_bytes()[:8] == PNG
    assert "Bonamy-Mills against local mu(I)" in (out / "comparison.html").read_text()


def test_the_rivals_views_of_the_report_show_in_chromium(campaign, chromium):
    from drumflow.report.browser_check import RIVAL_VIEWS, check_report

    workdir = campaign["workdir"]
    # The report of what ran: the contact case up to the ranking (the plain case never ran, so no Cases views).
    report = run_snakemake(workdir, f"results/rank_rivals/{CAMPAIGN}/comparison.csv", "--report", "results/report.html",
                           "--cores", "1", "--configfile", str(workdir / "config.yaml"))
    assert report.returncode == 0, report.stdout[-3000:]
    # a partial run's report: the front page says the verdicts are not judged yet, so only the views are checked
    assert "The verdicts are not judged yet" in (workdir / "results" / "report.html").read_text()
    seen = check_report(workdir / "results" / "report.html", workdir / "results", case=CONTACTS, chromium=chromium,
                        views=RIVAL_VIEWS, landing=False)
    assert seen["rivals-comparison"]["frames"] and seen["rivals-profiles"]["images"]
    assert seen["rivals-mu-of-i"]["images"]
    assert (workdir / "results" / "report-rivals-profiles.png").stat().st_size > 10_000
