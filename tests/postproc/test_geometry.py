"""Drum geometry, the free surface and the bed-rotation fit, on frames with a known answer."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from postproc.errors import GeometryError, SurfaceNotFoundError
from postproc.geometry import DrumGeometry, FreeSurface, PlaneFrame, find_free_surface, fit_bed_rotation, strip_sampled_width
from postproc.synthetic import SyntheticDrum

SEED = 424242


def test_from_scene_reads_the_derived_block(smoke_dir):
    g = DrumGeometry.from_scene(smoke_dir)  # the run directory works too
    assert g.grain_diameter_si == 0.003
    assert (g.drum_radius, g.thickness, g.omega, g.axis) == (10.0, 2.33, 0.03, "z")
    assert_allclose(g.timestep_si, 1.9455878918535943e-05)
    assert_allclose(g.velocity_unit_si, math.sqrt(9.81 * 0.003))
    assert g.dump_columns[-1] == "radius"


@pytest.mark.parametrize(
    ("content", "message"),
    [(None, "scene.json: not found"), ("{not json", "scene.json: not JSON"), ('{"scene": {}}', "no 'derived' block"),
     ('{"derived": {"gravity_si": 9.81}}', "scene.json: derived.grain_diameter_si is missing$"),
     ('{"derived": {"grain_diameter_si": "3 mm"}}', "scene.json: derived.grain_diameter_si is '3 mm'; expected a number$")],
)
def test_bad_scene(tmp_path, content, message):
    path = tmp_path / "scene.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(GeometryError, match=message):
        DrumGeometry.from_scene(path)


@pytest.mark.parametrize(("axis", "gravity"), [("z", (0, -1, 0)), ("x", (0, 0, -1)), ("y", (1, 0, 0)), ("z", (0.2, -1, 0))])
def test_plane_basis_is_right_handed_with_up_against_gravity(axis, gravity):
    g = DrumGeometry.from_flags(0.002, center_si=(0.1, -0.2), axis=axis, gravity_direction=gravity)
    h, up, a = g.basis
    assert_allclose(np.cross(h, up), a, atol=1e-15)
    assert np.dot(up, gravity) < 0
    assert_allclose(np.dot(up, a), 0, atol=1e-15)
    # The centre's two coordinates are the ones across the axis, in xyz order.
    assert g.axis_point_si[{"x": 0, "y": 1, "z": 2}[axis]] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(grain_diameter_si=0.0), "grain_diameter_si"),
        (dict(grain_diameter_si=0.003, gravity_direction=(0, 0, -1)), "along the drum axis"),
        (dict(grain_diameter_si=0.003, axis="w"), "axis"),
        (dict(grain_diameter_si=0.003, thickness=-1.0), "thickness"),
    ],
)
def test_bad_geometry(kwargs, message):
    with pytest.raises(GeometryError, match=message):
        DrumGeometry(**kwargs)


def _planes(drum, n, seed=SEED):
    rng = np.random.default_rng(seed)
    return [PlaneFrame(**drum.sample_frame(rng)) for _ in range(n)]


@pytest.mark.parametrize("sense", [1, -1])
@pytest.mark.parametrize("theta_deg", [25.0, 40.0])
def test_surface_angle_offset_and_downhill(sense, theta_deg):
    drum = SyntheticDrum(theta_deg=theta_deg, rotation_sense=sense, offset=1.0)
    planes = _planes(drum, 40)
    surfaces = [find_free_surface(p, drum.thickness, 8.0) for p in planes]
    theta = np.array([s.theta_deg for s in surfaces])
    offset = np.array([s.offset for s in surfaces])
    # Measured over 100 frames of these random (Poisson) packings, noisier than
    # a real one: per-frame scatter 2.4-3.2 deg and 0.2 d, mean angle unbiased
    # within 0.6 deg, surface 0.13-0.16 d low. Tolerances: 3 standard errors.
    assert_allclose(theta.mean(), theta_deg, atol=1.4)
    assert theta.std() < 4.0
    assert_allclose(offset.mean(), 1.0 - 0.15, atol=0.12)
    truth = drum.surface()
    for s in surfaces:
        # e_x points downhill (along gravity's in-plane direction), e_z out of the bed.
        assert s.tangent[1] < 0 and s.normal[1] > 0
        assert s.downhill_sign == truth.downhill_sign == (-1 if sense > 0 else 1)


def test_saltating_grains_do_not_move_the_surface():
    calm = SyntheticDrum(n_saltating=0)
    busy = replace(calm, n_saltating=20)  # a cloud: 20 grains over the middle 16 d
    theta_calm = np.mean([find_free_surface(p, 3.0, 8.0).theta_deg for p in _planes(calm, 15)])
    busy_surfaces = [find_free_surface(p, 3.0, 8.0) for p in _planes(busy, 15)]
    assert_allclose(np.mean([s.theta_deg for s in busy_surfaces]), theta_calm, atol=0.7)
    assert_allclose(np.mean([s.offset for s in busy_surfaces]), 0.0, atol=0.15)


def test_warm_start_agrees_with_a_cold_start():
    drum = SyntheticDrum()
    planes = _planes(drum, 10)
    cold = [find_free_surface(p, 3.0, 8.0) for p in planes]
    warm = [find_free_surface(p, 3.0, 8.0, initial=c) for p, c in zip(planes, cold)]
    assert_allclose([w.theta_deg for w in warm], [c.theta_deg for c in cold], atol=1.0)


def test_no_surface_in_an_empty_centre():
    drum = SyntheticDrum()
    rng = np.random.default_rng(SEED)
    p = drum.sample_frame(rng)
    keep = np.abs(p["X"]) > 0.7 * drum.drum_radius
    plane = PlaneFrame(**{k: v[keep] for k, v in p.items()}, label="run/drum.5.lammpsdump frame 0 (step 5)")
    with pytest.raises(SurfaceNotFoundError, match=r"run/drum.5.lammpsdump frame 0 \(step 5\): no free surface"):
        find_free_surface(plane, 3.0, 8.0)


def _rigid_plane(omega, creep=0.0, sense=1):
    drum = SyntheticDrum(bed_omega=abs(omega), rotation_sense=sense, temperature_surface=0.0, n_saltating=0)
    p = drum.sample_frame(np.random.default_rng(SEED))
    surface = drum.surface()
    x, z = surface.coordinates(p["X"], p["Y"])
    flow = drum.flow_velocity(z)
    # Remove the prescribed flow, then add a creep along e_x that decays with depth.
    c = creep * np.exp(z / 2.0)
    p["VX"] += (c - flow) * surface.tangent[0]
    p["VY"] += (c - flow) * surface.tangent[1]
    return PlaneFrame(**p), surface, z


@pytest.mark.parametrize("sense", [1, -1])
def test_rigid_rotation_is_fitted_exactly(sense):
    plane, surface, z = _rigid_plane(0.025, sense=sense)
    deep = z < -8
    assert_allclose(fit_bed_rotation(plane, deep), sense * 0.025, rtol=1e-12)
    assert_allclose(fit_bed_rotation(plane, deep, surface), sense * 0.025, rtol=1e-12)


def test_creep_biases_the_torque_fit_but_not_the_normal_fit():
    plane, surface, z = _rigid_plane(0.025, creep=0.5)
    deep = z < -8
    assert_allclose(fit_bed_rotation(plane, deep, surface), 0.025, rtol=1e-12)
    torque = fit_bed_rotation(plane, deep)
    assert torque < 0.025 * (1 - 1e-3)  # creep downhill reads as a slower bed


def test_strip_width_inside_the_drum():
    z = np.array([0.0, -9.0, -9.9, -10.5])
    assert_allclose(strip_sampled_width(z, 0.0, 3.0, 10.0), [6.0, 6.0, 2 * math.sqrt(100 - 98.01), 0.0])
    assert_allclose(strip_sampled_width(z, 0.0, 5.0, 10.0)[1], 2 * math.sqrt(19.0))
    assert_allclose(strip_sampled_width(z, 0.0, 3.0, None), 6.0)


def test_surface_frame_coordinates():
    s = FreeSurface.from_angle(math.radians(30.0), 2.0)
    assert_allclose(s.theta_deg, 30.0)
    x, z = s.coordinates(*(s.origin + 3.0 * s.tangent - 1.5 * s.normal))
    assert_allclose((x, z), (3.0, -1.5), atol=1e-14)
    assert json.dumps(float(s.theta))  # plain floats for the sidecar
