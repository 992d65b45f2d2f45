r"""The report checked in a browser: headless Chromium opens it, clicks through it and keeps screenshots.

``python -m drumflow.report check REPORT.html --case CASE --screenshots DIR``.
"""

import json
from pathlib import Path

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.errors import DrumflowError
from drumflow_base.io import atomic_open

__all__ = ["ReportCheckError", "check_report", "main"]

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
)
"""Headless Chromium as root on a machine without network: the background-networking flags keep it quiet."""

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
  shown() {
    const images = [...document.images].filter(i => i.src.startsWith('data:image/') && i.naturalWidth > 200)
      .map(i => [i.naturalWidth, i.naturalHeight]);
    const frames = [...document.querySelectorAll('iframe')].map(f => f.src.slice(0, 40));
    return {images, frames, text: document.body.innerText.slice(0, 4000)};
  },
};
true
"""


class ReportCheckError(DrumflowError):
    """The report did not show what it should, in the browser."""


class _DevTools:
    """A minimal Chrome DevTools Protocol client over ``--remote-debugging-pipe`` (no extra packages)."""

    def __init__(self, chromium: str, user_data_dir: Path, timeout: float = 60.0):
        import os
        import subprocess

        to_read, self._to_write = os.pipe()
        self._from_read, from_write = os.pipe()

        def wire():  # pragma: no cover - runs in the child
            os.dup2(to_read, 3)
            os.dup2(from_write, 4)

        self.process = subprocess.Popen(
            [chromium, *CHROMIUM_FLAGS, "--remote-debugging-pipe", f"--user-data-dir={user_data_dir}",
             "--window-size=1400,1000", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=wire, pass_fds=(3, 4), close_fds=True)
        os.close(to_read)
        os.close(from_write)
        self.timeout = timeout
        self._buffer = b""
        self._next = 0
        self.session = None

    def call(self, method: str, session: bool = True, **params):
        import os
        import select
        import time

        self._next += 1
        message = {"id": self._next, "method": method, "params": params}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self._to_write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._next:
                    if "error" in reply:
                        raise ReportCheckError(f"Chromium: {method}: {reply['error'].get('message')}")
                    return reply.get("result", {})
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_read], [], [], left)[0]:
                raise ReportCheckError(f"Chromium did not answer {method} within {self.timeout:.0f} s")
            chunk = os.read(self._from_read, 1 << 20)
            if not chunk:
                raise ReportCheckError(f"Chromium closed the pipe during {method}")
            self._buffer += chunk

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise ReportCheckError(f"JavaScript error: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def screenshot(self, path: Path) -> None:
        import base64

        data = self.call("Page.captureScreenshot", format="png")["data"]
        with atomic_open(path, "wb") as handle:
            handle.write(base64.b64decode(data))

    def close(self) -> None:
        import os

        try:
            self.call("Browser.close", session=False)
        except ReportCheckError:
            pass
        try:
            self.process.wait(timeout=10)
        except Exception:  # noqa: BLE001 - make sure it is gone
            self.process.kill()
            self.process.wait()
        os.close(self._to_write)
        os.close(self._from_read)


def check_report(report_html, screenshot_dir, *, case: str, chromium: str = "chromium") -> dict:
    """Open a Snakemake report in headless Chromium as a reader would, and screenshot what it shows.

    The check opens the report, then the ``Cases`` category, the case `case`
    and its velocity profile, then the ``Campaign`` category and its parameter
    table and theta figure, saving a screenshot of each view as
    ``report-<view>.png`` in `screenshot_dir`.

    Returns
    -------
    dict
        What each view showed: embedded images (natural sizes), frames and text.

    Raises
    ------
    ReportCheckError
        If a menu entry is missing or a view shows no figure or table.
    """
    import shutil
    import tempfile
    import time

    if not Path(report_html).is_file():
        raise ReportCheckError(f"{report_html}: no such report (make one with snakemake --report)")
    exe = shutil.which(chromium)
    if exe is None:
        raise ReportCheckError(f"{chromium} is not on PATH (Debian: apt-get install chromium)")
    url = Path(report_html).resolve().as_uri()
    screenshot_dir = Path(screenshot_dir)
    seen = {}
    with tempfile.TemporaryDirectory(prefix="drumflow-chromium-") as profile:
        tools = _DevTools(exe, Path(profile))
        try:
            target = tools.call("Target.createTarget", session=False, url="about:blank")["targetId"]
            tools.session = tools.call("Target.attachToTarget", session=False, targetId=target, flatten=True)["sessionId"]
            tools.call("Emulation.setDeviceMetricsOverride", width=1400, height=1000, deviceScaleFactor=1, mobile=False)
            tools.call("Page.navigate", url=url)

            def wait_for(expression: str, what: str, seconds: float = 30.0):
                deadline = time.monotonic() + seconds
                while time.monotonic() < deadline:
                    if tools.evaluate(expression):
                        return
                    time.sleep(0.2)
                raise ReportCheckError(f"{report_html}: {what} did not appear within {seconds:.0f} s")

            wait_for("!!document.querySelector('#app nav') && document.body.textContent.includes('Results')", "the menu")
            tools.evaluate(_CLICK_JS)
            tools.screenshot(screenshot_dir / "report-landing.png")
            seen["landing"] = tools.evaluate("__drumflow.shown()")
            steps = [
                ("case", ["Cases", case], "velocity profile", "images"),
                ("case-diagnostics", ["Cases", case], "diagnostics", "frames"),
                ("campaign-verdicts", ["Campaign"], "verdicts on the model's claims", "frames"),
                ("campaign-parameters", ["Campaign"], "fitted parameters", "frames"),
                ("campaign-theta", ["Campaign"], "theta against Omega (Eq. 14)", "images"),
                ("campaign-cost", ["Campaign"], "CPU seconds per rule", "frames"),
            ]
            for view, menu, row, kind in steps:
                tools.evaluate("__drumflow.home()")
                for entry in menu:
                    if not tools.evaluate(f"__drumflow.clickText({json.dumps(entry)})"):
                        raise ReportCheckError(f"{report_html}: no menu entry {entry!r}")
                    time.sleep(0.3)
                wait_for(f"!!__drumflow.clickRow({json.dumps(row)})", f"the result {row!r} under {' > '.join(menu)}")
                check = ("__drumflow.shown().images.length > 0" if kind == "images"
                         else "__drumflow.shown().frames.some(f => f.startsWith('data:text/html'))")
                wait_for(check, f"the {kind} of {row!r}")
                time.sleep(0.5)  # let the view paint before the screenshot
                tools.screenshot(screenshot_dir / f"report-{view}.png")
                seen[view] = tools.evaluate("__drumflow.shown()")
        finally:
            tools.close()
    return seen


def _main(argv=None) -> int:
    parser = ArgumentParser(prog="python -m drumflow.report", description="Check a report in headless Chromium.")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="open the report, click through it and keep screenshots")
    check.add_argument("report", type=Path)
    check.add_argument("--case", required=True, help="the case whose figures to open")
    check.add_argument("--screenshots", type=Path, default=Path("results"), metavar="DIR")
    args = parser.parse_args(argv)
    seen = check_report(args.report, args.screenshots, case=args.case)
    for view, shown in seen.items():
        print(f"{view}: {len(shown['images'])} figure(s), {len(shown['frames'])} table frame(s)")
    print(f"screenshots: {args.screenshots}/report-*.png")
    return 0


def main(argv=None) -> int:
    """``python -m drumflow.report check REPORT.html --case CASE --screenshots DIR``.

    A report that does not show what it should is one line on stderr and exit 2.
    """
    return run_cli(_main, argv)
