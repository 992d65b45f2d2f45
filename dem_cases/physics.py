r"""Contact time scales, unit conversion and drum geometry for a scene.

This module owns the numbers that decide whether a LIGGGHTS run is stable and
how big it is: the Rayleigh and Hertz times, the particle count and the
circular-segment geometry of a partly filled drum. It is the only place
where the dimensionless units of drumflow (lengths in d, times in
sqrt(d/g)) are turned into SI and back.
"""

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from scipy.optimize import brentq

if TYPE_CHECKING:  # pragma: no cover
    from dem_cases.spec import Scene

GRAVITY_SI = 9.81
"""Standard gravity used in every deck (m/s^2)."""

RAYLEIGH_BOUND = 0.2
"""Largest time step allowed, as a fraction of the Rayleigh time."""

HERTZ_BOUND = 0.1
"""Largest time step allowed, as a fraction of the Hertz contact time at the impact speed."""

NEIGHBOR_SKIN = 0.25
"""Neighbour-list skin (d); see ``benchmarks/dem_throughput.py`` for how it was chosen."""

DEFAULT_PACKING_FRACTION = 0.55
"""Mean volume fraction of a settled monodisperse bed between end walls about 2.3 d apart.

Used only to size the fill. The end walls and the drum wall order the
grains and lower the packing below the bulk random value (about 0.6); the
figure was calibrated on the bundled scenes (see ``docs/dem.md``).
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
    0.000634
    """
    mass = density_kg_m3 * (4.0 / 3.0) * math.pi * radius_m**3
    m_eff = mass / 2.0
    r_eff = radius_m / 2.0
    e_eff = youngs_modulus_pa / (2.0 * (1.0 - poisson_ratio**2))
    return 2.87 * (m_eff**2 / (r_eff * e_eff**2 * impact_speed_m_s)) ** 0.2


def impact_speed_si(scene: "Scene") -> float:
    """The fastest collision speed expected in the drum (m/s).

    A grain released at rest at the top of the drum and falling across its
    diameter during filling, or the drum wall itself, whichever is faster.
    """
    d = scene.grains.diameter_m
    fall = math.sqrt(2.0 * GRAVITY_SI * 2.0 * scene.drum.radius * d)
    wall = scene.drum.omega * math.sqrt(GRAVITY_SI / d) * scene.drum.radius * d
    return max(fall, wall)


@dataclass(frozen=True)
class ContactTimes:
    """The time step of a scene and the bounds it is checked against (all SI)."""

    timestep_si: float
    rayleigh_time_si: float
    hertz_time_si: float
    impact_speed_si: float


def contact_times(scene: "Scene") -> ContactTimes:
    """Time step, Rayleigh time and Hertz time (at the impact speed) of `scene`."""
    grains = scene.grains
    material = dict(
        radius_m=grains.diameter_m / 2.0,
        density_kg_m3=grains.density_kg_m3,
        youngs_modulus_pa=grains.youngs_modulus_pa,
        poisson_ratio=grains.poisson_ratio,
    )
    t_rayleigh = rayleigh_time_si(**material)
    speed = impact_speed_si(scene)
    return ContactTimes(
        timestep_si=scene.numerics.timestep_fraction * t_rayleigh,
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


def particle_count(scene: "Scene") -> int:
    r"""Number of grains that fill the drum to `drum.fill_fraction`.

    Notes
    -----
    The bed occupies ``fill_fraction`` of the drum's cross-section
    :math:`\pi H^2` over the thickness W, at the mean packing
    ``numerics.packing_fraction`` :math:`\nu`:

    .. math:: N = \frac{f \pi H^2 W \nu}{\pi / 6} = 6 f H^2 W \nu

    Examples
    --------
    A half-filled drum of H = 20 d, W = 2.33 d at 0.55 holds about 1540 grains.
    """
    drum = scene.drum
    return round(6.0 * drum.fill_fraction * drum.radius**2 * drum.thickness
                 * scene.numerics.packing_fraction)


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
    return brentq(lambda a: segment_fill(a) - fill_fraction, 0.0, math.pi, xtol=1e-14)


def segment_centroid_distance(half_angle: float) -> float:
    r"""Distance from the disc centre to the centroid of a segment, per unit radius.

    .. math:: \bar r(\alpha) = \frac{4 \sin^3\alpha}{3 (2\alpha - \sin 2\alpha)}
    """
    return 4.0 * math.sin(half_angle) ** 3 / (3.0 * (2.0 * half_angle - math.sin(2.0 * half_angle)))


def surface_height(fill_fraction: float) -> float:
    """Height of a level free surface above the drum axis, per unit radius (negative below)."""
    return -math.cos(segment_half_angle(fill_fraction))
