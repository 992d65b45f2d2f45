"""drumflow.report.campaign_figures: every campaign figure and table, drawn from a judged synthetic campaign."""

import json

import pytest

from drumflow.campaign.judge import judge_campaign_file
from drumflow.campaign.synthetic import Truth, write_synthetic_campaign
from drumflow.campaign.verdicts import CLAIMS
from drumflow.report import campaign_figures

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def campaign_json(tmp_path_factory):
    folder = tmp_path_factory.mktemp("judged")
    cases = [{"omega": w, "H": 20.0} for w in (0.01, 0.02, 0.03)] + [{"omega": 0.02, "H": 30.0}]
    path = write_synthetic_campaign(folder, cases, Truth(), seed=11)
    judge_campaign_file(path, folder / "out")
    return folder / "out" / "campaign.json"


def test_the_figures_are_pngs(campaign_json, tmp_path):
    for name, draw in (("theta.png", campaign_figures.plot_flow_angle), ("R.png", campaign_figures.plot_thickness)):
        draw(campaign_json, tmp_path / name)
        assert (tmp_path / name).read_bytes()[:8] == PNG


def test_the_verdict_table_shows_every_claim_with_its_verdict(campaign_json, tmp_path):
    campaign_figures.verdict_table(campaign_json, tmp_path / "verdicts.html")
    page = (tmp_path / "verdicts.html").read_text()
    verdicts = json.loads(campaign_json.read_text())["verdicts"]
    for row in verdicts:
        assert f"<code>{row['claim_id']}</code>" in page
    assert all(claim in page for claim in CLAIMS)
    assert page.count("what would decide it") == 1


def test_the_front_pages_table_shows_the_judges_domain_and_what_would_decide_each_claim(campaign_json, tmp_path):
    import csv

    from tests.drumflow.report.test_landing import _parse

    verdicts_csv = campaign_json.with_name("verdicts.csv")
    with open(verdicts_csv, newline="") as handle:
        rows = list(csv.DictReader(handle))
    campaign_figures.verdict_landing(verdicts_csv, tmp_path / "landing.html")
    table = _parse(tmp_path / "landing.html")
    assert table.head == ["claim", "verdict", "domain", "decide_with"]
    assert any(row["domain"] for row in rows)
    for row in rows:
        assert table.cells[row["claim_id"]][2:] == [row["domain"], row["decide_with"]]


def test_the_parameter_table_gives_the_judges_R_over_lambda(campaign_json, tmp_path):
    from tests.drumflow.report.test_landing import _case_cells

    campaign_figures.parameter_table(campaign_json, tmp_path / "parameters.html")
    cells = _case_cells(tmp_path / "parameters.html")
    cases = json.loads(campaign_json.read_text())["cases"]
    assert any(case.get("R_over_lambda") for case in cases)
    for case in cases:
        if case.get("R_over_lambda") is not None:
            assert cells[case["case"]]["R/\u03bb"] == f"{case['R_over_lambda']:.3g}"


def test_the_parameter_table_says_per_case_which_form_and_whether_it_was_steady(campaign_json, tmp_path):
    campaign_figures.parameter_table(campaign_json, tmp_path / "parameters.html")
    page = (tmp_path / "parameters.html").read_text()
    assert "form used" in page and "steady" in page and "asymptotic" in page


def test_the_reference_table_sets_the_paper_and_the_experiments_beside_the_fit(campaign_json, tmp_path):
    campaign_figures.reference_table(campaign_json, tmp_path / "reference.html")
    page = (tmp_path / "reference.html").read_text()
    for value in ("0.63", "3.62", "27.5", "32.6", "Orpe", "Komatsu"):
        assert value in page


def test_the_reference_table_sets_R_against_both_orders_of_eq17(campaign_json, tmp_path):
    """The synthetic truth's R is the finite-lambda one: ratios near 1 to it, below 1 to the leading order."""
    import re

    campaign_figures.reference_table(campaign_json, tmp_path / "reference.html")
    page = (tmp_path / "reference.html").read_text()
    match = re.search(r"([0-9.]+)-([0-9.]+) of the leading order, ([0-9.]+)-([0-9.]+) of the finite-&lambda; form"
                      r" \((\d+) cases\)", page)
    assert match, "no R / Eq. 17 row"
    lead_lo, lead_hi, fin_lo, fin_hi = (float(v) for v in match.groups()[:4])
    assert int(match[5]) == 4
    assert 0.9 < fin_lo <= fin_hi < 1.1
    assert lead_hi < fin_lo



def test_the_cost_table_sums_the_runners_cpu_seconds_and_shows_snakemakes_beside(tmp_path):
    import pandas as pd

    table = pd.DataFrame([
        {"rule": "run_liggghts", "case": "c1", "wall_s": 300.0, "cpu_s": 296.5, "snakemake_cpu_s": 270.0, "max_rss_mb": 250.0},
        {"rule": "run_liggghts", "case": "c2", "wall_s": 200.0, "cpu_s": 190.25, "snakemake_cpu_s": 180.0, "max_rss_mb": 240.0},
        {"rule": "fit_profile", "case": "c1", "wall_s": 3.0, "cpu_s": 2.5, "snakemake_cpu_s": 2.5, "max_rss_mb": 90.0},
    ])
    campaign_figures.cost_table_html(table, tmp_path / "cost.html")
    text = (tmp_path / "cost.html").read_text()
    assert "<td>486.8</td>" in text  # the runs: 296.5 + 190.25 of the runner's, not Snakemake's 450
    assert "<b>489.2</b>" in text  # every job: 486.75 + 2.5
    assert "Snakemake" in text and "<td>270.0</td>" in text and "cpu_time_s" in text
