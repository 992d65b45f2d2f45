"""The report's front page: the verdict table first, the evidence a click away, and each case's R/lambda.

Built from the committed decide campaign (benchmarks/results/verdicts/),
whose verdicts.csv predates the assumptions and domain columns. The browser
tests open the front page as Snakemake's report template renders it, with
workflow/report/workflow.rst taking in the fragment (skipped without
chromium and chromedriver, a failure under DRUMFLOW_STRICT=1).
"""

import base64
import contextlib
import csv
import html
import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from drumflow.campaign.verdicts import VERDICT_COLUMNS
from drumflow.report import campaign_figures
from drumflow.report.browser_check import LANDING_COLUMNS, ReportCheckError, check_report, check_verdict_table

REPO = Path(__file__).resolve().parents[3]
COMMITTED = REPO / "benchmarks" / "results" / "verdicts"
HAVE_CHROMIUM = bool(shutil.which("chromium") and shutil.which("chromedriver"))


class _VerdictTable(HTMLParser):
    """The verdict table of a page: its column keys, and per claim its visible cells and its disclosure's text."""

    def __init__(self):
        super().__init__()
        self.head, self.cells, self.disclosed = [], {}, {}
        self._row = None  # ("claim" | "evidence", claim_id)
        self._cell = None  # the text of the open cell
        self._details = 0

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "th" and "data-column" in attrs:
            self.head.append(attrs["data-column"])
        elif tag == "tr" and attrs.get("class") in ("claim", "evidence"):
            self._row = (attrs["class"], attrs["data-claim"])
            (self.cells if attrs["class"] == "claim" else self.disclosed).setdefault(attrs["data-claim"], [])
        elif tag == "td" and self._row:
            self._cell = []
        elif tag == "details":
            self._details += 1

    def handle_endtag(self, tag):
        if tag == "td" and self._row and self._cell is not None:
            kind, claim = self._row
            if kind == "claim":
                self.cells[claim].append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr":
            self._row = None
        elif tag == "details":
            self._details -= 1

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
            if self._row[0] == "evidence" and self._details:
                self.disclosed[self._row[1]].append(data)


def _parse(path) -> _VerdictTable:
    table = _VerdictTable()
    table.feed(Path(path).read_text())
    return table


def _committed_rows() -> list[dict]:
    with open(COMMITTED / "verdicts.csv", newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture
def landing(tmp_path):
    campaign_figures.verdict_landing(COMMITTED / "verdicts.csv", tmp_path / "landing.html")
    return tmp_path / "landing.html"


def test_the_committed_table_predates_the_new_columns():
    """The table the rendering tests lean on really lacks assumptions and domain."""
    with open(COMMITTED / "verdicts.csv", newline="") as handle:
        header = next(csv.reader(handle))
    assert "claim_id" in header and "domain" not in header and "assumptions" not in header
    assert {"domain", "assumptions", "decide_with"} <= set(VERDICT_COLUMNS)


def test_the_landing_table_starts_with_claim_verdict_domain_and_what_would_decide_it(landing):
    table = _parse(landing)
    assert table.head == ["claim", "verdict", "domain", "decide_with"] == list(LANDING_COLUMNS)
    rows = _committed_rows()
    assert list(table.cells) == [row["claim_id"] for row in rows]
    for row in rows:
        claim, verdict, domain, decide = table.cells[row["claim_id"]]
        assert claim.startswith(row["claim_id"]) and row["claim"] in claim
        assert verdict.endswith(row["verdict"])  # the word after its mark, not a colour alone
        assert domain == ""  # the committed table has no domain column: an empty cell
        assert decide == row["decide_with"]


def test_a_verdicts_evidence_is_in_its_disclosure_not_in_the_visible_cells(landing):
    table = _parse(landing)
    page = landing.read_text()
    assert page.count("<details>") == len(table.cells) and "<details open" not in page
    for row in _committed_rows():
        visible = " ".join(table.cells[row["claim_id"]])
        disclosed = " ".join("".join(table.disclosed[row["claim_id"]]).split())
        assert row["evidence"] and row["evidence"][:80] not in visible
        assert " ".join(row["evidence"].split()) in disclosed
        if row["criterion"]:  # a claim not tested has none
            assert row["criterion"][:60] not in visible and " ".join(row["criterion"].split()) in disclosed


def test_each_verdict_is_told_by_its_word_and_mark_not_by_colour_alone(landing):
    page = landing.read_text()
    marks = {verdict: badge[0] for verdict, badge in campaign_figures.VERDICT_BADGES.items()}
    borders = {badge[3] for badge in campaign_figures.VERDICT_BADGES.values()}
    assert len(set(marks.values())) == 4 and len(borders) == 4
    for row in _committed_rows():
        badge = campaign_figures.verdict_badge(row["verdict"])
        assert badge in page and f'<span aria-hidden="true">{marks[row["verdict"]]}</span> {row["verdict"]}' in badge
    assert page.isascii()  # docutils takes it in whatever its input encoding


def test_a_table_with_the_new_columns_shows_the_domain(tmp_path):
    rows = _committed_rows()
    with open(tmp_path / "verdicts.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=VERDICT_COLUMNS)
        writer.writeheader()
        for k, row in enumerate(rows):
            writer.writerow({**row, "assumptions": "lambda << R (Eqs. 9-12)",
                             "domain": f"R/lambda 3.{k}-4.3 (5 cases)" if k else "no case"})
    campaign_figures.verdict_landing(tmp_path / "verdicts.csv", tmp_path / "landing.html")
    table = _parse(tmp_path / "landing.html")
    assert table.cells[rows[0]["claim_id"]][2] == "no case"
    assert table.cells[rows[3]["claim_id"]][2] == "R/lambda 3.3-4.3 (5 cases)"
    assert "lambda &lt;&lt; R (Eqs. 9-12)" in (tmp_path / "landing.html").read_text()


def test_a_verdict_row_without_a_claim_id_is_named(tmp_path):
    (tmp_path / "verdicts.csv").write_text("claim_id,verdict\n,holds\n")
    with pytest.raises(campaign_figures.DrumflowError, match="a verdict row has no claim_id"):
        campaign_figures.verdict_landing(tmp_path / "verdicts.csv", tmp_path / "landing.html")


def test_the_campaigns_verdict_page_has_the_same_columns_first_and_the_evidence_closed(tmp_path):
    campaign_figures.verdict_table(COMMITTED / "campaign.json", tmp_path / "verdicts.html")
    table = _parse(tmp_path / "verdicts.html")
    assert table.head[:4] == list(LANDING_COLUMNS) and table.head[4:] == ["measured", "prediction", "tolerance"]
    for row in _committed_rows():
        assert row["evidence"][:80] not in " ".join(table.cells[row["claim_id"]])
        assert " ".join(row["evidence"].split()) in " ".join("".join(table.disclosed[row["claim_id"]]).split())


def _case_cells(page: Path) -> dict[str, dict[str, str]]:
    """The parameter page's case table: per case, its cells by heading."""
    text = page.read_text()
    cases = text[text.index("<caption>Cases</caption>"):]
    head = [html.unescape(h) for h in _between(cases, "<th>", "</th>")]
    out = {}
    for row in _between(cases, "<tr>", "</tr>")[1:]:
        cells = _between(row, "<td>", "</td>")
        out[cells[0]] = dict(zip(head, cells, strict=True))
    return out


def _between(text: str, start: str, end: str) -> list[str]:
    parts = text.split(start)[1:]
    return [part.split(end)[0] for part in parts]


def test_the_parameter_table_gives_each_cases_R_over_lambda(tmp_path):
    campaign_figures.parameter_table(COMMITTED / "campaign.json", tmp_path / "parameters.html")
    cells = _case_cells(tmp_path / "parameters.html")
    # The committed campaign.json has no R_over_lambda: R / lam of the own fit,
    # 1.33616 / 1.78994 = 0.7465 and 2.63494 / 2.04511 = 1.288.
    assert cells["decide_h20_omega0.005_seed1"]["R/\u03bb"] == "0.746"
    assert cells["decide_h20_omega0.015_seed1"]["R/\u03bb"] == "1.29"
    head = list(cells["decide_h20_omega0.005_seed1"])
    assert head.index("R/\u03bb") == head.index("R (own fit)") + 1


def test_the_parameter_table_takes_the_judges_R_over_lambda_and_a_dash_without_a_fit(tmp_path):
    data = json.loads((COMMITTED / "campaign.json").read_text())
    first, second = data["cases"][0], data["cases"][1]
    first["R_over_lambda"] = 3.3  # the judge's, which wins over R / lam
    second["R"] = second["lam"] = None
    (tmp_path / "campaign.json").write_text(json.dumps(data))
    campaign_figures.parameter_table(tmp_path / "campaign.json", tmp_path / "parameters.html")
    cells = _case_cells(tmp_path / "parameters.html")
    assert cells[first["case"]]["R/\u03bb"] == "3.3"
    assert cells[second["case"]]["R/\u03bb"] == "&ndash;"


def test_the_front_page_takes_in_the_fragment_the_rule_writes():
    """workflow.rst's raw directive reads the file that plot_campaign writes, by the path common.smk gives it."""
    rst = (REPO / "workflow" / "report" / "workflow.rst").read_text()
    rule = (REPO / "workflow" / "rules" / "report.smk").read_text()
    common = (REPO / "workflow" / "rules" / "common.smk").read_text()
    assert rst.index(".. raw:: html") < rst.index("Each case was rendered")  # the table first
    assert '   :file: {{ snakemake.config["report_landing"] }}' in rst
    assert 'LANDING = f"results/plot_campaign/{CAMPAIGN}/landing.html"' in common
    assert 'config["report_landing"] = LANDING if os.path.exists(LANDING) else ""' in common
    assert 'landing="results/plot_campaign/{campaign}/landing.html"' in rule
    assert "verdict_landing(snakemake.input.verdicts, snakemake.output.landing)" in (
        REPO / "workflow" / "scripts" / "plot_campaign.py").read_text()


def _snakemake_page(folder: Path, landing_html: str, verdicts_html: Path) -> Path:
    """A report page as Snakemake 9 renders it: its template, workflow.rst for the front page, one Campaign result.

    The description goes through Jinja and docutils as in
    ``snakemake.report.auto_report``, run in `folder` so that the raw
    directive finds ``results/plot_campaign/demo/landing.html``.
    """
    from docutils.core import publish_parts
    from jinja2 import Environment, PackageLoader
    from snakemake.report.common import data_uri_from_file
    from snakemake.report.html_reporter import data

    fragment = folder / "results" / "plot_campaign" / "demo" / "landing.html"
    fragment.parent.mkdir(parents=True)
    fragment.write_text(landing_html)

    class Snakemake:
        config = {"campaign": {"name": "demo"}, "report_landing": "results/plot_campaign/demo/landing.html"}

    rst = (REPO / "workflow" / "report" / "workflow.rst").read_text()
    described = Environment().from_string(rst).render(snakemake=Snakemake, categories={}, files=[])
    with contextlib.chdir(folder):  # Snakemake renders it in the workflow's directory
        description = publish_parts(described, writer="html",
                                    settings_overrides={"_disable_config": True, "halt_level": 2})["html_body"]
    path = "results/plot_campaign/demo/verdicts.html"
    results = {path: {"name": "verdicts.html", "filename": "verdicts.html",
                      "labels": {"figure": "verdicts on the model's claims"}, "size": "10 KB", "caption": "",
                      "mime_type": "text/html", "job_properties": {"rule": "plot_campaign", "wildcards": {},
                                                                   "params": ""},
                      "data_uri": "data:text/html;charset=utf8;base64,"
                                  + base64.b64encode(verdicts_html.read_bytes()).decode()}}
    env = Environment(loader=PackageLoader("snakemake", "report/html_reporter/template"), trim_blocks=True,
                      lstrip_blocks=True)
    template = Path(data.__file__).parents[1] / "template"
    # Snakemake's own filter leaves the files open, which the tests' warnings-as-errors would catch.
    env.filters["get_resource_as_string"] = lambda name: (template / name).read_text()
    page = env.get_template("index.html.jinja2").render(
        results=json.dumps(results), categories=json.dumps({"Campaign": {"Other": [path]}}),
        rulegraph=data.render_rulegraph([], [], []), rules="{}", workflow_desc=json.dumps(description),
        runtimes=data.render_runtimes([]), timeline=data.render_timeline([]), packages=data.get_packages(),
        metadata=data.render_metadata({}), pygments_css="", custom_stylesheet=None,
        logo=data_uri_from_file(template / "logo.svg"), now="now")
    (folder / "report.html").write_text(page)
    return folder / "report.html"


CAMPAIGN_VERDICTS = (("campaign-verdicts", ("Campaign",), "verdicts on the model's claims", "frames"),)


@pytest.mark.skipif(not HAVE_CHROMIUM, reason="chromium and chromedriver are not installed (make chromium)")
def test_the_check_reads_the_front_pages_verdict_table_and_opens_one_evidence(tmp_path, landing):
    campaign_figures.verdict_table(COMMITTED / "campaign.json", tmp_path / "verdicts.html")
    report = _snakemake_page(tmp_path / "report", landing.read_text(), tmp_path / "verdicts.html")
    seen = check_report(report, tmp_path / "shots", case="none", views=CAMPAIGN_VERDICTS)
    table = seen["landing"]["verdicts"]
    claims = [row["claim_id"] for row in _committed_rows()]
    assert table["head"] == list(LANDING_COLUMNS) and [row["claim"] for row in table["rows"]] == claims
    assert [row["verdict"] for row in table["rows"]] == [row["verdict"] for row in _committed_rows()]
    assert table["open"] == 0 and table["hidden"] == len(claims)
    assert seen["landing-evidence"]["claim"] == claims[0]
    assert _committed_rows()[0]["evidence"][:60] in seen["landing-evidence"]["text"]
    assert "Does the DEM back the model?" in seen["landing"]["text"]
    for view in ("landing", "landing-evidence", "campaign-verdicts"):
        assert (tmp_path / "shots" / f"report-{view}.png").stat().st_size > 10_000


@pytest.mark.skipif(not HAVE_CHROMIUM, reason="chromium and chromedriver are not installed (make chromium)")
def test_a_front_page_showing_the_evidence_before_a_click_fails_the_check(tmp_path, landing):
    campaign_figures.verdict_table(COMMITTED / "campaign.json", tmp_path / "verdicts.html")
    opened = landing.read_text().replace("<details>", "<details open>", 1)
    report = _snakemake_page(tmp_path / "report", opened, tmp_path / "verdicts.html")
    with pytest.raises(ReportCheckError, match=r"shows the evidence of 1 claim\(s\) before a click"):
        check_report(report, tmp_path / "shots", case="none", views=())


def test_the_verdict_table_check_names_what_is_wrong():
    table = {"head": ["claim", "verdict", "decide_with", "domain"], "rows": [{"claim": "c", "verdict": "holds"}],
             "disclosures": 1, "open": 0, "hidden": 1}
    with pytest.raises(ReportCheckError, match=r"starts with the columns \['claim', 'verdict', 'decide_with'"):
        check_verdict_table(table, "r.html")
    table["head"] = list(LANDING_COLUMNS)
    check_verdict_table(table, "r.html")
    with pytest.raises(ReportCheckError, match="'c' on the front page has the verdict 'maybe'"):
        check_verdict_table({**table, "rows": [{"claim": "c", "verdict": "maybe"}]}, "r.html")
    with pytest.raises(ReportCheckError, match="0 evidence disclosure"):
        check_verdict_table({**table, "disclosures": 0, "hidden": 0}, "r.html")
