"""Shared test helpers."""

import shutil

import pytest


def pytest_collection_modifyitems(config, items):
    """Skip the tests that need LIGGGHTS when it is not installed, saying why."""
    if shutil.which("liggghts"):
        return
    skip = pytest.mark.skip(reason="liggghts is not on PATH (make install puts it there)")
    for item in items:
        if "dem" in item.keywords:
            item.add_marker(skip)
