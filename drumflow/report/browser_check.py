r"""The report checked in a browser: headless Chromium opens it, clicks through it and keeps screenshots.

``python -m drumflow.report check REPORT.html --case CASE --screenshots DIR``.

Chromium is driven through Selenium and Debian's ``chromium-driver`` (the
W3C WebDriver protocol; Debian builds chromedriver from the same source as
its chromium, so the two always match). On the front page it checks the
verdict table (its first columns claim, verdict, domain and what would
decide it, a known verdict per claim, every claim's evidence closed) and
clicks the first claim's evidence open. Then it clicks Cases > CASE >
velocity profile and diagnostics, then Campaign > verdicts, fitted
parameters, theta and cost, and, when the report has a Rivals category (a
case dumped its contact lists), its comparison table, profiles and mu(I);
it waits for each view's embedded figure or table and saves
``report-<view>.png`` (``report-landing.png`` and
``report-landing-evidence.png`` for the front page). Every failure,
Chromium dying at start-up included, is a :class:`ReportCheckError`: one
line and exit 2 on the command line.
"""

import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import atomic_open, check_output_path

__all__ = ["LANDING_COLUMNS", "RIVAL_VIEWS", "VERDICTS", "VIEWS", "ReportCheckError", "check_report",
           "check_verdict_table", "main"]

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--force-device-scale-factor=1",
    "--window-size=1400,1000",
)
"""Headless Chromium as root on a machine without network: the background-networking flags keep it quiet."""

VIEWS = (
    ("case", ("Cases", "{case}"), "velocity profile", "images"),
    ("case-diagnostics", ("Cases", "{case}"), "diagnostics", "frames"),
    ("campaign-verdicts", ("Campaign",), "verdicts on the model's claims", "frames"),
    ("campaign-parameters", ("Campaign",), "fitted parameters", "frames"),
    ("campaign-theta", ("Campaign",), "theta against Omega (Eq. 14)", "images"),
    ("campaign-cost", ("Campaign",), "CPU seconds per rule", "frames"),
)
"""Each view: its screenshot name, the menu path, the result to open, and what it must show."""

LANDING_COLUMNS = ("claim", "verdict", "domain", "decide_with")
"""The first columns of the front page's verdict table (``data-column`` of its headings)."""

VERDICTS = ("holds", "fails", "inconclusive", "not tested")
"""The verdicts a claim can have."""

RIVAL_VIEWS = (
    ("rivals-comparison", ("Rivals",), "Bonamy-Mills against local mu(I) and non-local fluidity", "frames"),
    ("rivals-profiles", ("Rivals",), "the three models on the velocity profiles (log scale)", "images"),
    ("rivals-mu-of-i", ("Rivals",), "mu against I, every case and depth", "images"),
)
"""The views of the ``Rivals`` category, which a report has only when a case dumped its contact lists."""

_CLICK_JS = r"""
window.__drumflow = {
  clickText(text) {
    const hits = [...document.querySelectorAll('nav a, nav li, nav span')].filter(e => e.textContent.trim() === text);
    if (!hits.length) return false;
    (hits[hits.length - 1].closest('a') || hits[hits.length - 1]).click();
    return true;
  },
  clickRow(text) {
    const cell = [...document.querySelectorAll('td')].find(e => e.textContent.trim() === text);
    if (!cell) return false;
    const link = cell.closest('tr').querySelector('a');
    if (!link) return false;
    link.click();
    return true;
  },
  home() {
    const link = document.querySelector('nav ol li a');
    if (link) link.click();
    return !!link;
  },
  verdictTable() {
    const table = document.querySelector('#drumflow-verdicts table');
    if (!table) return null;
    const head = [...table.querySelectorAll('thead th')].map(th => th.dataset.column || th.textContent.trim());
    const rows = [...table.querySelectorAll('tbody tr.claim')].map(tr => {
      const badge = tr.querySelector('.verdict');
      return {claim: tr.dataset.claim, verdict: badge ? badge.textContent.replace(/^[^a-z]+/, '').trim() : null,
              cells: [...tr.children].map(td => td.innerText.trim())};
    });
    const disclosures = [...table.querySelectorAll('tbody tr.evidence details')];
    return {head, rows, disclosures: disclosures.length, open: disclosures.filter(d => d.open).length,
            hidden: disclosures.filter(d => !this.visible(d.querySelector('dl'))).length};
  },
  visible(element) {
    // A closed <details> keeps its content laid out but unrendered (content-visibility): checkVisibility sees it.
    return !!element && element.checkVisibility() && element.getClientRects().length > 0;
  },
  evidenceShown(claim) {
    const details = document.querySelector(`#drumflow-verdicts tr.evidence[data-claim="${claim}"] details`);
    const body = details && details.querySelector('dl');
    if (!details || !details.open || !this.visible(body)) return null;
    return body.innerText.trim().slice(0, 2000) || null;
  },
  shown() {
    const images = [...document.images].filter(i => i.src.startsWith('data:image/') && i.naturalWidth > 200)
      .map(i => [i.naturalWidth, i.naturalHeight]);
    const frames = [...document.querySelectorAll('iframe')].map(f => f.src.slice(0, 40));
    return {images, frames, text: document.body.innerText.slice(0, 4000)};
  },
};
"""


class ReportCheckError(DrumflowError):
    """The report did not show what it should, in the browser, or the browser would not run."""


def _first_line(exc: Exception) -> str:
    text = getattr(exc, "msg", None) or str(exc) or type(exc).__name__
    return text.strip().splitlines()[0].split("; For documentation on this error")[0]


@contextmanager
def headless_chromium(chromium: str = "chromium", chromedriver: str = "chromedriver") -> Iterator:
    """A Selenium WebDriver on headless Chromium with a new, empty profile, quit on leaving.

    Parameters
    ----------
    chromium, chromedriver : str
        The browser and its driver: names on PATH or paths.

    Yields
    ------
    selenium.webdriver.Chrome

    Raises
    ------
    ReportCheckError
        If either is missing, or Chromium does not start or dies while in use.
    """
    from selenium import webdriver
    from selenium.common.exceptions import WebDriverException

    browser = shutil.which(chromium)
    if browser is None:
        raise ReportCheckError(f"{chromium} is not on PATH (Debian: apt-get install chromium)")
    driver_path = shutil.which(chromedriver)
    if driver_path is None:
        raise ReportCheckError(f"{chromedriver} is not on PATH (Debian: apt-get install chromium-driver)")
    with tempfile.TemporaryDirectory(prefix="drumflow-chromium-") as profile:
        options = webdriver.ChromeOptions()
        options.binary_location = browser
        for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
            options.add_argument(flag)
        # A path to the driver keeps Selenium Manager, which would look for drivers online, out of it.
        service = webdriver.ChromeService(executable_path=driver_path)
        try:
            driver = webdriver.Chrome(options=options, service=service)
        except WebDriverException as exc:
            raise ReportCheckError(f"Chromium ({browser}) did not start: {_first_line(exc)}") from None
        try:
            # The viewport the screenshots show, whatever room the headless window keeps for itself.
            driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                                   {"width": 1400, "height": 1000, "deviceScaleFactor": 1, "mobile": False})
            yield driver
        except WebDriverException as exc:
            raise ReportCheckError(f"Chromium ({browser}) failed: {_first_line(exc)}") from None
        finally:
            try:
                driver.quit()
            except WebDriverException:
                pass


def _screenshot(driver, path: Path) -> None:
    png = driver.get_screenshot_as_png()
    with atomic_open(path, "wb") as handle:
        handle.write(png)


def check_verdict_table(table: dict, where) -> None:
    """The front page's verdict table as the browser shows it: its columns, its verdicts, its closed evidence.

    Parameters
    ----------
    table : dict
        ``__drumflow.verdictTable()``: the column keys, the claim rows (claim,
        verdict, visible cells) and how many evidence disclosures there are,
        open and hidden.
    where : str or path-like
        The report, for the messages.

    Raises
    ------
    ReportCheckError
        If the first columns are not :data:`LANDING_COLUMNS`, a row has no
        known verdict, or a claim's evidence is missing, open or visible
        before a click.
    """
    head = list(table["head"][:len(LANDING_COLUMNS)])
    if head != list(LANDING_COLUMNS):
        raise ReportCheckError(f"{where}: the front page's verdict table starts with the columns {head},"
                               f" not {list(LANDING_COLUMNS)}")
    if not table["rows"]:
        raise ReportCheckError(f"{where}: the front page's verdict table has no claim")
    for row in table["rows"]:
        if row["verdict"] not in VERDICTS:
            raise ReportCheckError(f"{where}: the claim {row['claim']!r} on the front page has the verdict"
                                   f" {row['verdict']!r}, not one of {', '.join(VERDICTS)}")
    if table["disclosures"] != len(table["rows"]):
        raise ReportCheckError(f"{where}: the front page has {table['disclosures']} evidence disclosure(s) for"
                               f" {len(table['rows'])} claims")
    if table["open"] or table["hidden"] != table["disclosures"]:
        raise ReportCheckError(f"{where}: the front page shows the evidence of"
                               f" {max(table['open'], table['disclosures'] - table['hidden'])} claim(s)"
                               " before a click")


def _open_evidence(driver, where, table: dict, wait_for) -> dict:
    """Check the front page's verdict table, click its first claim's evidence open and wait for the text."""
    from selenium.common.exceptions import ElementClickInterceptedException, ElementNotInteractableException
    from selenium.webdriver.common.by import By

    check_verdict_table(table, where)
    claim = table["rows"][0]["claim"]
    summary = driver.find_element(By.CSS_SELECTOR, f'#drumflow-verdicts tr.evidence[data-claim="{claim}"] summary')
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", summary)
    try:
        summary.click()
    except (ElementClickInterceptedException, ElementNotInteractableException) as exc:
        raise ReportCheckError(f"{where}: the evidence of {claim!r} on the front page cannot be clicked:"
                               f" {_first_line(exc)}") from None
    wait_for("return !!__drumflow.evidenceShown(arguments[0])", f"the evidence of {claim!r} on the front page", claim,
             seconds=5.0)
    return {"claim": claim, "text": driver.execute_script("return __drumflow.evidenceShown(arguments[0])", claim)}


def check_report(report_html, screenshot_dir, *, case: str, chromium: str = "chromium",
                 chromedriver: str = "chromedriver", views: tuple | None = None, landing: bool = True) -> dict:
    """Open a Snakemake report in headless Chromium as a reader would, and screenshot what it shows.

    The check opens the report, checks the front page's verdict table
    (:func:`check_verdict_table`) and clicks its first claim's evidence open,
    then opens the ``Cases`` category, the case `case`
    and its velocity profile and diagnostics, then the ``Campaign`` category
    and its verdicts, parameter table, theta figure and cost table, then,
    when the menu has a ``Rivals`` category, its comparison table, rival
    profiles and mu(I) figure, saving a screenshot of each view as
    ``report-<view>.png`` in `screenshot_dir`.

    Parameters
    ----------
    report_html : path-like
        The report of ``snakemake --report``.
    screenshot_dir : path-like
        Where the screenshots go; created if missing.
    case : str
        The case whose figures to open.
    chromium, chromedriver : str
        The browser and its WebDriver (Debian's ``chromium`` and ``chromium-driver``).
    views : tuple, optional
        The views to open, from :data:`VIEWS` and :data:`RIVAL_VIEWS`; default
        every view of :data:`VIEWS`, and those of :data:`RIVAL_VIEWS` when the
        menu has a ``Rivals`` category.
    landing : bool
        Check the front page's verdict table (False for the report of a
        partial run, made before rule plot_campaign: its front page says the
        verdicts are not judged yet).

    Returns
    -------
    dict
        What each view showed: embedded images (natural sizes), frames and
        text; ``landing`` also has the verdict table (``verdicts``) and
        ``landing-evidence`` the claim whose evidence was opened and its text.

    Raises
    ------
    ReportCheckError
        If the report or the screenshot folder is unusable, Chromium does
        not start, the front page's verdict table is missing or wrong or its
        evidence does not open, or a menu entry is missing or a view shows no
        figure or table.
    """
    if not Path(report_html).is_file():
        raise ReportCheckError(f"{report_html}: no such report (make one with snakemake --report)")
    screenshot_dir = Path(screenshot_dir)
    check_output_path(screenshot_dir / "report-landing.png")
    url = Path(report_html).resolve().as_uri()
    seen = {}
    with headless_chromium(chromium, chromedriver) as driver:

        def run(script: str, *args):
            return driver.execute_script(script, *args)

        def wait_for(script: str, what: str, *args, seconds: float = 30.0) -> None:
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline:
                if run(script, *args):
                    return
                time.sleep(0.2)
            raise ReportCheckError(f"{report_html}: {what} did not appear within {seconds:.0f} s")

        driver.get(url)
        wait_for("return !!document.querySelector('#app nav') && document.body.textContent.includes('Results')",
                 "the menu")
        run(_CLICK_JS)
        if landing:
            wait_for("return !!__drumflow.verdictTable()", "the verdict table on the front page (#drumflow-verdicts)")
            _screenshot(driver, screenshot_dir / "report-landing.png")
            seen["landing"] = {**run("return __drumflow.shown()"), "verdicts": run("return __drumflow.verdictTable()")}
            seen["landing-evidence"] = _open_evidence(driver, report_html, seen["landing"]["verdicts"], wait_for)
            _screenshot(driver, screenshot_dir / "report-landing-evidence.png")
        def open_menu(entries: list[str]) -> str | None:
            """Click through the menu from home; the entry that was missing, if one was.

            A report whose results fall in one category lists it under
            ``Results`` only: the first entry is then looked for there too.
            """
            run("return __drumflow.home()")
            for k, entry in enumerate(entries):
                found = run("return __drumflow.clickText(arguments[0])", entry)
                if not found and k == 0 and run("return __drumflow.clickText('Results')"):
                    time.sleep(0.3)
                    found = run("return __drumflow.clickText(arguments[0])", entry)
                if not found:
                    return entry
                time.sleep(0.3)
            return None

        if views is None:
            views = VIEWS + (RIVAL_VIEWS if open_menu(["Rivals"]) is None else ())
        for view, menu, row, kind in views:
            menu = [entry.format(case=case) for entry in menu]
            missing = open_menu(menu)
            if missing is not None:
                raise ReportCheckError(f"{report_html}: no menu entry {missing!r}")
            wait_for("return __drumflow.clickRow(arguments[0])", f"the result {row!r} under {' > '.join(menu)}", row)
            check = ("return __drumflow.shown().images.length > 0" if kind == "images"
                     else "return __drumflow.shown().frames.some(f => f.startsWith('data:text/html'))")
            wait_for(check, f"the {kind} of {row!r}")
            time.sleep(0.5)  # let the view paint before the screenshot
            _screenshot(driver, screenshot_dir / f"report-{view}.png")
            seen[view] = run("return __drumflow.shown()")
    return seen


def _main(argv=None) -> int:
    parser = ArgumentParser(prog="python -m drumflow.report", description="Check a report in headless Chromium.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    check = sub.add_parser("check", help="open the report, click through it and keep screenshots")
    check.add_argument("report", type=Path)
    check.add_argument("--case", required=True, help="the case whose figures to open")
    check.add_argument("--screenshots", type=Path, default=Path("results"), metavar="DIR")
    check.add_argument("--chromium", default="chromium", help="the browser, a name on PATH or a path (default chromium)")
    check.add_argument("--chromedriver", default="chromedriver",
                       help="its WebDriver, a name on PATH or a path (default chromedriver, Debian's chromium-driver)")
    args = parser.parse_args(argv)
    seen = check_report(args.report, args.screenshots, case=args.case, chromium=args.chromium,
                        chromedriver=args.chromedriver)
    for view, shown in seen.items():
        if view == "landing-evidence":
            print(f"{view}: the evidence of {shown['claim']} opened")
            continue
        print(f"{view}: {len(shown['images'])} figure(s), {len(shown['frames'])} table frame(s)"
              + (f", the verdict table of {len(shown['verdicts']['rows'])} claims" if "verdicts" in shown else ""))
    print(f"screenshots: {args.screenshots}/report-*.png")
    return 0


def main(argv=None) -> int:
    """``python -m drumflow.report check REPORT.html --case CASE --screenshots DIR``.

    A report that does not show what it should is one line on stderr and exit 2.
    """
    return run_cli(_main, argv)
