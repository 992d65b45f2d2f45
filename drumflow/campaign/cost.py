"""A campaign's cost: CPU and wall seconds of each job, from Snakemake's benchmark files."""

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

__all__ = ["cost_table"]



def cost_table(benchmarks: Mapping[str, Mapping[str, str | Path]]) -> pd.DataFrame:
    """CPU and wall seconds of each job, from Snakemake's benchmark files.

    Parameters
    ----------
    benchmarks : mapping
        ``{rule: {case: path to its benchmark TSV}}``.

    Returns
    -------
    DataFrame
        One row per (rule, case): ``wall_s``, ``cpu_s`` (the CPU time of the
        job and its child processes, LIGGGHTS' MPI ranks included) and
        ``max_rss_mb``; the mean is taken over repeated measurements.
    """
    rows = []
    for rule, paths in benchmarks.items():
        for case, path in paths.items():
            table = pd.read_csv(path, sep="\t")
            rows.append({
                "rule": rule, "case": case,
                "wall_s": float(table["s"].mean()),
                "cpu_s": float(table["cpu_time"].mean()),
                "max_rss_mb": float(pd.to_numeric(table["max_rss"], errors="coerce").mean()),
            })
    return pd.DataFrame(rows, columns=["rule", "case", "wall_s", "cpu_s", "max_rss_mb"])


