"""Shared test helpers: the LIGGGHTS skip, strict mode for CI, and a small file system to fill.

A test that needs something this machine may lack (LIGGGHTS, a SLURM
cluster on localhost, Chromium, the right to mount a file system) skips,
saying why: on a developer's laptop that is right. With ``DRUMFLOW_STRICT=1``
in the environment, as ``.ci/run`` sets it, every such skip is a failure
instead, so that a green CI means the real LIGGGHTS, SLURM and Chromium ran.
"""

import contextlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

STRICT_VARIABLE = "DRUMFLOW_STRICT"


def strict() -> bool:
    """True when ``DRUMFLOW_STRICT=1``: a test that would skip fails instead."""
    return os.environ.get(STRICT_VARIABLE, "") == "1"


def pytest_report_header(config):
    if strict():
        return f"{STRICT_VARIABLE}=1: a skip is a failure"
    return None


HEAVY_FIRST = (
    "tests/workflow/test_smoke.py",
    "tests/workflow/test_slurm.py",
    "tests/workflow/test_kill_anywhere.py",
    "tests/workflow/test_stress.py",
    "tests/dem_cases/test_runner.py",
    "tests/postproc/test_dumps.py",
    "tests/workflow/test_config.py",
    "tests/workflow/test_locks.py",
    "tests/dem_cases/test_fills.py",
    "tests/workflow/test_shared_fills.py",
    "tests/postproc/test_contacts.py",
)
"""The modules that take longest (``pytest --durations``), longest first: collected first, so that ``make
test``'s workers (pytest-xdist, ``--dist loadgroup``) start them first and finish together."""

_SHARED_SCOPES = ("class", "module", "package")


def _shared_fixture_group(item) -> str | None:
    """The module of a test that uses a class- or module-scoped fixture (a DEM run, a campaign), else None.

    The tests sharing such a fixture go to one xdist worker, so that it is
    built once; the others are spread one by one.
    """
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    for name in item.fixturenames:
        definitions = info.name2fixturedefs.get(name)
        if definitions and definitions[-1].scope in _SHARED_SCOPES:
            return item.nodeid.split("::", 1)[0]
    return None


def pytest_collection_modifyitems(config, items):
    """Skip the tests that need LIGGGHTS when it is not installed, saying why; order and group for xdist."""
    rank = {path: k for k, path in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::", 1)[0], len(rank)))  # stable: else as collected
    for item in items:
        group = _shared_fixture_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="liggghts is not on PATH (make install puts it there)")
    for item in items:
        if "dem" in item.keywords:
            item.add_marker(skip)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under ``DRUMFLOW_STRICT=1``, report a skip (by marker or by ``pytest.skip``) as a failure."""
    outcome = yield
    report = outcome.get_result()
    if not (strict() and report.skipped) or hasattr(report, "wasxfail"):
        return
    reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
    reason = reason.removeprefix("Skipped: ")
    report.outcome = "failed"
    report.longrepr = f"{STRICT_VARIABLE}=1 turns this skip into a failure: {reason}"


@pytest.fixture
def small_tmpfs():
    """Mount a tmpfs of a given size and return its path; it is unmounted after the test.

    ``small_tmpfs(65536)`` gives a folder on a 64 KiB file system, to fill.
    The test skips (fails under ``DRUMFLOW_STRICT=1``) where mounting is not
    permitted.
    """
    with contextlib.ExitStack() as stack:

        def mount(size_bytes: int) -> Path:
            where = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="drumflow-tmpfs-")))
            if shutil.which("mount") is None:
                pytest.skip("mount is not on PATH; a full disk needs a small tmpfs")
            done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_bytes}", "tmpfs", str(where)],
                                  capture_output=True, text=True, check=False)
            if done.returncode != 0:
                pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or 'not permitted'}; run as root)")
            stack.callback(subprocess.run, ["umount", "-l", str(where)], capture_output=True, check=False)
            return where

        yield mount
