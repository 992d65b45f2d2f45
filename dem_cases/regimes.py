r"""The flow regime a scene will fall in, and what it will cost, predicted before it runs.

Bonamy & Mills describe a steady *rolling* flow with a flat free surface at
the centre of a large drum, with :math:`H \gg R \gg \lambda` (drum radius,
flowing-layer thickness, screening length). This module owns the numbers of
a scene that say whether it will give such a flow, and the boundaries,
measured with real LIGGGHTS runs (``benchmarks/stability.py``, the numbers
in ``docs/stability.md``), beyond which it will not:

- by the rotation rate against a boundary measured at two drum sizes
  (:func:`avalanching_omega`): ``avalanching`` (discrete avalanches, a
  sawtooth in theta) below it, ``rolling`` above;
- by the Froude number :math:`\mathrm{Fr} = \Omega^2 H` (in the project's
  units, the centripetal acceleration of the wall over g): ``cascading``
  (an S-shaped surface), ``cataracting`` (grains fly across the drum) and
  ``centrifuging`` (the bed rides round on the wall);
- by how far the drum turns: ``static``, a drum that never turns far enough
  to tilt its bed to the first avalanche;
- flags that hold in any regime: ``single_layer`` (a gap too narrow for two
  grains side by side), ``thin_bed`` (a bed only a few grains deep),
  ``thick_layer`` (R not small against H), ``layer_within_lambda`` (R under
  lambda), ``short_transient`` (the bed is still tilting when
  the averaging starts), ``few_avalanches``, ``near_avalanching``
  (intermittent avalanches), ``fill_off_half``. Restitution 0.1-0.99 was
  measured to leave the bed rolling (theta 3 deg lower at 0.99), so it sets
  no flag.

The measured regime of a finished run, named the same way, is in
``diagnostics.json`` (:func:`dem_cases.diagnostics.measure_flow_regime`).

R is the model's finite-lambda prediction (:mod:`dem_cases.domain`:
R^2 + lambda R + lambda^2/2 = R_17^2 with R_17 Eq. 17's leading order), and
the prediction says which claims of the model the scene cannot test at its
R/lambda and H/R, and the Omega at this H and the H at this Omega, kept
rolling, that would bring it to R/lambda >= 3 (:attr:`Prediction.domain`).

The cost is the scene's particle count times its step count (from
:func:`dem_cases.schedule.plan_schedule`) over the throughput measured on
one core (``benchmarks/results/dem_throughput*.csv``, ``docs/benchmarks.md``).

Units as everywhere in drumflow: lengths in d, times in sqrt(d/g), Omega in
sqrt(g/d).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from dem_cases import physics
from dem_cases.domain import (
    R_OVER_LAMBDA_MIN,
    SCALE_SEPARATION,
    SCREENING_LENGTH,
    SHEAR_RATE,
    claims_outside,
    increasing_root,
    layer_thickness,
    omega_reaching,
    radius_reaching,
)
from dem_cases.schedule import Schedule, plan_schedule
from dem_cases.spec import Scene

REGIMES = ("static", "avalanching", "rolling", "cascading", "cataracting", "centrifuging")
"""The regimes, from the slowest drum to the fastest; a measured run may also be ``unresolved``."""

MODEL_REGIMES = ("rolling",)
"""The regimes the Bonamy-Mills model describes."""

# --- boundaries, measured (docs/stability.md) ---------------------------------------------

AVALANCHING_OMEGA = ((10.0, 0.0084), (20.0, 0.0014))
"""(H, Omega): the rotation rate below which the bed avalanches, measured at two drum sizes.

Each is the geometric mean of the fastest rate that avalanched and the
slowest that rolled: at H = 10 d, 0.007 and 0.01 (Froude 4.9e-4 and 1e-3);
at H = 20 d, 0.001 and 0.002 (2e-5 and 8e-5). The boundary is not a Froude
number: it falls six times for a doubling of H, as the avalanches shrink
(falls of 8.5-17 deg at H = 10 d, 6.8 deg at H = 20 d). Between the two sizes
it is interpolated in log H and log Omega; below H = 10 d it is held; above
H = 20 d it falls as 1/H, the avalanche lasting as long as it takes to cross
the drum (an extrapolation: see :func:`avalanching_omega`).
"""

NEAR_AVALANCHING_FACTOR = 1.75
"""Up to this many times the avalanching rate, avalanches come and go (H = 10 d: at 0.01; steady from 0.015)."""

FROUDE_CASCADING = 0.03
"""Froude number above which the free surface is S-shaped (cascading).

Measured at H = 10 d: the cubic part of the surface across 90% of its chord
was 0.01-0.03 H up to Fr = 0.009, 0.05 H at 0.025 and 0.08 H at 0.049, where
the chord was 3.6 deg steeper than the centre.
"""

FROUDE_CATARACTING = 0.5
"""Froude number above which grains fly across the drum (cataracting): at H = 10 d the bed's centroid moved
in to 0.88 of its settled distance at Fr = 0.4 and to 0.79 at 0.625."""

FROUDE_CENTRIFUGING = 1.4
"""Froude number above which the bed rides round on the wall (centrifuging): centroid at 0.33 of its
settled distance at Fr = 1.225, 0.24 at 1.6 (H = 10 d)."""

TIMESTEP_BLOWUP_HERTZ = 0.359
"""Smallest time step, as a fraction of the Hertz time at the impact speed, at which a run lost grains.

Measured for E = 5e6, 5e7 and 5e8 Pa: grains were lost, during the fill,
from 0.388, 0.411 and 0.359 of the Hertz time (0.75, 1.0 and 1.1 of the
Rayleigh time); 0.362, 0.370 and 0.327 finished. The bed at rest heats up
(kinetic energy above 1e-6 m g d per grain) from 0.2-0.26 of the Hertz time.
The scene's caps (:data:`dem_cases.physics.HERTZ_BOUND`, ``RAYLEIGH_BOUND``)
stay below both.
"""

TIMESTEP_BLOWUP_RAYLEIGH = 0.75
"""Smallest time step, as a fraction of the Rayleigh time, at which a run lost grains (E = 5e6 Pa; stiffer grains
lose them only from 1.0-1.1: the Hertz time is the scale that holds)."""

FIRST_AVALANCHE_ANGLE = 0.86
"""Drum rotation (rad) that tilts a level bed to its first avalanche (measured, H = 10 d, Omega = 0.002)."""

AVALANCHE_ANGLE = 0.15
"""Drum rotation (rad) between two avalanches: their measured fall, 8.5-17 deg at H = 10 d."""

SINGLE_LAYER_GAP = 2.0
"""Gap W (d) below which two grains cannot sit side by side across it."""

THIN_BED_DEPTH = 5.5
"""Depth (d) of the level bed at the drum centre below which the bed slides on the wall.

Measured at Froude 0.009 (benchmarks/results/stability.csv): half-filled
drums 2.5-4 d deep slipped (wall slip ratio 0.48-0.68, theta wandering by
6.6-7.7 deg), 6 d deep did not (0.82); a bed filling 0.2 of an H = 10 d drum,
5.1 d deep, slipped (0.60), one filling 0.3, 6.8 d deep, did not (0.81).
"""

FILL_RANGE = (0.3, 0.7)
"""Fill fractions within which the bed is carried by the wall and flat at the centre (measured at H = 10 d)."""

# --- the model's scales: SHEAR_RATE, SCREENING_LENGTH and SCALE_SEPARATION live in dem_cases.domain ----------

# --- cost -------------------------------------------------------------------------------------

THROUGHPUT = ((1414, 4.50e6), (5720, 3.86e6), (20211, 3.18e6))
"""Measured particle-steps per core-second of the deck on one rank, by grain count (medians).

From ``benchmarks/results/dem_throughput.csv`` (default drum),
``dem_throughput_h40.csv`` and ``dem_throughput_paper.csv``; between the
points it is interpolated in log N, outside them held at the end value.
"""


@dataclass(frozen=True)
class Cost:
    """The estimated cost of a scene's run on one core."""

    particles: int
    steps: int
    particle_steps_per_core_second: float

    @property
    def particle_steps(self) -> float:
        """Particles times steps: an upper bound, since the drum fills during the first phase."""
        return float(self.particles) * self.steps

    @property
    def core_seconds(self) -> float:
        return self.particle_steps / self.particle_steps_per_core_second

    @property
    def core_hours(self) -> float:
        return self.core_seconds / 3600.0

    def describe(self) -> str:
        """One line: the core-hours and how they were reckoned."""
        return (f"{self.core_hours:.3g} core-hours ({self.core_seconds:,.0f} core-s): {self.particles:,} grains"
                f" x {self.steps:,} steps = {self.particle_steps:.3g} particle-steps at"
                f" {self.particle_steps_per_core_second:.3g} per core-second (measured, docs/benchmarks.md)")


def throughput(particles: int) -> float:
    """Particle-steps per core-second for a drum of `particles` grains (:data:`THROUGHPUT`).

    Examples
    --------
    >>> throughput(1414)
    4500000.0
    >>> throughput(100) == throughput(1414)
    True
    """
    counts = np.log([n for n, _ in THROUGHPUT])
    rates = [r for _, r in THROUGHPUT]
    return float(np.interp(math.log(max(particles, 1)), counts, rates))


def estimate_cost(scene: Scene, schedule: Schedule | None = None) -> Cost:
    """The core-hours a scene's run will take on one core.

    Examples
    --------
    >>> from dem_cases.spec import builtin_scene, load_scene
    >>> cost = estimate_cost(load_scene(builtin_scene("default")))
    >>> round(cost.core_seconds)
    85
    """
    schedule = schedule or plan_schedule(scene)
    count = schedule.insertion.particle_count
    return Cost(particles=count, steps=schedule.total, particle_steps_per_core_second=throughput(count))


@dataclass(frozen=True)
class Prediction:
    """The regime a scene is predicted to fall in, its flags and the numbers that decided them."""

    regime: str
    reason: str
    """One line: the numbers that put the scene in its regime."""
    flags: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    """One line per reason the model does not apply: the regime if it is not rolling, then each flag."""
    numbers: dict = field(default_factory=dict)
    domain: dict = field(default_factory=dict)
    """The claims the scene cannot test at its R/lambda and H/R, and what would bring it to R/lambda >= 3:
    ``R_over_lambda``, ``H_over_R``, their minima, ``claims_outside_domain`` (claim ids),
    ``claims_outside_domain_why`` (id: reason), ``domain_omega_min`` (the smallest Omega at this H, kept
    rolling, with R/lambda >= 3; None if none), ``domain_H_min`` (the smallest H at this Omega, the same), and
    a ``..._reason`` for each."""

    @property
    def model_applies(self) -> bool:
        """No warning, and every claim of the model testable at the scene's R/lambda and H/R."""
        return not self.warnings and not self.domain.get("claims_outside_domain")

    def to_dict(self) -> dict:
        return {"regime": self.regime, "reason": self.reason, "flags": list(self.flags),
                "warnings": list(self.warnings), "numbers": self.numbers, "domain": self.domain}


def avalanching_omega(radius: float) -> float:
    """The rotation rate (sqrt(g/d)) below which a drum of radius `radius` (d) avalanches instead of rolling.

    From :data:`AVALANCHING_OMEGA`: held below the smaller measured drum,
    interpolated in log-log between the two, and beyond the larger one
    falling as 1/H (Rajchenbach's criterion, the avalanche angle over the
    avalanche's duration, with a duration that grows as the drum's chord).

    Examples
    --------
    >>> avalanching_omega(10.0), avalanching_omega(5.0)
    (0.0084, 0.0084)
    >>> round(avalanching_omega(40.0), 5)
    0.0007
    """
    (h_small, w_small), (h_large, w_large) = AVALANCHING_OMEGA
    if radius <= h_small:
        return w_small
    if radius <= h_large:
        slope = math.log(w_large / w_small) / math.log(h_large / h_small)
        return w_small * (radius / h_small) ** slope
    return w_large * h_large / radius


def scene_numbers(scene: Scene, schedule: Schedule | None = None) -> dict:
    """The dimensionless numbers that decide a scene's regime.

    Returns
    -------
    dict
        ``froude`` (Omega^2 H), ``omega``, ``radius``, ``avalanching_omega``
        (:func:`avalanching_omega` at this H), ``rotation_before_average_rad`` and
        ``rotation_averaged_rad`` (how far the drum turns in the transient and
        in the averaging), ``revolutions`` (the whole rotating run),
        ``grains_across_drum`` (2H), ``bed_depth`` (the level bed's depth at the
        drum centre, d), ``layers_across_gap`` (W), ``flowing_layer_thickness``
        (the finite-lambda R of :func:`dem_cases.domain.layer_thickness`, with
        :data:`SHEAR_RATE` and :data:`SCREENING_LENGTH`; None when Eq. 17 fills
        the drum), ``flowing_layer_thickness_eq17`` (Eq. 17's leading order
        R_17), ``radius_over_layer`` (H/R), ``layer_over_lambda`` (R/lambda), ``particles``,
        ``restitution``, ``fill_fraction``, and the time step as fractions of
        the Rayleigh and Hertz times.
    """
    schedule = schedule or plan_schedule(scene)
    drum = scene.drum
    unit = physics.time_unit_si(scene.grains.diameter_m)
    dt = schedule.timestep_si / unit
    transient, average = schedule.transient * dt, schedule.average * dt
    layer = layer_thickness(drum.omega, drum.radius)
    times = scene.contact_times
    return {
        "froude": drum.omega**2 * drum.radius,
        "omega": drum.omega,
        "radius": drum.radius,
        "avalanching_omega": avalanching_omega(drum.radius),
        "rotation_before_average_rad": drum.omega * transient,
        "rotation_averaged_rad": drum.omega * average,
        "revolutions": drum.omega * (transient + average) / (2.0 * math.pi),
        "grains_across_drum": 2.0 * drum.radius,
        "bed_depth": drum.radius * (1.0 + physics.surface_height(drum.fill_fraction)),
        "layers_across_gap": drum.thickness,
        "flowing_layer_thickness": layer.R,
        "flowing_layer_thickness_eq17": layer.R_17,
        "radius_over_layer": layer.H_over_R,
        "layer_over_lambda": layer.R_over_lambda,
        "particles": schedule.insertion.particle_count,
        "restitution": scene.grains.restitution,
        "fill_fraction": drum.fill_fraction,
        "timestep_fraction_rayleigh": times.timestep_si / times.rayleigh_time_si,
        "timestep_fraction_hertz": times.timestep_si / times.hertz_time_si,
    }


def _avalanching_source(radius: float) -> str:
    (h_small, _), (h_large, _) = AVALANCHING_OMEGA
    if radius <= h_small:
        return f"measured at H = {h_small:g} d, held for smaller drums"
    if radius <= h_large:
        return f"interpolated between H = {h_small:g} and {h_large:g} d"
    return f"measured at H = {h_large:g} d and extrapolated as 1/H"


def _regime(n: dict) -> tuple[str, str]:
    fr = n["froude"]
    turned = n["rotation_before_average_rad"] + n["rotation_averaged_rad"]
    boundary = n["avalanching_omega"]
    if turned < FIRST_AVALANCHE_ANGLE and fr < FROUDE_CASCADING:
        return "static", (f"the drum turns {turned:.3g} rad in the whole run, less than the"
                          f" {FIRST_AVALANCHE_ANGLE} rad that tilts a level bed to its first avalanche:"
                          " the bed never flows")
    if n["omega"] < boundary:
        return "avalanching", (f"Omega = {n['omega']:.3g} < {boundary:.2g}, the avalanching boundary at"
                               f" H = {n['radius']:g} d ({_avalanching_source(n['radius'])}): discrete avalanches")
    if fr < FROUDE_CASCADING:
        return "rolling", (f"Omega = {n['omega']:.3g} above the avalanching boundary {boundary:.2g} and Froude"
                           f" number Omega^2 H = {fr:.3g} below {FROUDE_CASCADING:g} (cascading above)")
    if fr < FROUDE_CATARACTING:
        return "cascading", (f"Froude number Omega^2 H = {fr:.3g}, between {FROUDE_CASCADING:g} and"
                             f" {FROUDE_CATARACTING:g}: an S-shaped surface")
    if fr < FROUDE_CENTRIFUGING:
        return "cataracting", (f"Froude number Omega^2 H = {fr:.3g}, between {FROUDE_CATARACTING:g} and"
                               f" {FROUDE_CENTRIFUGING:g}: grains fly across the drum")
    return "centrifuging", (f"Froude number Omega^2 H = {fr:.3g} >= {FROUDE_CENTRIFUGING:g}: the bed rides round"
                            " on the wall")


_FINITE_LAMBDA = "R^2 + lambda R + lambda^2/2 = R_17^2"

_REGIME_WARNINGS = {
    "static": "the bed will not flow, so there is no surface flow to fit",
    "avalanching": "the flow is a train of discrete avalanches, not the steady flow the model describes",
    "cascading": "the free surface is S-shaped, not the flat surface at the centre the model assumes",
    "cataracting": "grains fly across the drum; the model's dense surface flow does not exist",
    "centrifuging": "the grains ride round on the wall; there is no free surface",
}


def _flags(n: dict, regime: str) -> list[tuple[str, str]]:
    flags = []

    def flag(name: str, text: str) -> None:
        flags.append((name, text))

    if n["layers_across_gap"] < SINGLE_LAYER_GAP:
        flag("single_layer", f"the gap W = {n['layers_across_gap']:g} d is under {SINGLE_LAYER_GAP:g} d: one layer"
                             " of grains, which cannot pass each other across it")
    if n["bed_depth"] < THIN_BED_DEPTH:
        flag("thin_bed", f"the bed is {n['bed_depth']:.3g} d deep at the drum centre (< {THIN_BED_DEPTH:g} d): it"
                         " slides on the drum wall instead of turning with it (measured)")
    if regime in ("rolling", "cascading"):
        R, R_17 = n["flowing_layer_thickness"], n["flowing_layer_thickness_eq17"]
        if R is None:
            flag("thick_layer", f"Eq. 17 gives R_17 >= H = {n['radius']:g} d: no flowing layer thinner than the"
                                " drum; the model needs R << H")
        elif R and n["radius_over_layer"] < SCALE_SEPARATION:
            flag("thick_layer", f"H/R = {n['radius_over_layer']:.2g} < {SCALE_SEPARATION:g}"
                                f" (R = {R:.2g} d, {_FINITE_LAMBDA}): the model needs R << H")
        if R is not None and R == 0.0:
            flag("layer_within_lambda", f"R_17 = {R_17:.2g} d (Eq. 17) is under lambda/sqrt(2) ="
                                        f" {SCREENING_LENGTH / math.sqrt(2.0):.3g} d: the creep alone carries the"
                                        " flux, with no flowing layer above it; the model needs R >> lambda")
        elif R is not None and n["layer_over_lambda"] < 1.0:
            flag("layer_within_lambda", f"R = {R:.2g} d ({_FINITE_LAMBDA}, R_17 = {R_17:.2g} d by Eq. 17) is under"
                                        f" lambda = {SCREENING_LENGTH:g} d: the model needs R >> lambda")
        if n["rotation_before_average_rad"] < FIRST_AVALANCHE_ANGLE:
            flag("short_transient", f"the drum turns {n['rotation_before_average_rad']:.2g} rad before the averaging"
                                    f" starts, less than the {FIRST_AVALANCHE_ANGLE} rad that tilts the bed to flow:"
                                    " the averaging sees the bed still tilting")
    if regime == "rolling" and n["omega"] < NEAR_AVALANCHING_FACTOR * n["avalanching_omega"]:
        flag("near_avalanching", f"Omega = {n['omega']:.3g} is within {NEAR_AVALANCHING_FACTOR:g} times the"
                                 f" avalanching boundary {n['avalanching_omega']:.2g}: avalanches come and go")
    if regime == "avalanching" and n["rotation_averaged_rad"] < 2.0 * AVALANCHE_ANGLE:
        flag("few_avalanches", f"the drum turns {n['rotation_averaged_rad']:.2g} rad while averaging, room for fewer"
                               f" than two avalanches ({AVALANCHE_ANGLE} rad apart)")
    low, high = FILL_RANGE
    if not low <= n["fill_fraction"] <= high:
        flag("fill_off_half", f"fill fraction {n['fill_fraction']:g} outside {low:g}-{high:g}: the bed slides on the"
                              " wall (below) or its surface bends at the centre (above)")
    return flags


def _domain_omega(H: float) -> tuple[float | None, str]:
    """The smallest Omega at radius `H`, steady and rolling, whose finite-lambda R reaches R/lambda >= 3, and why."""
    omega = omega_reaching(H)
    if omega is None:
        return None, (f"at H = {H:g} d, no Omega (even a layer as thick as the drum has R/lambda <"
                      f" {R_OVER_LAMBDA_MIN:g})")
    steady = NEAR_AVALANCHING_FACTOR * avalanching_omega(H)
    least = max(omega, steady)
    froude = least**2 * H
    if froude >= FROUDE_CASCADING:
        return None, (f"at H = {H:g} d, no rolling Omega (Omega >= {least:.3g} would, at a Froude number"
                      f" {froude:.3g} >= {FROUDE_CASCADING:g}: cascading)")
    why = f"at H = {H:g} d, Omega >= {least:.3g} (Froude number {froude:.3g}, rolling"
    if least > omega:
        why += (f"; R/lambda = {R_OVER_LAMBDA_MIN:g} from Omega = {omega:.3g}, but steady rolling only from"
                f" {NEAR_AVALANCHING_FACTOR:g} times the avalanching boundary {avalanching_omega(H):.2g}")
    return least, why + ")"


def _domain_radius(omega: float) -> tuple[float | None, str]:
    """The smallest H at rate `omega`, steady and rolling, whose finite-lambda R reaches R/lambda >= 3, and why."""
    H = radius_reaching(omega)
    if H is not None and omega < NEAR_AVALANCHING_FACTOR * avalanching_omega(H):
        # the avalanching boundary falls with H: a larger drum rolls steadily
        H = increasing_root(lambda h: omega - NEAR_AVALANCHING_FACTOR * avalanching_omega(h), H, 1e12)
    if H is None:
        why = "Eq. 17's layer fills any drum" if omega >= 0.75 * SHEAR_RATE else "none up to 1e12 d"
        return None, f"at Omega = {omega:.3g}, no H ({why})"
    froude = omega**2 * H
    if froude >= FROUDE_CASCADING:
        return None, (f"at Omega = {omega:.3g}, no rolling drum (H >= {H:.3g} d would, at a Froude number"
                      f" {froude:.3g} >= {FROUDE_CASCADING:g}: cascading)")
    return H, f"at Omega = {omega:.3g}, H >= {H:.3g} d (Froude number {froude:.3g}, rolling)"


def scene_domain(omega: float, H: float) -> dict:
    """The claims a drum of radius `H` (d) turning at `omega` cannot test, and what would bring it in.

    Examples
    --------
    A 30 d drum at Omega = 0.015 has R/lambda = 1.28, and needs H >= 57 d to reach 3
    (Omega = 0.055 would, but its Froude number 0.091 is past rolling):

    >>> d = scene_domain(0.015, 30.0)
    >>> round(d["R_over_lambda"], 2), d["domain_omega_min"], round(d["domain_H_min"], 1)
    (1.28, None, 57.4)
    """
    layer = layer_thickness(omega, H)
    outside = claims_outside(layer)
    omega_min, omega_why = _domain_omega(H)
    H_min, H_why = _domain_radius(omega)
    return {
        "R_over_lambda": layer.R_over_lambda, "H_over_R": layer.H_over_R,
        "R_over_lambda_min": R_OVER_LAMBDA_MIN, "H_over_R_min": SCALE_SEPARATION,
        "claims_outside_domain": list(outside), "claims_outside_domain_why": outside,
        "domain_omega_min": omega_min, "domain_omega_min_reason": omega_why,
        "domain_H_min": H_min, "domain_H_min_reason": H_why,
    }


def predict_regime(scene: Scene, schedule: Schedule | None = None) -> Prediction:
    """The regime a scene will fall in, with the numbers that decide it and a warning per reason the model fails.

    Parameters
    ----------
    scene : Scene
    schedule : Schedule, optional
        The scene's :func:`~dem_cases.schedule.plan_schedule`, if already made.

    Returns
    -------
    Prediction

    Examples
    --------
    >>> from dem_cases.spec import builtin_scene, load_scene
    >>> prediction = predict_regime(load_scene(builtin_scene("default")))
    >>> prediction.regime, prediction.flags
    ('rolling', ())
    """
    numbers = scene_numbers(scene, schedule)
    regime, reason = _regime(numbers)
    flags = _flags(numbers, regime)
    warnings = []
    if regime not in MODEL_REGIMES:
        warnings.append(f"{regime}: {_REGIME_WARNINGS[regime]} ({reason})")
    warnings += [f"{name}: {text}" for name, text in flags]
    return Prediction(regime=regime, reason=reason, flags=tuple(name for name, _ in flags),
                      warnings=tuple(warnings), numbers=numbers,
                      domain=scene_domain(numbers["omega"], numbers["radius"]))
