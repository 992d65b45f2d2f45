"""LIGGGHTS throughput of a drumflow scene: particle-steps per second.

Fills the drum of a scene once, then times the rotating phase from that
restart on 1 and 2 processes, and with other neighbour-list settings than
the deck's own, a few times each. Prints medians and their ratio to the
deck's setting and writes every timing to a CSV. ``--from-run`` times the
deck of a finished run folder from its newest restart instead, which
spares a big drum its fill.

Usage::

    .venv/bin/python benchmarks/dem_throughput.py [--scene dem_cases/scenes/default.yaml | --from-run RUNDIR]
        [--steps 20000] [--repeats 3] [--only-deck] [-o benchmarks/results/dem_throughput.csv]

The machine is shared and noisy: compare medians and ratios, not single runs.
"""

import argparse
import csv
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from dem_cases.deck import render_deck
from dem_cases.logs import parse_log
from dem_cases.physics import NEIGHBOR_SKIN
from dem_cases.runner import liggghts_command, read_run_folder, restart_files
from dem_cases.spec import load_scene

HERE = Path(__file__).resolve().parent

# (label, processes, skin in d, extra neigh_modify arguments)
VARIANTS = [
    ("deck", 1, NEIGHBOR_SKIN, ""),
    ("deck", 2, NEIGHBOR_SKIN, ""),
    ("skin 0.1 d", 1, 0.1, ""),
    ("skin 0.5 d", 1, 0.5, ""),
    ("skin 1.0 d", 1, 1.0, ""),
    ("bins of one skin+d", 1, NEIGHBOR_SKIN, " binsize {binsize}"),
    ("check every 5 steps", 1, NEIGHBOR_SKIN, " every 5 check yes"),
]


def fill_once(scene_path: Path, workdir: Path) -> tuple[Path, dict]:
    """Render the scene and run only its fill, leaving the restart at the fill's end."""
    render_deck(load_scene(scene_path), workdir)
    (workdir / "rotate.lmp").write_text("# benchmark: stop after the fill\n")
    for folder in ("dumps", "restart"):
        (workdir / folder).mkdir(exist_ok=True)
    command = [*liggghts_command(1), "-in", "in.drum", "-log", "fill.log", "-echo", "none"]
    subprocess.run(command, cwd=workdir, check=True, stdout=subprocess.DEVNULL)
    return workdir, read_run_folder(workdir)["derived"]


def from_run(rundir: Path, workdir: Path) -> tuple[Path, dict]:
    """A copy of a run folder's deck, with its newest restart standing in for the fill's."""
    restarts = restart_files(rundir)
    if not restarts:
        raise SystemExit(f"dem_throughput.py: --from-run {rundir}: no restart file under {rundir / 'restart'}")
    for name in ("scene.json", "in.drum", "in.resume", "physics.lmp", "rotate.lmp"):
        shutil.copy2(rundir / name, workdir / name)
    shutil.copytree(rundir / "meshes", workdir / "meshes")
    for folder in ("dumps", "restart"):
        (workdir / folder).mkdir()
    derived = read_run_folder(workdir)["derived"]
    shutil.copy2(restarts[-1][1], workdir / "restart" / f"drum.{derived['steps']['fill']}.restart")
    (workdir / "rotate.turning").write_text((rundir / "rotate.lmp").read_text())
    (workdir / "in.resume.orig").write_text((rundir / "in.resume").read_text())
    return workdir, derived


def time_variant(workdir: Path, derived: dict, nprocs: int, skin: float, neigh: str, steps: int) -> float:
    """Particle-steps per second of `steps` rotating steps from the fill restart."""
    d = derived["grain_diameter_si"]
    rotate = (workdir / "rotate.turning").read_text()
    run_lines = [line for line in rotate.splitlines()
                 if not line.startswith(("dump", "restart", "run"))] + [f"run {steps}"]
    (workdir / "rotate.lmp").write_text("\n".join(run_lines) + "\n")
    resume = (workdir / "in.resume.orig").read_text()
    neighbor = f"neighbor {skin * d!r} bin\nneigh_modify delay 0{neigh.format(binsize=(skin + 1.0) * d)}"
    resume = re.sub(r"^neighbor .*\nneigh_modify .*$", neighbor, resume, flags=re.M)
    (workdir / "in.resume").write_text(resume)
    restart = f"restart/drum.{derived['steps']['fill']}.restart"
    command = [*liggghts_command(nprocs), "-in", "in.resume", "-var", "restart_file", restart,
               "-log", "bench.log", "-echo", "none"]
    subprocess.run(command, cwd=workdir, check=True, stdout=subprocess.DEVNULL)
    loop = parse_log(workdir / "bench.log").loops[-1]
    return loop.atoms * loop.steps / loop.seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=HERE.parent / "dem_cases/scenes/default.yaml")
    parser.add_argument("--from-run", type=Path, metavar="RUNDIR",
                        help="time this finished run folder's deck from its newest restart (no fill)")
    parser.add_argument("--steps", type=int, default=20000, help="rotating steps per timing")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only-deck", action="store_true",
                        help="time only the deck's own settings on 1 and 2 processes (for big drums)")
    parser.add_argument("-o", "--output", type=Path, default=HERE / "results/dem_throughput.csv")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="drumflow-bench-") as tmp:
        if args.from_run is not None:
            workdir, derived = from_run(args.from_run, Path(tmp))
        else:
            workdir, derived = fill_once(args.scene, Path(tmp))
            # Keep the turning walls of the real deck; the fill run blanked rotate.lmp.
            render_deck(load_scene(args.scene), Path(tmp) / "pristine")
            (workdir / "rotate.turning").write_text((Path(tmp) / "pristine" / "rotate.lmp").read_text())
            (workdir / "in.resume.orig").write_text((Path(tmp) / "pristine" / "in.resume").read_text())
        time_variant(workdir, derived, 1, NEIGHBOR_SKIN, "", args.steps // 4)  # warm the caches
        variants = [v for v in VARIANTS if v[0] == "deck"] if args.only_deck else VARIANTS
        rows = []
        for repeat in range(args.repeats):
            for label, nprocs, skin, neigh in variants:
                rate = time_variant(workdir, derived, nprocs, skin, neigh, args.steps)
                rows.append({"variant": label, "nprocs": nprocs, "skin_d": skin, "repeat": repeat,
                             "atoms": derived["particle_count"], "steps": args.steps,
                             "particle_steps_per_second": round(rate)})
                print(f"repeat {repeat}: {label:22s} np={nprocs}  {rate / 1e6:6.2f} M particle-steps/s",
                      file=sys.stderr)

    args.output.parent.mkdir(parents=True, exist_ok=True)
    with open(args.output, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)

    def median(label, nprocs):
        return statistics.median(r["particle_steps_per_second"] for r in rows
                                 if r["variant"] == label and r["nprocs"] == nprocs)

    base = median("deck", 1)
    source = args.from_run if args.from_run is not None else args.scene.name
    print(f"\n{source}: {derived['particle_count']} grains, {args.steps} rotating steps,"
          f" {args.repeats} repeats; medians")
    print(f"{'variant':24s} {'np':>3s} {'M p-steps/s':>12s} {'vs deck np=1':>13s}")
    for label, nprocs, _, _ in variants:
        value = median(label, nprocs)
        print(f"{label:24s} {nprocs:3d} {value / 1e6:12.2f} {value / base:13.2f}")
    print(f"\nwritten {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
