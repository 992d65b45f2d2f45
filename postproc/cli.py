"""``python -m postproc``: depth profiles and snapshots from drum dumps.

::

    python -m postproc profiles DUMP... -o PROFILES.csv [--scene RUNDIR/scene.json | geometry flags] [options]
    python -m postproc snapshot DUMP... -o PICTURE.png [--scene ... | geometry flags] [--frame K]

A DUMP is a dump file or a directory of them (``RUNDIR/dumps``). The
geometry comes from a drumflow run's ``scene.json`` or, for dumps made
elsewhere, from flags in SI: ``--diameter`` (grain diameter, m; default
twice the median radius in the dump), ``--center X,Y`` (the axis point's
two coordinates across the axis, m), ``--axis``, ``--thickness`` (m),
``--gravity`` (a direction), ``--drum-radius`` (m), ``--omega`` (rad/s,
positive counter-clockwise about +axis) and ``--timestep`` (s).

A bad input (a corrupt or truncated dump, a changing atom count, a dump
without velocities, an empty strip, no surface found, bad geometry, an
output that cannot be written: a path under a regular file, a full disk) is
one line on stderr naming the file and frame, exit status 2, and nothing is
written. ``profiles`` writes the CSV and its sidecar JSON only once
everything is computed, each atomically.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drumflow_base.cli import run_cli
from drumflow_base.io import check_output_path
from postproc.dumps import READERS, expand_dump_paths, read_dumps, scan_dumps
from postproc.errors import GeometryError, SettingsError
from postproc.geometry import AXES, STANDARD_GRAVITY_SI, DrumGeometry
from postproc.kernels import KERNELS
from postproc.profiles import ROTATION_FITS, SURFACE_REFERENCES, ProfileSettings, coarse_grain

GEOMETRY_FLAGS = ("diameter", "center", "axis", "thickness", "gravity", "drum_radius", "omega", "timestep", "gravity_magnitude")


def _numbers(count: int):
    def parse(text: str):
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {count} comma-separated numbers") from None
        if len(values) != count:
            raise argparse.ArgumentTypeError(f"{text!r} must be {count} comma-separated numbers")
        return values

    return parse


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def _add_geometry(parser: argparse.ArgumentParser) -> None:
    geo = parser.add_argument_group("geometry (a drumflow scene, or flags in SI for dumps made elsewhere)")
    geo.add_argument("--scene", type=Path, help="RUNDIR/scene.json (or RUNDIR) of a drumflow run")
    geo.add_argument("--diameter", type=_positive, help="grain diameter d in m (default: twice the median radius)")
    geo.add_argument("--center", type=_numbers(2), help="X,Y: the drum axis point across the axis, m (default 0,0)")
    geo.add_argument("--axis", choices=sorted(AXES), help="drum axis (default z)")
    geo.add_argument("--thickness", type=_positive, help="drum thickness W along the axis, m (default: from the grains)")
    geo.add_argument("--gravity", type=_numbers(3), help="GX,GY,GZ: direction of gravity (default 0,-1,0)")
    geo.add_argument("--gravity-magnitude", type=_positive, help=f"g in m/s^2 (default {STANDARD_GRAVITY_SI})")
    geo.add_argument("--drum-radius", type=_positive, help="drum radius H in m (default: from the grains)")
    geo.add_argument("--omega", type=float, help="nominal drum rotation rate in rad/s, + counter-clockwise about +axis")
    geo.add_argument("--timestep", type=_positive, help="DEM time step in s (times are step x timestep)")
    geo.add_argument("--columns", help="comma-separated columns of old-layout binary dumps (default: drumflow's)")
    geo.add_argument("--reader", choices=READERS, default="auto", help="dump reader (default: binary for .bin, else mdanalysis)")


def _add_settings(parser: argparse.ArgumentParser) -> None:
    st = parser.add_argument_group("coarse-graining (lengths in grain diameters)")
    st.add_argument("--strip-half-width", type=_positive, default=3.0, help="a: sample |x| <= a about the centre (default 3)")
    st.add_argument("--kernel", choices=KERNELS, default="heaviside", help="depth kernel (default heaviside)")
    st.add_argument("--kernel-width", type=_positive, default=0.5, help="bin width or Gaussian sigma (default 0.5)")
    st.add_argument("--spacing", type=_positive, help="spacing of the output depths (default: the kernel width)")
    st.add_argument("--deep-depth", type=_positive, help="grains deeper than this fix the bed rotation (default: half the bed depth)")
    st.add_argument("--wall-clearance", type=float, default=1.5, help="leave grains this close to the wall out of the rotation fit (default 1.5)")
    st.add_argument("--rotation-fit", choices=ROTATION_FITS, default="torque",
                    help="bed rotation from both in-plane velocity components (default), or only those normal to the surface (immune to creep)")
    st.add_argument("--fit-half-length", type=_positive, help="half-length of surface fitted for theta (default: half the drum radius)")
    st.add_argument("--column-width", type=_positive, default=2.0, help="width of the surface-finding columns (default 2)")
    st.add_argument("--surface-reference", choices=SURFACE_REFERENCES, default="frame", help="z from each frame's surface (default) or the window's mean surface")
    st.add_argument("--z-top", type=float, default=2.0, help="highest depth above the surface in the output (default 2)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m postproc``."""
    parser = argparse.ArgumentParser(
        prog="python -m postproc",
        description="Depth profiles (velocity, volume fraction, granular temperature) at the centre of a rotating drum, from LIGGGHTS/LAMMPS dumps.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    prof = sub.add_parser("profiles", help="coarse-grained depth profiles to CSV + JSON sidecar")
    prof.add_argument("dumps", nargs="+", type=Path, help="dump files or directories of them")
    prof.add_argument("-o", "--output", type=Path, required=True, help="PROFILES.csv (the sidecar is PROFILES.json)")
    _add_geometry(prof)
    _add_settings(prof)
    win = prof.add_argument_group("averaging window (default: automatic, MSER-5 on kinetic energy and theta)")
    win.add_argument("--start-frame", type=_non_negative_int, help="first frame to average (time order, from 0)")
    win.add_argument("--stop-frame", type=_non_negative_int, help="one past the last frame to average")
    win.add_argument("--blocks", type=int, help="number of blocks for the standard errors (default: from the autocorrelation time)")
    prof.add_argument("-q", "--quiet", action="store_true", help="no summary line")

    stress = sub.add_parser("stress", help="depth profiles with the contact stress of a drumflow run (output.contacts)")
    stress.add_argument("rundir", type=Path, help="a drumflow run folder with scene.json and dumps/ (contacts on)")
    stress.add_argument("-o", "--output", type=Path, required=True,
                        help="STRESS.csv: the profile's columns, then the stress columns (the sidecar is STRESS.json)")
    _add_settings(stress)
    stress.add_argument("--reader", choices=READERS, default="auto",
                        help="dump reader (default: binary for .bin, else mdanalysis)")
    stress.add_argument("-q", "--quiet", action="store_true", help="no summary line")

    snap = sub.add_parser("snapshot", help="a PNG of one frame: grains coloured by speed, surface and strip")
    snap.add_argument("dumps", nargs="+", type=Path, help="dump files or directories of them")
    snap.add_argument("-o", "--output", type=Path, required=True, help="PICTURE.png")
    snap.add_argument("--frame", type=int, default=-1, help="which frame, in time order (default -1: the last)")
    _add_geometry(snap)
    _add_settings(snap)
    return parser


def _geometry(args, headers) -> DrumGeometry:
    given = [name for name in GEOMETRY_FLAGS if getattr(args, name, None) is not None]
    columns = tuple(c.strip() for c in args.columns.split(",")) if args.columns else None
    if args.scene is not None:
        if given:
            flags = ", ".join("--" + name.replace("_", "-") for name in given)
            msg = f"{flags}: give the geometry either by --scene or by flags, not both"
            raise GeometryError(msg)
        geometry = DrumGeometry.from_scene(args.scene)
        if columns:
            geometry = DrumGeometry(**{**_fields(geometry), "dump_columns": columns})
        return geometry
    diameter = args.diameter
    source = "flags"
    if diameter is None:
        first = next(read_dumps([headers[0].path], reader=_fast_reader(headers), columns=columns, headers=[headers[0]]))
        diameter = float(2.0 * np.median(first.radii_si))
        source = "flags; grain diameter from the dump's radii"
    geometry = DrumGeometry.from_flags(
        diameter,
        center_si=args.center or (0.0, 0.0),
        axis=args.axis or "z",
        gravity_direction=args.gravity or (0.0, -1.0, 0.0),
        thickness_si=args.thickness,
        drum_radius_si=args.drum_radius,
        omega_si=args.omega,
        timestep_si=args.timestep,
        gravity_si=args.gravity_magnitude or STANDARD_GRAVITY_SI,
        dump_columns=columns,
    )
    return DrumGeometry(**{**_fields(geometry), "source": source})


def _fields(geometry: DrumGeometry) -> dict:
    from dataclasses import fields

    return {f.name: getattr(geometry, f.name) for f in fields(geometry) if f.init}


def _fast_reader(headers) -> str:
    return "binary" if headers[0].kind == "binary" else "pandas"


def _settings(args) -> ProfileSettings:
    return ProfileSettings(
        strip_half_width=args.strip_half_width,
        kernel=args.kernel,
        kernel_width=args.kernel_width,
        spacing=args.spacing,
        deep_depth=args.deep_depth,
        wall_clearance=args.wall_clearance,
        rotation_fit=args.rotation_fit,
        fit_half_length=args.fit_half_length,
        column_width=args.column_width,
        surface_reference=args.surface_reference,
        z_top=args.z_top,
        start_frame=getattr(args, "start_frame", None),
        stop_frame=getattr(args, "stop_frame", None),
        n_blocks=getattr(args, "blocks", None),
    )


def _headers(args):
    prefer = {"mdanalysis": "text", "pandas": "text", "binary": "binary"}.get(args.reader)
    files = expand_dump_paths(args.dumps, prefer=prefer)
    columns = tuple(c.strip() for c in args.columns.split(",")) if args.columns else None
    if columns is None and args.scene is not None and any(f.suffix == ".bin" for f in files):
        columns = DrumGeometry.from_scene(args.scene).dump_columns
    return files, scan_dumps(files, columns)


def _check_csv_and_sidecar(out: Path) -> None:
    """Refuse `out` before any work unless it is a writable CSV path whose sidecar .json can sit beside it."""
    if out.suffix.lower() == ".json":
        msg = f"-o {out}: give the CSV path; the sidecar .json is written beside it"
        raise SettingsError(msg)
    check_output_path(out)
    check_output_path(out.with_suffix(".json"))


def _profiles(args) -> int:
    out = args.output
    _check_csv_and_sidecar(out)
    settings = _settings(args)
    files, headers = _headers(args)
    geometry = _geometry(args, headers)
    kinds = {h.kind for h in headers}
    reader = args.reader if args.reader != "auto" else ("binary" if kinds == {"binary"} else "mdanalysis")
    frames = read_dumps(files, reader=reader, columns=geometry.dump_columns, headers=headers)
    provenance = {
        "reader": reader,
        "dump_files": len(files),
        "dump_first": str(headers[0].path),
        "dump_last": str(headers[-1].path),
        "atoms": headers[0].natoms,
    }
    total = len(headers)
    marks = {max(1, round(total * f / 4)) for f in (1, 2, 3)}

    show = not args.quiet and sys.stderr.isatty()  # on a terminal only: a failure stays one line in logs

    def progress(done: int) -> None:
        if show and done in marks:
            print(f"postproc: {done}/{total} frames read ({100 * done // total}%)", file=sys.stderr, flush=True)

    profile = coarse_grain(frames, geometry, settings, provenance=provenance, progress=progress)
    csv_path, json_path = profile.write(out)
    if not args.quiet:
        md = profile.metadata
        print(
            f"wrote {csv_path} ({profile.z.size} rows) and {json_path.name}: "
            f"theta = {md['theta_deg']:.2f} +- {md['theta_err_deg']:.2f} deg, "
            f"frames {md['window']['start_frame']}-{md['window']['stop_frame'] - 1} of {md['frames_total']} "
            f"({md['window']['n_blocks']} blocks), bed omega = {md['bed_omega']:.5g} sqrt(g/d), "
            f"noise floor = {md['noise_floor']:.2g} sqrt(g d)"
            + ("" if md["steady"] else f"; NOT STEADY: {md['steady_reason']}")
        )
    return 0


def _stress(args) -> int:
    from postproc.stress import coarse_grain_run_stress, write_stress_profile

    out = args.output
    _check_csv_and_sidecar(out)
    scene = args.rundir / "scene.json"
    if not scene.is_file() or not (args.rundir / "dumps").is_dir():
        msg = f"{args.rundir}: not a drumflow run folder (it needs scene.json and dumps/)"
        raise SettingsError(msg)
    profile, stress = coarse_grain_run_stress(scene, args.rundir / "dumps", _settings(args), reader=args.reader)
    csv_path, json_path = write_stress_profile(profile, stress, out)
    if not args.quiet:
        print(f"wrote {csv_path} ({profile.z.size} rows) and {json_path.name}: theta = {profile.theta_deg:.2f} deg,"
              f" {stress.metadata['frames_used']} contact frames, momentum balance"
              f" {stress.metadata['momentum_balance']}")
    return 0


def _snapshot(args) -> int:
    from postproc.snapshot import plot_snapshot

    check_output_path(args.output)
    settings = _settings(args)
    files, headers = _headers(args)
    geometry = _geometry(args, headers)
    try:
        header = headers[args.frame]
    except IndexError:
        msg = f"--frame {args.frame}: the dumps hold {len(headers)} frames"
        raise SettingsError(msg) from None
    reader = args.reader if args.reader != "auto" else _fast_reader(headers)
    if reader == "mdanalysis":
        reader = "pandas"  # one frame: the same values, without building a Universe
    frame = next(read_dumps([header.path], reader=reader, columns=geometry.dump_columns, headers=[header]))
    info = plot_snapshot(frame, geometry, args.output, settings)
    print(f"wrote {args.output}: {info['frame']}, theta = {info['theta_deg']:.1f} deg")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point without the error contract (see :func:`cli`)."""
    args = build_parser().parse_args(argv)
    if args.command == "profiles":
        return _profiles(args)
    if args.command == "stress":
        return _stress(args)
    return _snapshot(args)


def cli(argv: Sequence[str] | None = None) -> int:
    """``python -m postproc``: a project error becomes one line on stderr and exit status 2."""
    return run_cli(main, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(cli())
