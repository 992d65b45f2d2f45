"""A campaign's cost: CPU and wall seconds of each job.

A LIGGGHTS run's CPU seconds are the runner's, ``cpu_time_s`` in its
``diagnostics.json`` (every rank, the kernel's count of the reaped processes;
:mod:`drumflow_base.run_record`). Every other job's, and the wall seconds and
memory of all, come from Snakemake's benchmark files, whose ``cpu_time``
samples the job's processes (every 30 s after its first 30) and so misses the
end of a long job: for the runs it is kept beside the runner's as a
cross-check only.
"""

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from drumflow.campaign.errors import CampaignError
from drumflow_base.run_record import RunRecordError, read_diagnostics

__all__ = ["COST_COLUMNS", "cost_table"]

COST_COLUMNS = ["rule", "case", "wall_s", "cpu_s", "snakemake_cpu_s", "max_rss_mb"]
"""The columns of :func:`cost_table`."""


def cost_table(benchmarks: Mapping[str, Mapping[str, str | Path]],
               diagnostics: Mapping[str, str | Path] | None = None) -> pd.DataFrame:
    """CPU and wall seconds of each job: the runner's CPU seconds for the runs, Snakemake's for the rest.

    Parameters
    ----------
    benchmarks : mapping
        ``{rule: {case: path to its benchmark TSV}}``.
    diagnostics : mapping, optional
        ``{case: path to its diagnostics.json}``, for the ``run_liggghts``
        jobs: their ``cpu_s`` is the run's ``cpu_time_s``.

    Returns
    -------
    DataFrame
        One row per (rule, case), the columns of :data:`COST_COLUMNS`:
        ``wall_s``; ``cpu_s``, the runner's ``cpu_time_s`` for a job with a
        run record that holds one, else Snakemake's; ``snakemake_cpu_s``,
        Snakemake's ``cpu_time`` (the CPU time of the job and its child
        processes, LIGGGHTS' MPI ranks included, as sampled), the
        cross-check; and ``max_rss_mb``. Snakemake's values are means over
        repeated measurements.

    Raises
    ------
    CampaignError
        If a ``diagnostics.json`` is missing or malformed, naming it and the field.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> folder = tempfile.TemporaryDirectory()
    >>> bench, diag = Path(folder.name, "run.tsv"), Path(folder.name, "diagnostics.json")
    >>> _ = bench.write_text("s\\tmax_rss\\tcpu_time\\n300.0\\t250.0\\t270.0\\n")
    >>> _ = diag.write_text(json.dumps({"cpu_time_s": 296.5}))
    >>> row = cost_table({"run_liggghts": {"c1": bench}}, {"c1": diag}).iloc[0]
    >>> float(row.cpu_s), float(row.snakemake_cpu_s), float(row.wall_s)
    (296.5, 270.0, 300.0)
    >>> folder.cleanup()
    """
    diagnostics = diagnostics or {}
    rows = []
    for rule, paths in benchmarks.items():
        for case, path in paths.items():
            table = pd.read_csv(path, sep="\t")
            sampled = float(table["cpu_time"].mean())
            cpu = None
            if rule == "run_liggghts" and case in diagnostics:
                try:
                    cpu = read_diagnostics(diagnostics[case]).cpu_time_s
                except RunRecordError as exc:
                    raise CampaignError(str(exc)) from None
            rows.append({
                "rule": rule, "case": case,
                "wall_s": float(table["s"].mean()),
                "cpu_s": sampled if cpu is None else cpu,
                "snakemake_cpu_s": sampled,
                "max_rss_mb": float(pd.to_numeric(table["max_rss"], errors="coerce").mean()),
            })
    return pd.DataFrame(rows, columns=COST_COLUMNS)
