"""The workflow through snakemake-executor-plugin-slurm on a real one-node SLURM on localhost.

``slurm_localhost.sh`` installs Debian's slurm-wlm and munge if they are
missing and starts munged, slurmctld and slurmd with their state in a
temporary folder; the test skips, saying why, where that cannot be done (not
root, no apt-get, a daemon that will not start), and fails instead under
``DRUMFLOW_STRICT=1`` (tests/conftest.py), as in CI. One smoke case is then run
with ``--profile profiles/slurm``: LIGGGHTS, the coarse-graining and the
drum picture go to SLURM as jobs, the cheap rules run locally.
"""

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.workflow.workflow_helpers import REPO, run_snakemake, write_config

pytestmark = [pytest.mark.workflow, pytest.mark.dem]

SCRIPT = Path(__file__).with_name("slurm_localhost.sh")
SUBMITTED = ("run_liggghts", "coarse_grain_profiles", "draw_drum", "coarse_grain_variant", "coarse_grain_variant")
"""The jobs that go to SLURM: LIGGGHTS, the profiles, the picture and the two analysis variants of the profiles."""


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    state = tmp_path_factory.mktemp("slurm")
    if shutil.which("bash") is None:
        pytest.skip("bash is needed to start SLURM")
    started = subprocess.run(["bash", str(SCRIPT), "start", str(state)], capture_output=True, text=True, timeout=300)
    if started.returncode == 3:
        pytest.skip(started.stderr.strip().splitlines()[-1])
    assert started.returncode == 0, started.stderr
    yield state
    subprocess.run(["bash", str(SCRIPT), "stop", str(state)], capture_output=True, text=True, timeout=60)


def test_one_smoke_case_runs_through_slurm_with_mpi_ranks_from_threads(cluster, tmp_path):
    # The short phases of drumflow/kill_anywhere.py: what is tested is the plumbing, not the physics.
    config = write_config(tmp_path / "slurm.yaml", campaign={
        "name": "slurm", "set": {"phases.transient": {"seconds": 0.5}, "phases.average": {"seconds": 0.6}},
        "groups": [{"scene": "smoke", "label": "h10", "sweep": {"drum.omega": [0.03]}}]})
    # --jobs 4: the four jobs after LIGGGHTS are submitted together and found finished at one status check;
    # status checks every 2 s rather than the default 10, as one job's wait for it is this test's cost.
    result = run_snakemake(
        tmp_path, "--profile", str(REPO / "profiles" / "slurm"), "--configfile", str(config),
        "--jobs", "4", "--set-threads", "run_liggghts=2",
        "--default-resources", "slurm_partition=debug", "slurm_account=drumflow", "mem_mb=1000", "runtime=30",
        "--set-resources", "run_liggghts:mem_mb=1000", "coarse_grain_profiles:mem_mb=1000",
        "coarse_grain_variant:mem_mb=1000",
        "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "2",
        "--seconds-between-status-checks", "2",
        timeout=420,
    )
    (tmp_path / "snakemake.log").write_text(result.stdout)
    assert result.returncode == 0, result.stdout[-6000:]
    case = "slurm_h10_omega0.03"
    diagnostics = json.loads((tmp_path / "results" / "run_liggghts" / case / "diagnostics.json").read_text())
    assert diagnostics["nprocs"] == 2, "LIGGGHTS did not get its ranks from the rule's threads"
    submitted = re.findall(r"has been submitted with SLURM jobid \d+ \(log: \S*/slurm_logs/rule_(\w+)/", result.stdout)
    assert sorted(submitted) == sorted(SUBMITTED), "exactly LIGGGHTS, the profiles, their variants and the picture go to SLURM"
    assert (tmp_path / "results" / "plot_campaign" / "slurm" / "parameters.html").is_file()
