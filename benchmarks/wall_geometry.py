"""Mesh against primitive end walls: the frictionless drum of benchmarks/tradeoff.yaml with its end walls as meshes.

drumflow's frictionless end walls are LIGGGHTS primitive planes (``wall/gran
... primitive zplane``); its rotating frictional ones must be meshes
(``mesh/surface ... surface_ang_vel``), since a primitive plane cannot turn
in its own plane. This benchmark measures what the wall's implementation
alone costs and changes: the tradeoff campaign's ``smooth`` group (default
drum, Omega = 0.02, frictionless end walls, seeds 1-5) is rendered again
and its two planes replaced by static triangle meshes of the same planes
(the rotating deck's STL files, with the same zero friction), then run,
coarse-grained and fitted as the workflow does. ``benchmarks/tradeoff.py
--walls DIR`` sets these runs against the smooth group's.

Usage (about 8 CPU-minutes, one run at a time; ``--smoke`` runs one seed of
the smoke drum with short phases instead, in seconds)::

    .venv/bin/python benchmarks/wall_geometry.py -o /work/wall-geometry-run
"""

from __future__ import annotations

import json
import sys
import shutil
import tempfile
from pathlib import Path

from dem_cases.deck import render_deck
from dem_cases.runner import run_case
from dem_cases.spec import builtin_scene, load_scene, parse_scene
from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import write_json
from model import fit_profile_file
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps
from tradeoff import BASE_SETTINGS, FIT_SETTINGS  # benchmarks/tradeoff.py, beside this script

SEEDS = (1, 2, 3, 4, 5)

SMOKE = {"numerics": {"timestep_fraction": 0.18, "dump_interval": {"seconds": 0.02}},
         "phases": {"transient": {"seconds": 0.2}, "average": {"seconds": 0.4}}}
"""--smoke's changes to the smoke drum (H = 10 d): a third of its steps, short phases, 20 frames averaged."""


def smooth_scene(seed: int, end_walls: str = "frictionless", smoke: bool = False):
    """The tradeoff campaign's smooth case (or, for its meshes, the rotating one) with `seed`.

    With `smoke`, the same on the smoke drum with :data:`SMOKE`'s short phases: the whole path in seconds.
    """
    data = load_scene(builtin_scene("smoke" if smoke else "default")).to_dict()
    if smoke:
        for block, changes in SMOKE.items():
            data[block].update(changes)
    data["drum"]["omega"] = 0.02
    data["drum"]["end_walls"] = end_walls
    if end_walls == "rotating":
        data["friction"]["particle_end_wall"] = 0.0
    else:
        del data["friction"]["particle_end_wall"]
    data["seed"] = seed
    return parse_scene(data, source=f"smooth seed {seed}")


def mesh_walls(rundir: Path, seed: int, smoke: bool = False) -> None:
    """Replace the rendered deck's primitive end planes by static meshes of the same planes."""
    with tempfile.TemporaryDirectory() as folder:
        render_deck(smooth_scene(seed, "rotating", smoke), Path(folder) / "rotating")
        shutil.copytree(Path(folder) / "rotating" / "meshes", rundir / "meshes")
    physics = rundir / "physics.lmp"
    lines = physics.read_text().splitlines()
    planes = [i for i, line in enumerate(lines) if line.startswith(("fix end_lo ", "fix end_hi "))]
    if len(planes) != 2 or "primitive type 3 zplane" not in lines[planes[0]]:
        raise SystemExit(f"error: {physics}: no primitive end planes to replace")
    model = lines[planes[0]].split(" primitive ")[0].split("wall/gran ")[1]
    mesh = [
        "fix end_lo all mesh/surface file meshes/end_lo.stl type 3",
        "fix end_hi all mesh/surface file meshes/end_hi.stl type 3",
        f"fix end_walls all wall/gran {model} mesh n_meshes 2 meshes end_lo end_hi",
    ]
    lines[planes[0]:planes[1] + 1] = mesh
    physics.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, required=True, help="folder for the run folders")
    parser.add_argument("--smoke", action="store_true",
                        help="one seed of the smoke drum with short phases (seconds), for the whole path")
    args = parser.parse_args(argv)
    if args.output.exists() and not args.output.is_dir():
        parser.error(f"-o {args.output}: not a folder")
    seeds = SEEDS[:1] if args.smoke else SEEDS
    for seed in seeds:
        case = f"wall_mesh_seed{seed}"
        rundir = args.output / "results" / "run_liggghts" / case
        fit_path = rundir / "fit.json"
        if fit_path.exists():
            continue
        scene_dir = args.output / "results" / "render_deck" / case
        if not (rundir / "diagnostics.json").exists():
            shutil.rmtree(rundir, ignore_errors=True)
            render_deck(smooth_scene(seed, smoke=args.smoke), rundir, dump_format="binary")
            mesh_walls(rundir, seed, args.smoke)
            run_case(rundir, nprocs=1)
        scene_dir.mkdir(parents=True, exist_ok=True)
        shutil.copy(rundir / "scene.json", scene_dir / "scene.json")
        profile = coarse_grain_dumps([rundir / "dumps"], DrumGeometry.from_scene(rundir / "scene.json"),
                                     ProfileSettings(**BASE_SETTINGS))
        profile.write(rundir / "profiles.csv")
        record = fit_profile_file(rundir / "profiles.csv", omega=0.02, **FIT_SETTINGS)
        write_json(fit_path, record)
        fitted = f"gamma0 {record['fit']['gamma0']:.4f}" if record.get("fit") else f"not fitted ({record['status']})"
        print(f"{case}: {fitted}, theta {record['theta_deg']:.2f} deg", flush=True)
    print(json.dumps({"runs": len(seeds), "folder": str(args.output)}))
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
