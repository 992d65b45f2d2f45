"""``python -m dem_cases``: validate scenes, render decks and run them in LIGGGHTS.

Commands
--------
check SCENE.yaml [--json]
    Validate a scene and print its particle count, time step and steps, the
    flow regime it is predicted to fall in (with the numbers that decide it),
    its estimated cost in core-hours, a warning for each reason the
    Bonamy-Mills model will not describe it (:mod:`dem_cases.regimes`), the
    claims it cannot test at its predicted R/lambda (the finite-lambda R of
    :mod:`dem_cases.domain`) and the Omega or H that would bring it to
    R/lambda >= 3; with ``--json``, the same as one JSON document instead.
render SCENE.yaml -o RUNDIR
    Write the LIGGGHTS decks, meshes and ``scene.json`` into RUNDIR.
advise SCENE.yaml --tolerance T [--quantities gamma0,theta,decay_length] [--table CSV] [--strict] [--json]
    The cheapest settings whose measured shifts (``benchmarks/results/tradeoff.csv``)
    stay within the tolerance for the quantities named, and the speed-up
    against the scene as given (:mod:`dem_cases.advisor`). It says where
    the scene lies outside what was measured; with ``--strict`` it refuses
    such a scene; with ``--json`` it prints the advice as one JSON document
    instead of the text.
run RUNDIR [--np N] [--force] [--fresh] [--workdir DIR] [--from-fill FILLDIR | --from-case PARENTDIR]
    Run (or resume) the case and write ``diagnostics.json``; with
    ``--workdir``, copy the rendered case to DIR and run it there; with
    ``--from-fill``, start it from the finished fill in FILLDIR, which must
    have the case's fill key (:func:`dem_cases.fills.branch_from_fill`; a
    case already past its fill is left to resume on its own); with
    ``--from-case``, start it from the flowing bed of the finished case in
    PARENTDIR, the same grains and drum at another rate
    (:func:`dem_cases.branches.branch_from_case`, a branched transient).
fill RUNDIR [--np N] [--force]
    Run only the fill of a rendered case, at rest up to its restart, and
    write ``fill.json`` (:func:`dem_cases.fills.run_fill`): the cases with
    its fill key can then start from it with ``run --from-fill``.
"""

import argparse
import contextlib
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from dem_cases.advisor import DEFAULT_QUANTITIES, TABLE, AdviceError, advise
from dem_cases.branches import branch_from_case
from dem_cases.deck import DUMP_PATTERN, render_deck, stage_run_folder
from dem_cases.fills import branch_from_fill, run_fill
from dem_cases.regimes import estimate_cost, predict_regime
from dem_cases.runner import run_case, run_lock
from dem_cases.schedule import plan_schedule
from dem_cases.spec import load_scene
from drumflow_base.cli import ArgumentParser, run_cli


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return value


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(prog="python -m dem_cases", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)

    check = commands.add_parser("check", help="validate a scene file")
    check.add_argument("scene", type=Path, help="scene YAML file")
    check.add_argument("--json", action="store_true", help="print the summary as one JSON document, not the text")

    render = commands.add_parser("render", help="render a scene into a run folder")
    render.add_argument("scene", type=Path, help="scene YAML file")
    render.add_argument("-o", "--output", type=Path, required=True, metavar="RUNDIR",
                        help="run folder to write")
    render.add_argument("--dump-format", choices=sorted(DUMP_PATTERN), default="text",
                        help="text dumps (MDAnalysis) or binary ones (fast numpy path); default text")

    advise_ = commands.add_parser("advise", help="the cheapest settings within a tolerance, from the measured table")
    advise_.add_argument("scene", type=Path, help="scene YAML file")
    advise_.add_argument("--tolerance", type=float, required=True,
                         help="largest relative shift allowed on each quantity (0.05: 5%%)")
    advise_.add_argument("--quantities", default=",".join(DEFAULT_QUANTITIES),
                         help="comma-separated: gamma0, lam, theta, decay_length (default %(default)s)")
    advise_.add_argument("--table", type=Path, default=TABLE, help="the tradeoff table (default: the measured one)")
    advise_.add_argument("--strict", action="store_true",
                         help="refuse a scene that differs from the drum the table was measured on")
    advise_.add_argument("--json", action="store_true", help="print the advice as one JSON document, not the text")

    run = commands.add_parser("run", help="run or resume a rendered case in LIGGGHTS")
    run.add_argument("rundir", type=Path, help="run folder made by 'render'")
    run.add_argument("--np", type=_positive_int, default=1, metavar="N",
                     help="MPI processes (mpirun -np N); default 1")
    run.add_argument("--force", action="store_true",
                     help="run even if the time step exceeds the Rayleigh or Hertz bound")
    run.add_argument("--fresh", action="store_true",
                     help="start from step 0, discarding restarts and a finished run")
    run.add_argument("--workdir", type=Path, metavar="DIR",
                     help="run in DIR, a copy of RUNDIR (kept if it already holds the same deck)")
    run.add_argument("--from-fill", type=Path, metavar="FILLDIR",
                     help="start from the finished fill in FILLDIR (made by 'fill'; the same fill key)")
    run.add_argument("--from-case", type=Path, metavar="PARENTDIR",
                     help="start from the flowing bed of the finished case in PARENTDIR (the same grains and drum)")

    fill = commands.add_parser("fill", help="run only the fill of a rendered case, to share it")
    fill.add_argument("rundir", type=Path, help="run folder made by 'render'")
    fill.add_argument("--np", type=_positive_int, default=1, metavar="N",
                      help="MPI processes (mpirun -np N); default 1")
    fill.add_argument("--force", action="store_true",
                      help="run even if the time step exceeds the Rayleigh or Hertz bound")
    return parser


def _numbers_line(numbers: dict) -> str:
    n = numbers
    return (f"Omega = {n['omega']:.3g} (avalanching below {n['avalanching_omega']:.2g} at this H);"
            f" Froude number Omega^2 H = {n['froude']:.3g}; the drum turns {n['revolutions']:.3g} revolutions"
            f" ({n['rotation_before_average_rad']:.3g} rad before averaging, {n['rotation_averaged_rad']:.3g} rad"
            f" averaged); {n['grains_across_drum']:g} grains across the drum, a bed {n['bed_depth']:.3g} d deep at"
            f" the centre, a gap of {n['layers_across_gap']:g} d; {_layer_text(n)}; time step"
            f" {n['timestep_fraction_rayleigh']:.3g} of the Rayleigh time, {n['timestep_fraction_hertz']:.3g} of"
            " the Hertz time")


def _layer_text(n: dict) -> str:
    R, R_17 = n["flowing_layer_thickness"], n["flowing_layer_thickness_eq17"]
    if R is None:
        return "no flowing layer thinner than the drum (Eq. 17's R_17 >= H)"
    finite = f"R^2 + lambda R + lambda^2/2 = R_17^2, R_17 = {R_17:.3g} d by Eq. 17"
    if R == 0.0:
        return f"R = 0 ({finite}: the creep alone carries the flux)"
    return f"R = {R:.3g} d ({finite}; H/R = {n['radius_over_layer']:.3g}, R/lambda = {n['layer_over_lambda']:.3g})"


def _domain_lines(domain: dict) -> list[str]:
    """What the scene cannot test at its R/lambda and H/R, and the Omega or H that would bring it to R/lambda >= 3."""
    outside = domain["claims_outside_domain"]
    if not outside:
        return []
    by_reason: dict[str, list[str]] = {}
    for claim, why in domain["claims_outside_domain_why"].items():
        by_reason.setdefault(why, []).append(claim)
    lines = [f"domain: this case cannot test {', '.join(claims)}: {why}" for why, claims in by_reason.items()]
    if "R_scaling" not in outside:
        lines.append(f"domain: R_scaling is judged at any R/lambda with the finite-lambda R (H/R ="
                     f" {domain['H_over_R']:.3g} >= {domain['H_over_R_min']:g})")
    ratio, least = domain["R_over_lambda"], domain["R_over_lambda_min"]
    if ratio is None or ratio < least:
        lines.append(f"domain: to reach R/lambda >= {least:g}: {domain['domain_omega_min_reason']};"
                     f" {domain['domain_H_min_reason']}")
    return lines


def check_scene(path: Path, stream=None, *, as_json: bool = False) -> dict:
    """Validate a scene and print its steps, predicted regime, cost, warnings and the claims it cannot test.

    Parameters
    ----------
    path : path-like
        The scene file.
    stream : file, optional
        Where to print (default stdout).
    as_json : bool
        Print the summary as one JSON document instead of the text.

    Returns
    -------
    dict
        The summary: ``particle_count``, ``timestep_si``, ``steps``, ``regime``
        (:meth:`dem_cases.regimes.Prediction.to_dict`, with ``numbers`` and
        ``domain``: ``claims_outside_domain``, ``domain_omega_min``,
        ``domain_H_min``, ...), ``cost`` and, for an error target, ``average``.

    Raises
    ------
    SceneError
        If the scene does not validate or cannot run (one line, via the CLI).
    """
    stream = stream or sys.stdout
    scene = load_scene(path)
    schedule = plan_schedule(scene)
    prediction = predict_regime(scene, schedule)
    cost = estimate_cost(scene, schedule)
    summary = {
        "particle_count": schedule.insertion.particle_count,
        "timestep_si": schedule.timestep_si,
        "steps": {"fill": schedule.fill, "transient": schedule.transient,
                  "average": schedule.average, "total": schedule.total},
        "regime": prediction.to_dict(),
        "cost": {"core_hours": cost.core_hours, "core_seconds": cost.core_seconds,
                 "particle_steps": cost.particle_steps,
                 "particle_steps_per_core_second": cost.particle_steps_per_core_second},
    }
    lines = [
        f"{path}: valid scene",
        f"regime: {prediction.regime} ({prediction.reason})",
        f"numbers: {_numbers_line(prediction.numbers)}",
        f"cost: {cost.describe()}",
    ]
    average = scene.phases.average
    if average.stops_early:
        asked = ", ".join(f"{name} <= {100 * value:g}%" for name, value in average.until_error.items())
        every = schedule.check_every * schedule.timestep_si
        lines.append(f"averaging: until the profile is steady with {asked} (relative standard errors), checked every"
                     f" {every:.3g} s, for at most {schedule.average * schedule.timestep_si:.3g} s: the cost above is"
                     " the most it takes (the workflow checks; python -m dem_cases run alone averages for the most)")
        summary["average"] = {"until_error": dict(average.until_error), "check_every_steps": schedule.check_every,
                              "max_steps": schedule.average}
    lines += [f"warning: {text}" for text in prediction.warnings]
    lines += _domain_lines(prediction.domain)
    domain = prediction.domain
    if prediction.model_applies:
        lines.append(f"model: the Bonamy-Mills model applies (a steady rolling flow, flat at the centre, R/lambda ="
                     f" {domain['R_over_lambda']:.3g} and H/R = {domain['H_over_R']:.3g}): every claim can be tested")
    elif not prediction.warnings:
        lines.append(f"model: a steady rolling flow, flat at the centre, but outside the model's domain for"
                     f" {len(domain['claims_outside_domain'])} of its claims (domain: above)")
    if as_json:
        print(json.dumps(summary, indent=2), file=stream)
    else:
        print("\n".join(lines), file=stream)
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "from_fill", None) is not None and args.fresh:
        parser.error("--fresh starts from step 0 and --from-fill from the fill's restart; give one of them")
    if getattr(args, "from_case", None) is not None and (args.fresh or args.from_fill is not None):
        parser.error("--from-case starts from another case's restart; give it without --fresh and --from-fill")
    if args.command == "check":
        check_scene(args.scene, as_json=args.json)
    elif args.command == "advise":
        scene = load_scene(args.scene)
        quantities = [q.strip() for q in args.quantities.split(",") if q.strip()]
        advice = advise(scene, args.tolerance, quantities, table=args.table)
        if args.strict and advice.extrapolated:
            raise AdviceError(f"{args.scene}: outside what the table measured ({advice.differences[0]});"
                              " drop --strict to be advised anyway")
        if args.json:
            print(json.dumps(advice.to_dict(), indent=2))
        else:
            print("\n".join([f"{args.scene}: advice from {args.table}", *advice.lines()]))
    elif args.command == "render":
        scene = load_scene(args.scene)
        path = render_deck(scene, args.output, dump_format=args.dump_format)
        print(f"rendered {args.scene} into {args.output} ({path.name})")
    elif args.command == "run":
        # Lock the folder to run in before staging into it: staging clears another deck's run state,
        # and branching from a fill replaces its logs and restarts.
        if args.workdir is not None:
            staging = run_lock(args.workdir, create=True)
        elif args.from_fill is not None or args.from_case is not None:
            staging = run_lock(args.rundir)
        else:
            staging = contextlib.nullcontext()
        with staging:
            if args.workdir is not None:
                args.rundir = stage_run_folder(args.rundir, args.workdir)
            if args.from_fill is not None:
                branch_from_fill(args.from_fill, args.rundir, progress_stream=sys.stderr)
            if args.from_case is not None:
                branch_from_case(args.from_case, args.rundir, nprocs=args.np, progress_stream=sys.stderr)
            diagnostics = run_case(args.rundir, nprocs=args.np, force=args.force, fresh=args.fresh)
        print(
            f"{args.rundir}: {diagnostics['steps_done']} steps, {diagnostics['atoms']} grains,"
            f" wall slip {diagnostics['wall_slip_ratio']:.3f}, fill {diagnostics['fill_fraction']:.3f}"
            f" (requested {diagnostics['fill_fraction_requested']}),"
            f" theta {diagnostics['theta_deg']:.1f} deg;"
            f" dumps in {args.rundir / 'dumps'}, diagnostics in {args.rundir / 'diagnostics.json'}"
        )
    elif args.command == "fill":
        record = run_fill(args.rundir, nprocs=args.np, force=args.force)
        print(
            f"{args.rundir}: filled to step {record['step']}, {record['atoms']} grains,"
            f" fill {record['fill_fraction_settled']:.3f} (requested {record['fill_fraction_requested']}),"
            f" {record['cpu_time_s']:.1f} CPU s; fill key {record['fill_key']}, marker in {args.rundir / 'fill.json'}"
        )
    return 0


def entry() -> None:
    sys.exit(run_cli(main))
