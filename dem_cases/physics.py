r"""Contact time scales, unit conversion and drum geometry, as functions of numbers.

This module owns the numbers that decide whether a LIGGGHTS run is stable and
how big it is: the Rayleigh and Hertz times, the particle count and the
circular-segment geometry of a partly filled drum. It is the only place
where the dimensionless units of drumflow (lengths in d, times in
sqrt(d/g)) are turned into SI and back. It knows nothing of scenes: the
quantities a scene derives from these (its contact times, its grain count)
are properties of :class:`dem_cases.spec.Scene`.
"""

import math
from dataclasses import dataclass

GRAVITY_SI = 9.81
"""Standard gravity used in every deck (m/s^2)."""

RAYLEIGH_BOUND = 0.2
"""Largest time step allowed, as a fraction of the Rayleigh time."""

HERTZ_BOUND = 0.1
"""Largest time step allowed, as a fraction of the Hertz contact time at the impact speed."""

NEIGHBOR_SKIN = 0.25
"""Default neighbour-list skin (d); a scene sets its own with ``numerics.neighbor_skin``.

A list is rebuilt whenever a grain has moved half the skin, so the best skin
grows with the fastest grains' speed per step: 0.25 d suits the default
drum, whose flowing bed rebuilds every 29 steps, while the paper's drum
(H = 75 d) rebuilds every 5 steps at 0.25 d and runs 1.8 times as fast at
0.5 d (``benchmarks/dem_throughput.py``, ``docs/benchmarks.md``).
"""

END_WALL_CLEARANCE = 0.125
"""Gap (d) the fill keeps clear of each end wall (half the default skin, whatever the scene's skin)."""

PACKING_BETWEEN_WALLS = 0.517
"""Volume fraction of a settled monodisperse bed between end walls about 2.3 d apart.

Used only to size the fill, when the scene gives no ``numerics.packing_fraction``.
The end walls order the grains and lower the packing below the bulk random
value; calibrated on the bundled smoke (H = 10 d) and default (H = 20 d)
scenes so that the rolling bed fills the drum as asked (see ``docs/dem.md``).
"""

PACKING_PERIODIC = 0.58
"""Estimated volume fraction of a settled bed with periodic end walls (not calibrated)."""

WALL_DEPLETION = 0.215
"""Thickness (d) of the layer along the drum wall that holds no grain volume, in effect.

The first layer of grains cannot fill the space against the curved wall;
calibrated with :data:`PACKING_BETWEEN_WALLS`.
"""


def rayleigh_time_si(*, radius_m: float, density_kg_m3: float, youngs_modulus_pa: float,
                     poisson_ratio: float) -> float:
    r"""Rayleigh time of a sphere, the period of its surface waves (s).

    Notes
    -----
    .. math:: t_R = \frac{\pi r \sqrt{\rho / G}}{0.1631 \nu + 0.8766},
              \qquad G = \frac{E}{2 (1 + \nu)}

    the form LIGGGHTS' ``fix check/timestep/gran`` uses.

    Examples
    --------
    >>> round(rayleigh_time_si(radius_m=1.5e-3, density_kg_m3=7800,
    ...                        youngs_modulus_pa=5e6, poisson_ratio=0.3), 7)
    0.0003243
    """
    shear_modulus = youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio))
    return math.pi * radius_m * math.sqrt(density_kg_m3 / shear_modulus) / (
        0.1631 * poisson_ratio + 0.8766
    )


def hertz_time_si(*, radius_m: float, density_kg_m3: float, youngs_modulus_pa: float,
                  poisson_ratio: float, impact_speed_m_s: float) -> float:
    r"""Duration of a Hertzian collision of two identical spheres (s).

    Notes
    -----
    .. math:: t_H = 2.87 \left(\frac{m_*^2}{r_* E_*^2 v}\right)^{1/5}

    with :math:`m_* = m/2`, :math:`r_* = r/2` and
    :math:`E_* = E / (2 (1 - \nu^2))`, the effective mass, radius and modulus
    of two identical spheres, as in LIGGGHTS' ``fix check/timestep/gran``. A
    grain against a wall has :math:`m_* = m`, :math:`r_* = r` and a contact
    :math:`2^{1/5}` times longer, so the pair contact is the binding one.

    Examples
    --------
    >>> round(hertz_time_si(radius_m=1.5e-3, density_kg_m3=7800, youngs_modulus_pa=5e6,
    ...                     poisson_ratio=0.3, impact_speed_m_s=1.0), 6)
    0.000637
    """
    mass = density_kg_m3 * (4.0 / 3.0) * math.pi * radius_m**3
    m_eff = mass / 2.0
    r_eff = radius_m / 2.0
    e_eff = youngs_modulus_pa / (2.0 * (1.0 - poisson_ratio**2))
    return 2.87 * (m_eff**2 / (r_eff * e_eff**2 * impact_speed_m_s)) ** 0.2


def impact_speed_si(*, diameter_m: float, drum_radius: float, omega: float) -> float:
    """The fastest collision speed expected in a drum (m/s).

    A grain released at rest at the top of the drum and falling across its
    diameter during filling, or the drum wall itself, whichever is faster.

    Parameters
    ----------
    diameter_m : float
        Grain diameter d (m).
    drum_radius : float
        Drum radius H (d).
    omega : float
        Rotation rate (sqrt(g/d)).

    Examples
    --------
    >>> round(impact_speed_si(diameter_m=0.003, drum_radius=20.0, omega=0.02), 4)
    1.5344
    """
    d = diameter_m
    fall = math.sqrt(2.0 * GRAVITY_SI * 2.0 * drum_radius * d)
    wall = omega * math.sqrt(GRAVITY_SI / d) * drum_radius * d
    return max(fall, wall)


@dataclass(frozen=True)
class ContactTimes:
    """The time step of a scene and the bounds it is checked against (all SI)."""

    timestep_si: float
    rayleigh_time_si: float
    hertz_time_si: float
    impact_speed_si: float


def contact_times(*, diameter_m: float, density_kg_m3: float, youngs_modulus_pa: float, poisson_ratio: float,
                  timestep_fraction: float, impact_speed_m_s: float) -> ContactTimes:
    """Time step, Rayleigh time and Hertz time at the impact speed, for grains of one material.

    Parameters
    ----------
    diameter_m, density_kg_m3, youngs_modulus_pa, poisson_ratio : float
        The grains (SI).
    timestep_fraction : float
        Time step as a fraction of the Rayleigh time.
    impact_speed_m_s : float
        Collision speed at which the Hertz time is taken (:func:`impact_speed_si`).
    """
    material = dict(
        radius_m=diameter_m / 2.0,
        density_kg_m3=density_kg_m3,
        youngs_modulus_pa=youngs_modulus_pa,
        poisson_ratio=poisson_ratio,
    )
    t_rayleigh = rayleigh_time_si(**material)
    speed = impact_speed_m_s
    return ContactTimes(
        timestep_si=timestep_fraction * t_rayleigh,
        rayleigh_time_si=t_rayleigh,
        hertz_time_si=hertz_time_si(**material, impact_speed_m_s=speed),
        impact_speed_si=speed,
    )


def time_unit_si(diameter_m: float) -> float:
    """sqrt(d/g), the unit of time (s)."""
    return math.sqrt(diameter_m / GRAVITY_SI)


def velocity_unit_si(diameter_m: float) -> float:
    """sqrt(g d), the unit of velocity (m/s)."""
    return math.sqrt(GRAVITY_SI * diameter_m)


def default_packing_fraction(end_walls: str) -> float:
    """The calibrated volume fraction of a settled bed that sizes the fill, by end-wall kind."""
    return PACKING_PERIODIC if end_walls == "periodic" else PACKING_BETWEEN_WALLS


FILL_TOLERANCE = 0.05
"""Relative miss of the settled fill against the requested one beyond which a run warns."""


def packed_area(fill_fraction: float, radius: float) -> float:
    r"""Cross-section (d^2) that the grains of a bed filling `fill_fraction` of the drum pack into.

    The circular segment :math:`A = f \pi H^2` less the layer of thickness
    :data:`WALL_DEPLETION` along its arc of the drum wall, :math:`L = 2 \alpha H`.
    """
    arc = 2.0 * segment_half_angle(fill_fraction) * radius
    return fill_fraction * math.pi * radius**2 - WALL_DEPLETION * arc


def packing_for_fill(packing: float, *, radius: float, requested: float, settled: float) -> float:
    """The packing fraction that sizes the fill right, from a run that missed it.

    A run sized with `packing` put its grains in a bed that settled to fill
    `settled` of the drum instead of `requested`: the bed packed at
    ``packing * packed_area(requested) / packed_area(settled)``. Setting
    ``numerics.packing_fraction`` to that value fills the drum as asked.

    Examples
    --------
    A half-filled H = 75 d drum sized with 0.517 that settled to 0.461:

    >>> round(packing_for_fill(0.517, radius=75.0, requested=0.5, settled=0.461), 3)
    0.561
    """
    return packing * packed_area(requested, radius) / packed_area(settled, radius)


def particle_count(*, packing: float, thickness: float, fill_fraction: float, radius: float) -> int:
    r"""Number of grains that fill a drum of radius `radius` and gap `thickness` (d) to `fill_fraction`.

    Notes
    -----
    The bed fills the circular segment of area :math:`A = f \pi H^2` under a
    level surface, bounded by an arc of the drum wall of length
    :math:`L = 2 \alpha H`, with :math:`\alpha` from :func:`segment_half_angle`.
    Against the wall a layer of thickness :math:`\delta` (:data:`WALL_DEPLETION`)
    holds no grain volume, in effect; the rest packs at :math:`\nu`
    (`packing`) over the thickness W:

    .. math:: N = \frac{\nu W (A - \delta L)}{\pi / 6}

    Examples
    --------
    A half-filled drum of H = 20 d, W = 2.33 d holds about 1410 grains:

    >>> particle_count(packing=0.517, thickness=2.33, fill_fraction=0.5, radius=20.0)
    1414
    """
    return round(packing * thickness * packed_area(fill_fraction, radius) * 6.0 / math.pi)


def segment_fill(half_angle: float) -> float:
    r"""Fraction of a disc below a chord that subtends `half_angle` on each side.

    .. math:: f(\alpha) = \frac{2\alpha - \sin 2\alpha}{2\pi}
    """
    return (2.0 * half_angle - math.sin(2.0 * half_angle)) / (2.0 * math.pi)


def segment_half_angle(fill_fraction: float) -> float:
    """Inverse of :func:`segment_fill`: the chord half-angle for a fill fraction in (0, 1)."""
    if not 0.0 < fill_fraction < 1.0:
        msg = f"fill_fraction={fill_fraction!r} must be in (0, 1)"
        raise ValueError(msg)
    # Imported here, not at the top: every deck and workflow job imports this module.
    from scipy.optimize import brentq

    return brentq(lambda a: segment_fill(a) - fill_fraction, 0.0, math.pi, xtol=1e-14)


def segment_centroid_distance(half_angle: float) -> float:
    r"""Distance from the disc centre to the centroid of a segment, per unit radius.

    .. math:: \bar r(\alpha) = \frac{4 \sin^3\alpha}{3 (2\alpha - \sin 2\alpha)}
    """
    return 4.0 * math.sin(half_angle) ** 3 / (3.0 * (2.0 * half_angle - math.sin(2.0 * half_angle)))


def surface_height(fill_fraction: float) -> float:
    """Height of a level free surface above the drum axis, per unit radius (negative below)."""
    return -math.cos(segment_half_angle(fill_fraction))


def fill_from_centroid(distance: float, *, drum_radius: float) -> float:
    r"""Fill fraction of a drum whose bed has its centroid `distance` from the axis.

    Parameters
    ----------
    distance : float
        Distance from the drum axis to the centre of mass of the grains (d).
    drum_radius : float
        H (d).

    Returns
    -------
    float
        The fraction of the drum's cross-section below the free surface.

    Notes
    -----
    A bed with a plane free surface fills a circular segment, whose centroid
    lies on the normal to the surface through the axis. The grain centres
    fill a segment of the disc of radius :math:`\rho = H - 1/2`, so the
    half-angle :math:`\alpha` solves :math:`\bar r(\alpha) = \text{distance}/\rho`
    (:func:`segment_centroid_distance`). The free surface lies half a
    diameter above the top centres, at :math:`\rho\cos\alpha - 1/2` from the
    axis on the bed side, and the fill is the segment of the drum below it.
    The inclined, slightly S-shaped surface of a rolling bed makes this an
    estimate, good to about a percent in a half-filled drum.
    """
    rho = drum_radius - 0.5
    ratio = distance / rho
    if not 0.0 < ratio < segment_centroid_distance(1e-3):
        msg = f"distance={distance!r} must lie strictly inside the drum of radius {drum_radius!r}"
        raise ValueError(msg)
    from scipy.optimize import brentq

    alpha = brentq(lambda a: segment_centroid_distance(a) - ratio, 1e-3, math.pi - 1e-9, xtol=1e-13)
    offset = (rho * math.cos(alpha) - 0.5) / drum_radius
    return segment_fill(math.acos(min(1.0, max(-1.0, offset))))
