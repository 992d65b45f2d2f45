"""Post-processing throughput: atom-frames per second per reader path, and its cost next to the DEM's.

On the dumps of ``benchmarks/validate_ave_spatial.py`` (the default drum,
1414 grains, 242 frames, dumped both as text and binary; run that script
first), it times for each reader path (``mdanalysis`` and ``pandas`` on the
text dumps, ``binary`` on the binary ones):

* reading alone (all frames, float64 arrays), in atom-frames per second;
* the whole ``coarse_grain`` (reading, surface, rotation fit, window,
  profiles), in seconds and as a fraction of the DEM wall time that made
  the dumps (the goal is at most 1%);

and the analysis alone on frames already in memory. Each is the best of
``--repeat`` runs (the machine is shared). Results go to
``benchmarks/results/postproc_throughput.csv`` and ``.json``
(``--output-dir`` to change it). ``--run`` times another run folder with
both kinds of dumps: a small one with ``--repeat 1`` takes seconds.

Usage::

    python benchmarks/validate_ave_spatial.py   # once, makes the run (about 2 min)
    python benchmarks/postproc_throughput.py [--repeat 3] [--run RUNDIR] [--output-dir DIR]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pandas as pd

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path
from postproc.dumps import expand_dump_paths, read_dumps, scan_dumps
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "runs" / "postproc_ave_spatial" / "case"
RESULTS = ROOT / "benchmarks" / "results"


def best_of(repeat: int, func):
    times = []
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return min(times), result


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=RUN, help="a run folder with dumps/ (text and .bin) and scene.json")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--output-dir", type=Path, default=RESULTS,
                        help="for postproc_throughput.csv and .json (default benchmarks/results)")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: allowed: an integer >= 1")
    if not (args.run / "scene.json").exists():
        print(f"no run at {args.run}: run benchmarks/validate_ave_spatial.py first", file=sys.stderr)
        return 2
    check_output_path(args.output_dir / "postproc_throughput.csv")
    geometry = DrumGeometry.from_scene(args.run)
    wall_file = args.run / "wall_time_s.txt"
    dem_wall = float(wall_file.read_text()) if wall_file.exists() else None
    rows = []
    for reader, kind in (("binary", "binary"), ("pandas", "text"), ("mdanalysis", "text")):
        files = expand_dump_paths([args.run / "dumps"], prefer=kind)
        headers = scan_dumps(files, geometry.dump_columns)
        atom_frames = headers[0].natoms * len(headers)
        read_s, frames = best_of(args.repeat, lambda: list(read_dumps(files, reader=reader, columns=geometry.dump_columns)))
        total_s, _ = best_of(
            args.repeat,
            lambda: coarse_grain(read_dumps(files, reader=reader, columns=geometry.dump_columns), geometry, ProfileSettings()),
        )
        analysis_s, _ = best_of(args.repeat, lambda: coarse_grain(frames, geometry, ProfileSettings()))
        rows.append(
            {
                "reader": reader,
                "dumps": kind,
                "frames": len(headers),
                "atoms": headers[0].natoms,
                "read_s": read_s,
                "read_atom_frames_per_s": atom_frames / read_s,
                "analysis_s": analysis_s,
                "analysis_atom_frames_per_s": atom_frames / analysis_s,
                "total_s": total_s,
                "total_atom_frames_per_s": atom_frames / total_s,
                "dem_wall_s": dem_wall,
                "fraction_of_dem": None if dem_wall is None else total_s / dem_wall,
            }
        )
    table = pd.DataFrame(rows)
    args.output_dir.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.output_dir / "postproc_throughput.csv", index=False, float_format="%.4g")
    (args.output_dir / "postproc_throughput.json").write_text(
        json.dumps({"command": "python benchmarks/postproc_throughput.py", "run": str(args.run), "rows": rows}, indent=2) + "\n"
    )
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
