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
    .venv/bin/python benchmarks/dem_throughput.py --smoke [-o CSV]   # the whole path in seconds

The machine is shared and noisy: compare medians and ratios, not single runs.
"""

import csv
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import yaml

from dem_cases.deck import render_deck
from dem_cases.logs import TIMING_PARTS, Loop, parse_log
from dem_cases.physics import NEIGHBOR_SKIN
from dem_cases.runner import liggghts_command, read_run_folder, restart_files
from dem_cases.spec import builtin_scene, load_scene
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import check_output_path

HERE = Path(__file__).resolve().parent

SMOKE_TIMESTEP = 0.18
"""--smoke's time step (of the Rayleigh time): a third of the smoke scene's steps, inside the schema's caps."""
SMOKE_STEPS = 400
SMOKE_VARIANT = "skin 0.5 d, sort every 100 steps"
"""--smoke's one variant besides the deck: it changes both the neighbour line and the atom sorting."""



@dataclass(frozen=True)
class Variant:
    """One way of running the deck: MPI ranks, skin, and extra LIGGGHTS settings.

    ``neigh`` is appended to ``neigh_modify delay 0`` (``{binsize}`` becomes
    one skin plus one diameter, in m); ``atom_modify`` follows
    ``read_restart``; ``dumps`` keeps the deck's dump and restart lines.
    """

    label: str
    nprocs: int = 1
    skin: float = NEIGHBOR_SKIN
    neigh: str = ""
    atom_modify: str = ""
    dumps: bool = False


VARIANTS = [
    Variant("deck"),
    Variant("deck", nprocs=2),
    Variant("skin 0.1 d", skin=0.1),
    Variant("skin 0.4 d", skin=0.4),
    Variant("skin 0.5 d", skin=0.5),
    Variant("skin 0.75 d", skin=0.75),
    Variant("skin 1.0 d", skin=1.0),
    Variant("bins of one skin+d", neigh=" binsize {binsize}"),
    Variant("check every 5 steps", neigh=" every 5 check yes"),
    Variant("sort every 100 steps", atom_modify="atom_modify sort 100 0.0"),
    Variant("no atom sort", atom_modify="atom_modify sort 0 0.0"),
    Variant("sort every 20 steps", atom_modify="atom_modify sort 20 0.0"),
    Variant("skin 0.5 d, sort every 100 steps", skin=0.5, atom_modify="atom_modify sort 100 0.0"),
    Variant("skin 0.5 d, sort every 20 steps", skin=0.5, atom_modify="atom_modify sort 20 0.0"),
    Variant("skin 0.75 d, sort every 100 steps", skin=0.75, atom_modify="atom_modify sort 100 0.0"),
    Variant("skin 0.5 d, bins of one skin+d", skin=0.5, neigh=" binsize {binsize}"),
    Variant("with dumps and restarts", dumps=True),
]
"""Every variant; ``--variants`` picks some by label (``deck`` is always timed)."""


def smoke_scene(path: Path) -> Path:
    """The smoke scene at :data:`SMOKE_TIMESTEP` of the Rayleigh time, written to `path`."""
    data = load_scene(builtin_scene("smoke")).to_dict()
    data["numerics"]["timestep_fraction"] = SMOKE_TIMESTEP
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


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


def time_variant(workdir: Path, derived: dict, variant: Variant, steps: int) -> Loop:
    """The LIGGGHTS loop of `steps` rotating steps of `variant` from the start restart.

    Returns the parsed loop: its wall seconds, its timing breakdown
    (Pair, Neigh, Comm, Outpt, Other) and its neighbour-list builds.
    """
    d = derived["grain_diameter_si"]
    rotate = (workdir / "rotate.turning").read_text()
    dropped = ("run",) if variant.dumps else ("dump", "restart", "run")
    run_lines = [line for line in rotate.splitlines() if not line.startswith(dropped)] + [f"run {steps}"]
    (workdir / "rotate.lmp").write_text("\n".join(run_lines) + "\n")
    resume = (workdir / "in.resume.orig").read_text()
    neigh = variant.neigh.format(binsize=(variant.skin + 1.0) * d)
    neighbor = f"neighbor {variant.skin * d!r} bin\nneigh_modify delay 0{neigh}"
    resume = re.sub(r"^neighbor .*\nneigh_modify .*$", neighbor, resume, flags=re.M)
    if variant.atom_modify:
        resume = re.sub(r"^(read_restart .*)$", rf"\1\n{variant.atom_modify}", resume, flags=re.M)
    (workdir / "in.resume").write_text(resume)
    for folder in ("dumps", "restart"):
        for path in (workdir / folder).glob("drum.*"):
            if folder == "dumps" or path.name != f"drum.{derived['steps']['fill']}.restart":
                path.unlink()
    restart = f"restart/drum.{derived['steps']['fill']}.restart"
    command = [*liggghts_command(variant.nprocs), "-in", "in.resume", "-var", "restart_file", restart,
               "-log", "bench.log", "-echo", "none"]
    subprocess.run(command, cwd=workdir, check=True, stdout=subprocess.DEVNULL)
    return parse_log(workdir / "bench.log").loops[-1]


def pick_variants(labels: str | None, only_deck: bool) -> list[Variant]:
    """The variants to time: the deck's own (``only_deck``), those named in `labels`, or all.

    Raises
    ------
    ValueError
        Naming the labels that are no variant's.
    """
    if only_deck:
        return [v for v in VARIANTS if v.label == "deck"]
    if labels is None:
        return list(VARIANTS)
    wanted = [label.strip() for label in labels.split(";")]
    unknown = sorted(set(wanted) - {v.label for v in VARIANTS})
    if unknown:
        known = ", ".join(sorted({v.label for v in VARIANTS}))
        raise ValueError(f"unknown {', '.join(unknown)} (known: {known})")
    return [v for v in VARIANTS if v.label == "deck" and v.nprocs == 1 or v.label in wanted]


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=HERE.parent / "dem_cases/scenes/default.yaml")
    parser.add_argument("--from-run", type=Path, metavar="RUNDIR",
                        help="time this finished run folder's deck from its newest restart (no fill)")
    parser.add_argument("--steps", type=int, default=20000, help="rotating steps per timing")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only-deck", action="store_true",
                        help="time only the deck's own settings on 1 and 2 processes (for big drums)")
    parser.add_argument("--variants", metavar="LABELS",
                        help="labels of the variants to time, separated by ';' (the deck on one rank always)")
    parser.add_argument("--smoke", action="store_true",
                        help=f"the whole path in seconds: the smoke drum at {SMOKE_TIMESTEP} of the Rayleigh time,"
                             f" {SMOKE_STEPS} steps, once, the deck and {SMOKE_VARIANT!r} on one rank; writes only"
                             " the -o given")
    parser.add_argument("-o", "--output", type=Path, help="the timings (default benchmarks/results/dem_throughput.csv;"
                                                          " with --smoke, none)")
    args = parser.parse_args(argv)
    if args.smoke and (args.from_run is not None or args.variants is not None or args.only_deck):
        parser.error("--smoke times the smoke drum's deck and one variant: drop --from-run, --variants, --only-deck")
    if args.smoke:
        args.steps, args.repeats, args.variants = SMOKE_STEPS, 1, SMOKE_VARIANT
    if args.steps < 4 or args.repeats < 1:
        parser.error(f"--steps {args.steps}, --repeats {args.repeats}: allowed: at least 4 steps and 1 repeat")
    if args.output is None and not args.smoke:
        args.output = HERE / "results/dem_throughput.csv"
    if args.output is not None:
        check_output_path(args.output)
    try:
        variants = pick_variants(args.variants, args.only_deck)
    except ValueError as exc:
        parser.error(f"--variants: {exc}")

    with tempfile.TemporaryDirectory(prefix="drumflow-bench-") as tmp:
        if args.smoke:
            args.scene = smoke_scene(Path(tmp) / "smoke.yaml")
        if args.from_run is not None:
            workdir, derived = from_run(args.from_run, Path(tmp))
        else:
            workdir, derived = fill_once(args.scene, Path(tmp))
            # Keep the turning walls of the real deck; the fill run blanked rotate.lmp.
            render_deck(load_scene(args.scene), Path(tmp) / "pristine")
            (workdir / "rotate.turning").write_text((Path(tmp) / "pristine" / "rotate.lmp").read_text())
            (workdir / "in.resume.orig").write_text((Path(tmp) / "pristine" / "in.resume").read_text())
        time_variant(workdir, derived, VARIANTS[0], args.steps // 4)  # warm the caches
        rows = []
        for repeat in range(args.repeats):
            for variant in variants:
                loop = time_variant(workdir, derived, variant, args.steps)
                rate = loop.atoms * loop.steps / loop.seconds
                rows.append({"variant": variant.label, "nprocs": variant.nprocs, "skin_d": variant.skin,
                             "repeat": repeat, "atoms": loop.atoms, "steps": loop.steps,
                             "particle_steps_per_second": round(rate),
                             "neighbor_builds": loop.neighbor_builds,
                             **{f"{part.lower()}_share": round(loop.timing[part] / loop.seconds, 4)
                                for part in TIMING_PARTS if part in loop.timing}})
                shares = " ".join(f"{part} {100 * loop.timing[part] / loop.seconds:4.1f}%"
                                  for part in TIMING_PARTS if part in loop.timing)
                print(f"repeat {repeat}: {variant.label:24s} np={variant.nprocs}  {rate / 1e6:6.2f} M particle-steps/s"
                      f"  builds every {loop.steps / max(loop.neighbor_builds or 0, 1):5.1f} steps  {shares}",
                      file=sys.stderr)

    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        with open(args.output, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)

    def median(label, nprocs):
        return statistics.median(r["particle_steps_per_second"] for r in rows
                                 if r["variant"] == label and r["nprocs"] == nprocs)

    base = median("deck", 1)
    source = args.from_run if args.from_run is not None else "the smoke drum" if args.smoke else args.scene.name
    print(f"\n{source}: {derived['particle_count']} grains, {args.steps} rotating steps,"
          f" {args.repeats} repeats; medians")
    print(f"{'variant':24s} {'np':>3s} {'M p-steps/s':>12s} {'vs deck np=1':>13s}")
    for variant in variants:
        value = median(variant.label, variant.nprocs)
        print(f"{variant.label:24s} {variant.nprocs:3d} {value / 1e6:12.2f} {value / base:13.2f}")
    print(f"\nwritten {args.output}" if args.output is not None else "\nnothing written (--smoke without -o)")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
