r"""The step plan of a scene: time step, phase lengths, output intervals and the fill.

Everything here is in LIGGGHTS steps or SI, derived once from a
:class:`~dem_cases.spec.Scene` and written to ``scene.json`` so that the
runner, the post-processing and the report all read the same numbers.

The drum is filled at rest, in batches: each batch is dropped into the part
of the drum above the final level surface, sparse enough to insert without
overlaps, and the next one waits until the previous has fallen across the
drum. The bed then settles, the drum starts to turn, and dumps are written
from the first rotating step to the last.
"""

import math
from dataclasses import asdict, dataclass

from dem_cases import physics
from dem_cases.physics import END_WALL_CLEARANCE
from dem_cases.errors import SceneError
from dem_cases.spec import Scene

INSERTION_PACKING = 0.25
"""Volume fraction of one batch in the insertion region: sparse enough to place without overlaps."""

SETTLE_TIME = 20.0
"""Least time (sqrt(d/g)) left after the last batch for the bed to come to rest."""

THERMO_INTERVAL = 0.5
"""Time (sqrt(d/g)) between thermo lines: the diagnostics' time resolution."""

RESTARTS_PER_RUN = 10
"""About this many restart files are written over the rotating phases."""

CHECKS_PER_AVERAGE = 10
"""With ``phases.average.until_error`` and no ``check_every``: checks of the errors over the longest averaging."""


@dataclass(frozen=True)
class Fill:
    """How the grains are inserted: `batches` drops of `batch_size`, every `every_steps`."""

    particle_count: int
    batches: int
    batch_size: int
    every_steps: int
    region_floor: float
    """Lowest height of the insertion region above the drum axis (d)."""


@dataclass(frozen=True)
class Schedule:
    """Step counts of a scene. ``fill`` ends at step ``fill``; the run ends at ``total``."""

    timestep_si: float
    fill: int
    transient: int
    average: int
    dump_every: int
    thermo_every: int
    restart_every: int
    insertion: Fill
    check_every: int | None = None
    """With ``phases.average.until_error``: steps between checks of the errors (whole dump intervals)."""

    @property
    def total(self) -> int:
        """The last step of the run."""
        return self.fill + self.transient + self.average

    def averaging_share(self, branched: bool = False) -> float:
        """The share of a run's own steps spent averaging (at most; a run may stop at its errors sooner).

        A run branched from a shared fill (``dem.share_fills``) starts at the
        fill's end, so its own steps, and its CPU seconds, are the transient and
        the averaging only.
        """
        own = self.transient + self.average + (0 if branched else self.fill)
        return self.average / own

    def to_dict(self) -> dict:
        """Plain data for ``scene.json``."""
        data = asdict(self)
        data["total"] = self.total
        if self.check_every is None:
            data.pop("check_every")  # a fixed averaging span: scene.json as before the option existed
        return data

    def check_steps(self) -> list[int]:
        """The steps at which a run that stops at its errors checks them: every `check_every` of the averaging.

        Empty for a fixed averaging span. The last is the run's last step.
        """
        if self.check_every is None:
            return []
        start = self.fill + self.transient
        steps = list(range(start + self.check_every, self.total, self.check_every))
        return [*steps, self.total]


def _steps(seconds: float, timestep_si: float) -> int:
    return max(1, math.ceil(seconds / timestep_si - 1e-9))


def _round_up(steps: int, multiple: int) -> int:
    return multiple * max(1, math.ceil(steps / multiple))


def plan_fill(scene: Scene, timestep_si: float) -> Fill:
    """Size the batches that fill the drum (see the module docstring)."""
    drum = scene.drum
    count = scene.particle_count
    # Region: inside a cylinder one diameter in from the drum wall, above the
    # final level surface by one diameter, and clear of the end walls.
    radius = drum.radius - 1.0
    floor = min(physics.surface_height(drum.fill_fraction) * drum.radius + 1.0, radius - 1.5)
    half_angle = math.acos(max(-1.0, floor / radius))
    area = radius**2 * (2.0 * half_angle - math.sin(2.0 * half_angle)) / 2.0
    depth = drum.thickness - (0.0 if drum.end_walls == "periodic" else 2.0 * END_WALL_CLEARANCE)
    capacity = max(1, int(INSERTION_PACKING * area * depth / (math.pi / 6.0)))
    batches = math.ceil(count / capacity)
    fall_time = math.sqrt(2.0 * 2.0 * drum.radius)  # across the diameter, from rest
    every = _steps(fall_time * physics.time_unit_si(scene.grains.diameter_m), timestep_si)
    return Fill(
        particle_count=count,
        batches=batches,
        batch_size=math.ceil(count / batches),
        every_steps=every,
        region_floor=floor,
    )


def plan_schedule(scene: Scene) -> Schedule:
    """Turn the scene's durations into steps.

    Every phase is rounded up to whole dump intervals. LIGGGHTS dumps on
    steps that are multiples of the interval, so the frames then start on
    the first turning step, are evenly spaced and end on the last step;
    restarts fall on dump steps too.

    Raises
    ------
    SceneError
        If ``phases.fill`` is too short to insert every batch and let the bed
        settle, or ``numerics.dump_interval`` is longer than the averaging.
    """
    times = scene.contact_times
    dt = times.timestep_si
    omega_si = scene.drum.omega / physics.time_unit_si(scene.grains.diameter_m)
    unit = physics.time_unit_si(scene.grains.diameter_m)

    fill = plan_fill(scene, dt)
    dump_every = _steps(scene.numerics.dump_interval.to_seconds(omega_si), dt)
    fill_steps = _round_up(_steps(scene.phases.fill.to_seconds(omega_si), dt), dump_every)
    needed = fill.batches * fill.every_steps + _steps(SETTLE_TIME * unit, dt)
    if fill_steps < needed:
        msg = (
            f"phases.fill lasts {fill_steps * dt:.4g} s, too short to drop {fill.particle_count}"
            f" grains in {fill.batches} batches and let them settle; allowed: >= {needed * dt:.4g} s"
        )
        raise SceneError(msg)

    average = _steps(scene.phases.average.to_seconds(omega_si), dt)
    if dump_every > average:
        msg = (
            f"numerics.dump_interval is {dump_every * dt:.4g} s, longer than phases.average"
            f" ({average * dt:.4g} s); allowed: <= the averaging time"
        )
        raise SceneError(msg)
    transient = _round_up(_steps(scene.phases.transient.to_seconds(omega_si), dt), dump_every)
    average = _round_up(average, dump_every)
    rotating = transient + average
    restart_every = _round_up(rotating // RESTARTS_PER_RUN, dump_every)
    check_every = None
    if scene.phases.average.stops_early:
        spec = scene.phases.average
        check = (spec.check_every.to_seconds(omega_si) if spec.check_every is not None
                 else spec.max.to_seconds(omega_si) / CHECKS_PER_AVERAGE)
        check_every = min(_round_up(_steps(check, dt), dump_every), average)
    return Schedule(
        timestep_si=dt,
        fill=fill_steps,
        transient=transient,
        average=average,
        dump_every=dump_every,
        thermo_every=_steps(THERMO_INTERVAL * unit, dt),
        restart_every=restart_every,
        insertion=fill,
        check_every=check_every,
    )
