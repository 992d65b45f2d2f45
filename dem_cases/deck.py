r"""Render a scene into a LIGGGHTS run folder.

A run folder holds:

``in.drum``
    The deck of a fresh run: box, fill at rest, then the rotating phases.
``in.resume``
    The deck that continues a killed run from a restart file; the runner
    passes the file as ``-var restart_file``.
``physics.lmp``, ``rotate.lmp``
    The parts both decks share: materials, contact model, gravity,
    integration and diagnostics; the turning walls, dumps and restarts.
``meshes/*.stl``
    The end plates, when the end walls turn with the drum.
``scene.json``
    The resolved scene and the derived SI values (see :func:`derive`).

Only the physics a scene asks for is written: no rolling-friction model
unless ``friction.rolling`` is set, no characteristic velocity unless
``grains.contact_model`` is hooke, no end-wall fixes for periodic end
walls, and dumps hold only the columns the post-processing reads.

With ``output.contacts`` the run also dumps its contact lists over the
averaging phase (:data:`CONTACT_DUMPS`, ``docs/stress.md``): every
grain-grain contact through ``compute pair/gran/local`` and, with rotating
end walls, every end-wall contact through ``compute wall/gran/local``.
LIGGGHTS 3.8 accepts these computes only before the first ``run`` or
straight after ``read_restart``, and refuses to unfix a wall that one
watches, so the fresh deck then continues from its own restart file after
the fill, exactly as a resumed run does. Without the option the decks are
unchanged.

Conventions of the decks: SI units; the drum axis is z through the origin;
the drum spans 0 <= z <= W d; gravity is along -y; the drum turns
counter-clockwise about +z at ``omega``; atom type 1 is the grains, 2 the
drum wall and 3 the end walls.
"""

import hashlib
import json
import math
import shutil
import subprocess
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import drumflow_base
from dem_cases import physics
from dem_cases.physics import END_WALL_CLEARANCE
from dem_cases.errors import RenderError
from dem_cases.schedule import Schedule, plan_schedule
from dem_cases.spec import Scene
from drumflow_base.io import atomic_open, write_json

DUMP_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")
"""Per-atom columns of every dump: what ``postproc`` reads, and nothing more."""

THERMO_COLUMNS = ("step", "atoms", "ke", "bed_x", "bed_y", "wall_slip")
"""Thermo columns the runner parses: progress, lost atoms, kinetic energy and the diagnostics."""

BOX_MARGIN = 0.5
"""Gap (d) between the drum wall and the box, and beyond the end walls."""

DUMP_PATTERN = {"text": "dumps/drum.*.lammpsdump", "binary": "dumps/drum.*.bin"}


@dataclass(frozen=True)
class ContactDump:
    """One contact list the run dumps with ``output.contacts``.

    Attributes
    ----------
    compute : str
        The LIGGGHTS compute style.
    keywords : tuple of str
        Its output keywords, in the order LIGGGHTS writes them (fixed by
        LIGGGHTS whatever the order asked).
    columns : tuple of str
        The names of the values each line holds, in file order (SI).
    pattern : str
        The files, relative to the run folder; ``*`` is the step, padded to
        10 digits. Their suffix is not one the atom-dump readers take.
    """

    compute: str
    keywords: tuple[str, ...]
    columns: tuple[str, ...]
    pattern: str

    def to_dict(self) -> dict:
        """Plain data for ``scene.json``."""
        return {"compute": self.compute, "keywords": list(self.keywords), "columns": list(self.columns),
                "pattern": self.pattern}


CONTACT_DUMPS = {
    "pair": ContactDump(
        compute="pair/gran/local",
        keywords=("pos", "id", "force", "contactPoint"),
        columns=("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz",
                 "contact_x", "contact_y", "contact_z"),
        pattern="dumps/pair_contacts.*.local",
    ),
    "wall": ContactDump(
        compute="wall/gran/local",
        keywords=("pos", "id", "force"),
        columns=("contact_x", "contact_y", "contact_z", "x", "y", "z", "mesh", "triangle", "id", "fx", "fy", "fz"),
        pattern="dumps/wall_contacts.*.local",
    ),
}
"""The contact lists of ``output.contacts`` (measured on LIGGGHTS 3.8, ``docs/stress.md``).

``pair``: the positions of grains 1 and 2, their ids and a flag that is 1
across a periodic boundary, the contact force on grain 1 (from grain 2)
and the contact point. ``wall``: the contact point on the wall, the
grain's position, the mesh (0 for ``end_lo``, 1 for ``end_hi``), triangle
and grain ids, and the force of the wall on the grain.
"""


@lru_cache(maxsize=1)
def liggghts_version() -> str:
    """The version banner of the ``liggghts`` on PATH, or ``"unknown"``."""
    exe = shutil.which("liggghts")
    if exe is None:
        return "unknown"
    try:
        out = subprocess.run([exe, "-in", "/dev/null", "-log", "none"], capture_output=True,
                             text=True, timeout=30, check=False).stdout
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    first = out.splitlines()[0] if out else ""
    return first.removeprefix("LIGGGHTS (").split(",")[0].removeprefix("Version ").strip() or "unknown"


def fill_key(scene: Scene, schedule: Schedule | None = None) -> str:
    """The key of a scene's fill: equal keys fill the drum alike.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    schedule : Schedule, optional
        Its :func:`~dem_cases.schedule.plan_schedule`, when the caller has it.

    Returns
    -------
    str
        16 hex digits of the SHA-256 of the fields that decide the state at
        the end of the fill (see :mod:`dem_cases.fills`).

    Examples
    --------
    >>> from dem_cases.spec import SCENES_DIR, load_scene
    >>> scene = load_scene(SCENES_DIR / "smoke.yaml")
    >>> faster = scene.model_copy(update={"drum": scene.drum.model_copy(update={"omega": 0.04})})
    >>> fill_key(scene) == fill_key(faster)
    True
    """
    schedule = schedule or plan_schedule(scene)
    drum = scene.drum
    grains = scene.grains.model_dump(mode="json")
    fields = {
        "drum": {"radius": drum.radius, "thickness": drum.thickness, "fill_fraction": drum.fill_fraction,
                 "end_walls": drum.end_walls},
        "grains": grains,
        "friction": scene.friction.model_dump(mode="json"),
        "timestep_fraction": scene.numerics.timestep_fraction,
        "packing_fraction": scene.packing_fraction,
        "phases_fill": scene.phases.fill.model_dump(mode="json"),
        "seed": scene.seed,
        "fill_steps": schedule.fill,
        "liggghts_version": liggghts_version(),
        "drumflow_version": drumflow_base.__version__,
    }
    if scene.grains.contact_model == "hooke":
        # Hooke's stiffness is Hertz's at the impact speed, which the wall speed can set.
        fields["characteristic_velocity_si"] = scene.impact_speed_si
    if scene.numerics.neighbor_skin is not None:
        # The skin changes when lists are rebuilt, so the fill's round-off: a fill
        # at another skin is another realisation. Absent, the keys stay as they were.
        fields["neighbor_skin"] = scene.numerics.neighbor_skin
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _prime_at_least(n: int) -> int:
    def is_prime(k: int) -> bool:
        return k > 1 and all(k % p for p in range(2, math.isqrt(k) + 1))

    while not is_prime(n):
        n += 1
    return n


def liggghts_seeds(seed: int) -> tuple[int, int, int]:
    """Three distinct primes above 10000 from the scene seed, as LIGGGHTS' insertion requires.

    The seed is scattered over [10^4, 10^9] by a multiplicative hash, so that
    nearby seeds do not land in the same gap between primes.
    """
    first = _prime_at_least(10_007 + (seed * 2_654_435_761) % 999_000_000)
    second = _prime_at_least(first + 1)
    return first, second, _prime_at_least(second + 1)


def _fmt(value: float) -> str:
    return f"{value:.10g}"


class _Geometry:
    """SI lengths of a scene's drum."""

    def __init__(self, scene: Scene):
        d = scene.grains.diameter_m
        self.d = d
        self.radius = scene.drum.radius * d
        self.thickness = scene.drum.thickness * d
        self.periodic = scene.drum.end_walls == "periodic"
        half = self.radius + BOX_MARGIN * d
        z_margin = 0.0 if self.periodic else BOX_MARGIN * d
        self.box = (-half, half, -half, half, -z_margin, self.thickness + z_margin)
        self.omega = scene.drum.omega / physics.time_unit_si(d)


def _materials(scene: Scene) -> list[str]:
    g = scene.grains
    f = scene.friction
    n_types = 3
    per_type = lambda value: " ".join([_fmt(value)] * n_types)  # noqa: E731
    end = f.particle_end_wall if f.particle_end_wall is not None else 0.0
    # Only the grain rows matter: walls never touch walls.
    mu = [
        [f.particle_particle, f.particle_drum, end],
        [f.particle_drum, 0.0, 0.0],
        [end, 0.0, 0.0],
    ]
    lines = ["# Materials: type 1 grains, 2 drum wall, 3 end walls"]
    # LIGGGHTS 3.8 stops on a Young's modulus outside [5e6, 1e9] Pa in SI units
    # unless told the grains are meant to be that soft or that hard (measured).
    if g.youngs_modulus_pa < LIGGGHTS_SOFTEST_PA:
        lines.append("soft_particles yes")
    elif g.youngs_modulus_pa > LIGGGHTS_HARDEST_PA:
        lines.append("hard_particles yes")
    lines += [
        f"fix m_young all property/global youngsModulus peratomtype {per_type(g.youngs_modulus_pa)}",
        f"fix m_poisson all property/global poissonsRatio peratomtype {per_type(g.poisson_ratio)}",
        "fix m_restitution all property/global coefficientRestitution peratomtypepair 3 "
        + " ".join([_fmt(g.restitution)] * n_types**2),
        "fix m_friction all property/global coefficientFriction peratomtypepair 3 "
        + " ".join(_fmt(v) for row in mu for v in row),
    ]
    if g.contact_model == "hooke":
        # Hooke's spring is Hertz's stiffness at this speed: the contact time,
        # and so the time step bounds, are those of Hertz at the impact speed.
        lines.append(
            f"fix m_velocity all property/global characteristicVelocity scalar {_fmt(scene.impact_speed_si)}"
        )
    if f.rolling is not None:
        rolling = [[f.rolling if (i == 0 or j == 0) else 0.0 for j in range(3)] for i in range(3)]
        lines.append(
            "fix m_rolling all property/global coefficientRollingFriction peratomtypepair 3 "
            + " ".join(_fmt(v) for row in rolling for v in row)
        )
    return lines


LIGGGHTS_SOFTEST_PA = 5.0e6
"""The softest Young's modulus LIGGGHTS 3.8 takes in SI units without ``soft_particles yes``."""
LIGGGHTS_HARDEST_PA = 1.0e9
"""The hardest it takes without ``hard_particles yes``."""


def _contact_model(scene: Scene) -> str:
    model = f"model {scene.grains.contact_model or 'hertz'} tangential history"
    if scene.friction.rolling is not None:
        model += " rolling_friction cdt"
    return model


def _physics(scene: Scene, schedule: Schedule, geometry: _Geometry) -> str:
    times = scene.contact_times
    shell = geometry.radius - geometry.d
    wall_speed = geometry.omega * geometry.radius
    lines = [
        "# drumflow: physics shared by the fresh and the resumed run",
        "variable timestep_error index yes  # the runner passes no with --force",
        *_materials(scene),
        "",
        f"pair_style gran {_contact_model(scene)}",
        "pair_coeff * *",
        f"timestep {_fmt(schedule.timestep_si)}",
        f"fix gravity all gravity {_fmt(physics.GRAVITY_SI)} vector 0.0 -1.0 0.0",
        "fix integrate all nve/sphere",
    ]
    if scene.drum.end_walls == "frictionless":
        lines += [
            "",
            "# Frictionless end walls: static planes",
            f"fix end_lo all wall/gran {_contact_model(scene)} primitive type 3 zplane 0.0",
            f"fix end_hi all wall/gran {_contact_model(scene)} primitive type 3 zplane"
            f" {_fmt(geometry.thickness)}",
        ]
    lines += [
        "",
        "# Stop with an error if the step exceeds the Rayleigh or Hertz bound",
        f"fix timestep_check all check/timestep/gran {schedule.thermo_every}"
        f" {physics.RAYLEIGH_BOUND} {physics.HERTZ_BOUND} error ${{timestep_error}}"
        f" vmax {_fmt(times.impact_speed_si)}",
        "",
        "# Diagnostics: bed centroid (surface angle, fill) and slip of the grains",
        "# whose centres lie within 1 d of the drum wall",
        f"variable in_shell atom (x*x+y*y)>{_fmt(shell**2)}",
        "variable vt_shell atom v_in_shell*(x*vy-y*vx)/sqrt(x*x+y*y+1.0e-30)",
        "compute shell all reduce sum v_in_shell v_vt_shell",
        f"variable wall_slip equal c_shell[2]/(c_shell[1]+1.0e-30)/{_fmt(wall_speed)}",
        "variable bed_x equal xcm(all,x)",
        "variable bed_y equal xcm(all,y)",
        "thermo_style custom step atoms ke v_bed_x v_bed_y v_wall_slip",
        f"thermo {schedule.thermo_every}",
        "thermo_modify lost error norm no flush yes",
        "",
    ]
    return "\n".join(lines)


def _drum_wall(scene: Scene, geometry: _Geometry, turning: bool) -> list[str]:
    # On a primitive zcylinder LIGGGHTS 3.8 reads `shear x VALUE` as an angular
    # velocity in rad/s, counter-clockwise about +z (see docs/dem.md).
    spin = f" shear x {_fmt(geometry.omega)}" if turning else ""
    lines = [
        f"fix drum all wall/gran {_contact_model(scene)} primitive type 2 zcylinder"
        f" {_fmt(geometry.radius)} 0.0 0.0{spin}"
    ]
    if scene.drum.end_walls == "rotating":
        for name in ("end_lo", "end_hi"):
            velocity = (
                f" surface_ang_vel origin 0.0 0.0 0.0 axis 0.0 0.0 1.0 omega {_fmt(geometry.omega)}"
                if turning
                else ""
            )
            lines.append(f"fix {name} all mesh/surface file meshes/{name}.stl type 3{velocity}")
        lines.append(
            f"fix end_walls all wall/gran {_contact_model(scene)} mesh n_meshes 2 meshes end_lo end_hi"
        )
    return lines


def _unfix_drum_wall(scene: Scene) -> list[str]:
    lines = ["unfix drum"]
    if scene.drum.end_walls == "rotating":
        lines += ["unfix end_walls", "unfix end_lo", "unfix end_hi"]
    return lines


def _header(geometry: _Geometry, processors: str) -> list[str]:
    z_boundary = "p" if geometry.periodic else "f"
    return [
        "atom_style granular",
        "atom_modify map array",
        f"boundary f f {z_boundary}",
        "newton off",
        "communicate single vel yes",
        "units si",
        f"processors {processors}",
    ]


def _neighbor(scene: Scene, geometry: _Geometry) -> list[str]:
    return [f"neighbor {_fmt(scene.numerics.skin * geometry.d)} bin", "neigh_modify delay 0"]


def _processors(scene: Scene) -> str:
    # Split the domain along the longest axis across the bed: x for a thin
    # drum (y would leave the upper ranks empty), z for a long one.
    # `*` lets LIGGGHTS put every rank along that axis, however many there are.
    if scene.drum.thickness > 2.0 * scene.drum.radius:
        return "1 1 *"
    return "* 1 1"


def _fresh_deck(scene: Scene, schedule: Schedule, geometry: _Geometry) -> str:
    fill = schedule.insertion
    d = geometry.d
    seeds = liggghts_seeds(scene.seed)
    margin = 0.0 if geometry.periodic else END_WALL_CLEARANCE * d
    z_lo, z_hi = margin, geometry.thickness - margin
    radius = geometry.radius - d
    floor = fill.region_floor * d
    rate = fill.batch_size / (fill.every_steps * schedule.timestep_si)
    box = " ".join(_fmt(v) for v in geometry.box)
    lines = [
        "# drumflow: fresh run of a rotating drum (generated; edit the scene, not this file)",
        *_header(geometry, _processors(scene)),
        f"region domain block {box} units box",
        "create_box 3 domain",
        *_neighbor(scene, geometry),
        "include physics.lmp",
        "",
        "# Phase 1: fill the drum at rest, in batches, and let the bed settle",
        *_drum_wall(scene, geometry, turning=False),
        f"region fill_disc cylinder z 0.0 0.0 {_fmt(radius)} {_fmt(z_lo)} {_fmt(z_hi)} units box",
        f"region fill_top block {_fmt(-radius)} {_fmt(radius)} {_fmt(floor)} {_fmt(radius)}"
        f" {_fmt(z_lo)} {_fmt(z_hi)} units box",
        "region fill_zone intersect 2 fill_disc fill_top",
        f"fix grain_shape all particletemplate/sphere {seeds[0]} atom_type 1 density constant"
        f" {_fmt(scene.grains.density_kg_m3)} radius constant {_fmt(d / 2.0)}",
        f"fix grain_mix all particledistribution/discrete {seeds[1]} 1 grain_shape 1.0",
        f"fix fill all insert/rate/region seed {seeds[2]} distributiontemplate grain_mix"
        f" nparticles {fill.particle_count} particlerate {_fmt(rate)}"
        f" insert_every {fill.every_steps} overlapcheck yes all_in yes vel constant 0.0 0.0 0.0"
        " region fill_zone",
        f"run {schedule.fill}",
        "unfix fill",
        *_unfix_drum_wall(scene),
        f"write_restart restart/drum.{schedule.fill}.restart",
        "",
        *(_continue_from_own_restart(scene, schedule, geometry) if scene.writes_contacts else []),
        "include rotate.lmp",
        "",
    ]
    return "\n".join(lines)


def _continue_from_own_restart(scene: Scene, schedule: Schedule, geometry: _Geometry) -> list[str]:
    return [
        "# Contact lists: LIGGGHTS defines compute pair/gran/local and wall/gran/local only",
        "# before the first run or straight after read_restart, so go on from the restart",
        "clear",
        *_header(geometry, _processors(scene)),
        f"read_restart restart/drum.{schedule.fill}.restart",
        *_neighbor(scene, geometry),
        "include physics.lmp",
        "",
    ]


def _contact_computes(scene: Scene) -> list[str]:
    lines = ["# Contact lists (output.contacts): the computes, before the first run"]
    for kind in _contact_kinds(scene):
        dump = CONTACT_DUMPS[kind]
        lines.append(f"compute {kind}_contacts all {dump.compute} {' '.join(dump.keywords)}")
    return lines


def _contact_dumps(scene: Scene, schedule: Schedule) -> list[str]:
    start = schedule.fill + schedule.transient
    lines = [
        "# ... and their dumps over the averaging phase, from the first averaging step",
        "variable rotate_step equal step",
        f'if "${{rotate_step}} < {start}" then "run {start} upto"',
    ]
    for kind in _contact_kinds(scene):
        dump = CONTACT_DUMPS[kind]
        values = " ".join(f"c_{kind}_contacts[{k}]" for k in range(1, len(dump.columns) + 1))
        lines += [
            f"dump {kind}_contact_dump all local {schedule.dump_every} {dump.pattern} {values}",
            f"dump_modify {kind}_contact_dump pad 10",
        ]
    return lines


def _contact_kinds(scene: Scene) -> tuple[str, ...]:
    """The contact lists a scene's run can dump: walls only when they are meshes (rotating end walls)."""
    return ("pair", "wall") if scene.drum.end_walls == "rotating" else ("pair",)


def _resume_deck(scene: Scene, geometry: _Geometry) -> str:
    lines = [
        "# drumflow: continue a killed run from ${restart_file} (generated)",
        *_header(geometry, _processors(scene)),
        "read_restart ${restart_file}",
        *_neighbor(scene, geometry),
        "include physics.lmp",
        "include rotate.lmp",
        "",
    ]
    return "\n".join(lines)


def _rotate(scene: Scene, schedule: Schedule, geometry: _Geometry, dump_format: str) -> str:
    contacts = scene.writes_contacts
    lines = [
        "# drumflow: phases 2 and 3, the drum turns; dumps from the first turning step",
        *_drum_wall(scene, geometry, turning=True),
        *(_contact_computes(scene) if contacts else []),
        f"dump frames all custom {schedule.dump_every} {DUMP_PATTERN[dump_format]} "
        + " ".join(DUMP_COLUMNS),
        "dump_modify frames sort id pad 10",
        f"restart {schedule.restart_every} restart/drum.*.restart",
        *(_contact_dumps(scene, schedule) if contacts else []),
        f"run {schedule.total} upto",
        "",
    ]
    return "\n".join(lines)


def _plate_stl(name: str, half: float, z: float) -> str:
    corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
    facets = []
    for a, b, c in ((0, 1, 2), (0, 2, 3)):
        vertices = "\n".join(
            f"      vertex {_fmt(corners[i][0])} {_fmt(corners[i][1])} {_fmt(z)}" for i in (a, b, c)
        )
        facets.append(f"  facet normal 0 0 1\n    outer loop\n{vertices}\n    endloop\n  endfacet")
    return f"solid {name}\n" + "\n".join(facets) + f"\nendsolid {name}\n"


def derive(scene: Scene, schedule: Schedule, dump_format: str = "text") -> dict:
    """The SI and step values that the run, the post-processing and the report share.

    Returns
    -------
    dict
        Written as ``scene.json["derived"]``; its keys are documented in
        ``docs/dem.md``. With ``output.contacts`` it also holds
        ``contact_dumps``: ``start_step``, ``every_steps`` and, per list
        (``pair``, and ``wall`` with rotating end walls),
        :meth:`ContactDump.to_dict` (``docs/stress.md``). ``fill_key`` is
        :func:`fill_key`: cases with one key can share a fill.
        With ``phases.average.until_error`` it holds ``stop_check``: the
        relative errors asked for (``until_error``), the steps between
        checks (``every_steps``), the first check and the last step, where
        averaging ends if the errors are never met.
    """
    d = scene.grains.diameter_m
    times = scene.contact_times
    geometry = _Geometry(scene)
    derived = {
        "gravity_si": physics.GRAVITY_SI,
        "grain_diameter_si": d,
        "time_unit_si": physics.time_unit_si(d),
        "velocity_unit_si": physics.velocity_unit_si(d),
        "drum_radius": scene.drum.radius,
        "drum_radius_si": geometry.radius,
        "drum_thickness": scene.drum.thickness,
        "drum_thickness_si": geometry.thickness,
        "drum_center_si": [0.0, 0.0, 0.0],
        "drum_axis": "z",
        "gravity_direction": [0.0, -1.0, 0.0],
        "box_si": list(geometry.box),
        "omega": scene.drum.omega,
        "omega_si": geometry.omega,
        "timestep_si": times.timestep_si,
        "timestep_fraction_rayleigh": times.timestep_si / times.rayleigh_time_si,
        "timestep_fraction_hertz": times.timestep_si / times.hertz_time_si,
        "rayleigh_time_si": times.rayleigh_time_si,
        "hertz_time_si": times.hertz_time_si,
        "impact_speed_si": times.impact_speed_si,
        "particle_count": schedule.insertion.particle_count,
        "packing_fraction": scene.packing_fraction,
        "particle_density_si": scene.grains.density_kg_m3,
        "particle_mass_si": scene.grains.density_kg_m3 * math.pi / 6.0 * d**3,
        "steps": {
            "fill": schedule.fill,
            "transient": schedule.transient,
            "average": schedule.average,
            "total": schedule.total,
        },
        "schedule": schedule.to_dict(),
        "dump_every_steps": schedule.dump_every,
        "dump_format": dump_format,
        "dump_columns": list(DUMP_COLUMNS),
        "dump_pattern": DUMP_PATTERN[dump_format],
        "thermo_columns": list(THERMO_COLUMNS),
        "liggghts_seeds": list(liggghts_seeds(scene.seed)),
        "liggghts_version": liggghts_version(),
        "drumflow_version": drumflow_base.__version__,
        "fill_key": fill_key(scene, schedule),
    }
    if scene.phases.average.stops_early:
        derived["stop_check"] = {
            "until_error": dict(scene.phases.average.until_error),
            "every_steps": schedule.check_every,
            "first_step": schedule.check_steps()[0],
            "last_step": schedule.total,
        }
    if scene.writes_contacts:
        derived["contact_dumps"] = {
            "start_step": schedule.fill + schedule.transient,
            "every_steps": schedule.dump_every,
            **{kind: CONTACT_DUMPS[kind].to_dict() for kind in _contact_kinds(scene)},
        }
    return derived


RUN_STATE = ("dumps", "restart", "diagnostics.json", "log.liggghts*", "in.fill", "fill.json", "fill_source.json")
"""What a run leaves in its folder; rendering anew removes it, since it belongs to the old deck.

``in.fill``, ``fill.json`` and ``fill_source.json`` are those of a shared fill (:mod:`dem_cases.fills`).
"""


def _clear_run_state(rundir: Path) -> None:
    for pattern in RUN_STATE:
        for path in rundir.glob(pattern):
            if path.is_dir():
                shutil.rmtree(path)
            else:
                path.unlink()


DECK_FILES = ("in.drum", "in.resume", "physics.lmp", "rotate.lmp", "scene.json")


def stage_run_folder(source: str | Path, target: str | Path) -> Path:
    """Copy a rendered case from `source` into the folder `target` where it will run.

    A workflow keeps the rendered deck and the run in different folders.
    When `target` already holds the same deck, it is left alone, so that a
    killed run there can resume; a different deck there is replaced and its
    run state removed.

    Returns
    -------
    Path
        `target`.

    Raises
    ------
    RenderError
        If `source` is not a rendered run folder.
    """
    source, target = Path(source), Path(target)
    if not (source / "scene.json").is_file():
        raise RenderError(f"{source / 'scene.json'}: not found; render the case first")
    names = list(DECK_FILES) + [str(p.relative_to(source)) for p in sorted(source.glob("meshes/*.stl"))]
    same = all((target / n).is_file() and (target / n).read_bytes() == (source / n).read_bytes() for n in names)
    if same:
        return target
    try:
        target.mkdir(parents=True, exist_ok=True)
        (target / "scene.json").unlink(missing_ok=True)
        _clear_run_state(target)
        for name in names:
            if name == "scene.json":
                continue
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / name, target / name)
        shutil.copyfile(source / "scene.json", target / "scene.json")  # last: the folder is complete
    except OSError as exc:
        raise RenderError(f"{target}: cannot stage the run folder ({exc.strerror})") from None
    return target


def render_deck(scene: Scene, rundir: str | Path, *, dump_format: str = "text") -> Path:
    """Write the decks, meshes and ``scene.json`` of `scene` into `rundir`.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    rundir : path-like
        The run folder; created if missing. Files already there are
        replaced, and the dumps, restarts, logs and diagnostics of an earlier
        run there are removed.
    dump_format : {"text", "binary"}
        Text dumps are read by MDAnalysis; binary ones by the faster numpy path.

    Returns
    -------
    Path
        The path of ``scene.json``, written last so that its presence means
        the folder is complete.

    Raises
    ------
    SceneError
        If the phases are too short for the scene (see :func:`plan_schedule`).
    RenderError
        If the folder cannot be written.
    """
    if dump_format not in DUMP_PATTERN:
        msg = f"dump_format={dump_format!r}; allowed: {', '.join(DUMP_PATTERN)}"
        raise ValueError(msg)
    schedule = plan_schedule(scene)
    geometry = _Geometry(scene)
    rundir = Path(rundir)
    files = {
        "in.drum": _fresh_deck(scene, schedule, geometry),
        "in.resume": _resume_deck(scene, geometry),
        "physics.lmp": _physics(scene, schedule, geometry),
        "rotate.lmp": _rotate(scene, schedule, geometry, dump_format),
    }
    if scene.drum.end_walls == "rotating":
        # Square plates just inside the box, covering the drum's cross-section.
        half = geometry.radius + BOX_MARGIN * geometry.d / 2.0
        files["meshes/end_lo.stl"] = _plate_stl("end_lo", half, 0.0)
        files["meshes/end_hi.stl"] = _plate_stl("end_hi", half, geometry.thickness)
    scene_json = rundir / "scene.json"
    try:
        scene_json.unlink(missing_ok=True)
        _clear_run_state(rundir)
        for name, text in files.items():
            with atomic_open(rundir / name) as handle:
                handle.write(text)
        write_json(scene_json, {"scene": scene.to_dict(), "derived": derive(scene, schedule, dump_format)})
    except OSError as exc:
        raise RenderError(f"{rundir}: cannot write the run folder ({exc.strerror})") from None
    return scene_json
