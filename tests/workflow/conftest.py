"""Fixtures of the workflow tests: Debian's Chromium for the report checks."""

import os
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def chromium():
    """Debian's chromium, installed here if missing and this is a Debian machine run as root."""
    exe = shutil.which("chromium")
    if exe is None and os.geteuid() == 0 and shutil.which("apt-get"):
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        subprocess.run(["apt-get", "update"], capture_output=True, check=False)
        subprocess.run(["apt-get", "install", "-y", "--no-install-recommends", "chromium"], capture_output=True,
                       check=False, env=env)
        exe = shutil.which("chromium")
    if exe is None:
        pytest.skip("chromium is not installed and could not be installed here (make chromium, as root on Debian)")
    return exe
