"""Two workflows on one results folder: the second meets Snakemake's own lock and its message.

The first Snakemake runs the smoke campaign; once it holds its locks in
``.snakemake/locks`` a second one is started on the same folder and config.
It must stop before any job with Snakemake's "Directory cannot be locked"
error. The first is then interrupted as Ctrl-C does, which releases the
locks, and a dry run of the second finds the folder free.
"""

import os
import signal
import subprocess
import time

import pytest

from tests.workflow.workflow_helpers import CONFIG_DIR, run_snakemake, snakemake_command

pytestmark = [pytest.mark.workflow, pytest.mark.dem]

CONFIG = str(CONFIG_DIR / "smoke.yaml")


def test_a_second_workflow_on_a_running_results_folder_meets_snakemakes_lock(tmp_path):
    locks = tmp_path / ".snakemake" / "locks"
    with (tmp_path / "first.log").open("w") as log:
        first = subprocess.Popen(snakemake_command(tmp_path, "--cores", "1", "--configfile", CONFIG), stdout=log,
                                 stderr=subprocess.STDOUT, start_new_session=True, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while not (locks.is_dir() and any(locks.iterdir())):
            assert first.poll() is None, (tmp_path / "first.log").read_text()[-3000:]
            assert time.monotonic() < deadline, "the first workflow took no lock within 120 s"
            time.sleep(0.1)
        second = run_snakemake(tmp_path, "--cores", "1", "--configfile", CONFIG, timeout=120)
        assert first.poll() is None, "the first workflow ended before the second one was tried"
    finally:
        killed = False
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGINT)
            try:
                first.wait(timeout=180)  # a loaded machine once took over 60 s to stop its jobs
            except subprocess.TimeoutExpired:
                os.killpg(first.pid, signal.SIGKILL)  # a killed Snakemake leaves its locks: say so below
                first.wait()
                killed = True
    first_log = (tmp_path / "first.log").read_text()[-3000:]
    assert not killed, f"the first workflow did not stop within 180 s of Ctrl-C: {first_log}"
    assert second.returncode == 1, second.stdout[-3000:]
    assert "Error: Directory cannot be locked." in second.stdout
    assert "It can be removed with the --unlock argument." in second.stdout
    assert "rule render_deck:" not in second.stdout and "rule run_liggghts:" not in second.stdout  # no job started
    free = run_snakemake(tmp_path, "--cores", "1", "--configfile", CONFIG, "--dry-run", timeout=120)
    assert free.returncode == 0, free.stdout[-3000:]
    assert "cannot be locked" not in free.stdout, "the interrupted workflow left its lock behind"
