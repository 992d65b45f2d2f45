"""Contact times and drum geometry against hand-worked values and limits."""

import math

import pytest
from numpy.testing import assert_allclose

from dem_cases import physics

STEEL_LIKE = dict(radius_m=1.5e-3, density_kg_m3=7800.0, youngs_modulus_pa=5.0e6, poisson_ratio=0.3)


def test_rayleigh_time_hand_worked():
    # G = 5e6 / 2.6 = 1.92308e6 Pa; sqrt(7800 / G) = 0.0636867 s/m;
    # pi * 1.5e-3 * 0.0636867 = 3.00117e-4; / (0.1631 * 0.3 + 0.8766 = 0.92553) = 3.24265e-4 s
    assert_allclose(physics.rayleigh_time_si(**STEEL_LIKE), 3.24265e-4, rtol=1e-5)


def test_hertz_time_hand_worked():
    # m = 7800 * 4/3 pi (1.5e-3)^3 = 1.102699e-4 kg, m* = 5.513495e-5 kg, r* = 7.5e-4 m,
    # E* = 5e6 / (2 * 0.91) = 2.747253e6 Pa; m*^2 / (r* E*^2 v) = 5.370262e-19 at v = 1 m/s;
    # its fifth root is 2.218192e-4, times 2.87 gives 6.36621e-4 s
    assert_allclose(physics.hertz_time_si(**STEEL_LIKE, impact_speed_m_s=1.0), 6.36621e-4, rtol=1e-5)


def test_hertz_time_scales_as_speed_to_minus_one_fifth():
    slow = physics.hertz_time_si(**STEEL_LIKE, impact_speed_m_s=0.1)
    fast = physics.hertz_time_si(**STEEL_LIKE, impact_speed_m_s=10.0)
    assert_allclose(slow / fast, 100.0**0.2, rtol=1e-12)


def test_rayleigh_time_scales_with_radius_and_inverse_sqrt_modulus():
    base = physics.rayleigh_time_si(**STEEL_LIKE)
    bigger = physics.rayleigh_time_si(**{**STEEL_LIKE, "radius_m": 3e-3})
    stiffer = physics.rayleigh_time_si(**{**STEEL_LIKE, "youngs_modulus_pa": 4 * 5.0e6})
    assert_allclose([bigger / base, stiffer / base], [2.0, 0.5], rtol=1e-12)


def test_impact_speed_is_a_fall_across_the_drum():
    # H = 10 d of 3 mm: a fall of 2H = 0.06 m from rest reaches sqrt(2 g 0.06) m/s
    speed = physics.impact_speed_si(diameter_m=0.003, drum_radius=10.0, omega=0.02)
    assert_allclose(speed, math.sqrt(2 * 9.81 * 0.06), rtol=1e-12)


def test_impact_speed_is_the_wall_speed_when_the_drum_turns_fast():
    # Omega = 3 sqrt(g/d) at H = 10 d: the wall moves at 30 sqrt(g d) = 5.15 m/s, faster than the fall
    speed = physics.impact_speed_si(diameter_m=0.003, drum_radius=10.0, omega=3.0)
    assert_allclose(speed, 30 * math.sqrt(9.81 * 0.003), rtol=1e-12)


def test_contact_times_of_the_scenes_grains():
    times = physics.contact_times(diameter_m=0.003, density_kg_m3=7800.0, youngs_modulus_pa=5.0e6, poisson_ratio=0.3,
                                  timestep_fraction=0.06, impact_speed_m_s=1.0)
    assert_allclose(times.timestep_si, 0.06 * 3.24265e-4, rtol=1e-5)
    assert_allclose(times.hertz_time_si, 6.36621e-4, rtol=1e-5)


@pytest.mark.parametrize(("half_angle", "fill"), [(math.pi / 2, 0.5), (math.pi, 1.0), (0.0, 0.0)])
def test_segment_fill_limits(half_angle, fill):
    assert_allclose(physics.segment_fill(half_angle), fill, atol=1e-15)


def test_half_disc_centroid():
    # The centroid of a half disc lies 4 / (3 pi) radii from the centre.
    assert_allclose(physics.segment_centroid_distance(math.pi / 2), 4 / (3 * math.pi), rtol=1e-14)


@pytest.mark.parametrize("fill", [0.05, 0.3, 0.5, 0.75, 0.95])
def test_segment_half_angle_inverts_segment_fill(fill):
    assert_allclose(physics.segment_fill(physics.segment_half_angle(fill)), fill, rtol=1e-12)


@pytest.mark.parametrize("fill", [0.1, 0.35, 0.5, 0.8])
@pytest.mark.parametrize("radius", [10.0, 75.0])
def test_fill_from_centroid_of_a_level_bed(fill, radius):
    # Grain centres fill the segment of the disc of radius H - 1/2 whose chord
    # lies half a diameter below the free surface of the requested fill.
    surface = radius * math.cos(physics.segment_half_angle(fill))  # distance to the bed side
    rho = radius - 0.5
    alpha = math.acos((surface + 0.5) / rho)
    distance = physics.segment_centroid_distance(alpha) * rho
    assert_allclose(physics.fill_from_centroid(distance, drum_radius=radius), fill, rtol=1e-9)


def test_fill_from_centroid_refuses_a_centroid_outside_the_drum():
    with pytest.raises(ValueError, match="distance=12.0 must lie strictly inside"):
        physics.fill_from_centroid(12.0, drum_radius=10.0)


def test_particle_count_of_a_half_filled_drum():
    # nu W (f pi H^2 - delta 2 alpha H) / (pi / 6) with alpha = pi/2 for a half fill
    expected = 0.517 * 2.33 * (0.5 * math.pi * 400 - 0.215 * math.pi * 20) * 6 / math.pi
    assert physics.particle_count(packing=0.517, thickness=2.33, fill_fraction=0.5, radius=20.0) == round(expected)


def test_packing_for_fill_is_the_packing_unchanged_when_the_fill_was_right():
    assert physics.packing_for_fill(0.517, radius=20.0, requested=0.5, settled=0.5) == pytest.approx(0.517, rel=1e-14)


def test_packing_for_fill_hand_worked_for_a_half_filled_drum():
    # H = 20 d, fill 0.5: alpha = pi/2, A = 0.5 pi 400 = 628.319, L = pi 20 = 62.832, A - 0.215 L = 614.810.
    # Settled to 0.45: 2a - sin 2a = 0.9 pi gives a = 1.49211; A = 565.487, L = 59.684, A - 0.215 L = 552.655.
    got = physics.packing_for_fill(0.52, radius=20.0, requested=0.5, settled=0.45)
    assert_allclose(got, 0.52 * 614.810 / 552.655, rtol=2e-6)


def test_packing_for_fill_recovers_the_packing_a_bed_really_had():
    """Grains sized with one packing that pack at another settle lower; the advice gives that other packing."""
    from scipy.optimize import brentq

    radius, thickness, fill = 20.0, 2.33, 0.5
    grains = physics.particle_count(packing=0.517, thickness=thickness, fill_fraction=fill, radius=radius)
    true_packing = 0.56
    # the fill at which `grains` packed at `true_packing` fill the drum
    settled = brentq(lambda f: true_packing * thickness * physics.packed_area(f, radius) * 6.0 / math.pi - grains,
                     0.1, 0.9, xtol=1e-14)
    assert settled < fill
    got = physics.packing_for_fill(0.517, radius=radius, requested=fill, settled=settled)
    assert_allclose(got, true_packing, rtol=1e-3)  # the grain count was rounded to an integer


def test_docstring_examples():
    import doctest

    assert doctest.testmod(physics).failed == 0
