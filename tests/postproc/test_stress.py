"""Coarse-grained stress: branch spreading, a hand-built contact list, lattice beds in balance, the CSV.

The lattice beds are built here with a known stress: grains on a simple cubic
lattice aligned with a free surface at angle theta in a drum, each column a
chain of vertical contacts carrying the weight of the grains above (with
the downhill part less what the end walls carry), and lateral contacts
carrying the hydrostatic pressure at the grain's depth. Every grain is in
force balance. Each frame shifts the lattice by a random fraction of a
diameter, so that averaged in the window's mean-surface frame the stress is
the smooth overburden.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from drumflow_base.profile_table import PROFILE_COLUMNS, read_profile_table
from postproc.contacts import PAIR_COLUMNS, WALL_COLUMNS, ContactFrame
from postproc.dumps import DumpFrame, FrameHeader, expand_dump_paths, read_dumps
from postproc.errors import SettingsError
from postproc.geometry import DrumGeometry
from postproc.kernels import make_kernel
from postproc.profiles import ProfileSettings
from postproc.stress import (
    STRESS_COLUMNS,
    StressError,
    branch_weights,
    coarse_grain_stress_frames,
    contact_stress,
    density_from_scene,
    friction_from_scene,
    point_weights,
    side_force_above,
    write_stress_profile,
)

D_SI = 0.003
G_SI = 9.81
DENSITY_SI = 2500.0
FORCE_UNIT = DENSITY_SI * G_SI * D_SI**3
MASS = math.pi / 6.0  # a grain of diameter d, in rho_p d^3


# --- spreading -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["heaviside", "gaussian"])
@settings(max_examples=40, deadline=None)
@given(z1=st.floats(-6, -1), dz=st.floats(-1, 1), x1=st.floats(-2, 2), dx=st.floats(-1, 1))
def test_a_branch_inside_the_strip_is_spread_whole(name, z1, dz, x1, dx):
    kernel = make_kernel(name, 0.5)
    centers = np.arange(-12.25, 4.0, 0.25)
    c, b, w = branch_weights(kernel, np.array([z1]), np.array([z1 - dz]), np.array([x1]), np.array([x1 - dx]), 3.0,
                             centers, 0.25)
    assert_allclose(np.sum(w) * 0.25, 1.0, rtol=0, atol=1e-6 if name == "gaussian" else 1e-12)


def test_a_branch_half_out_of_the_strip_counts_half():
    kernel = make_kernel("heaviside", 0.5)
    centers = np.array([-0.75, -0.25])
    # Along x from x = 2.5 to 3.5 at depth -0.6: half inside |x| <= 3, all in the bin at -0.75.
    c, b, w = branch_weights(kernel, np.array([-0.6]), np.array([-0.6]), np.array([3.5]), np.array([2.5]), 3.0,
                             centers, 0.5)
    assert b.tolist() == [0] and w.tolist() == pytest.approx([0.5 / 0.5])
    # A slanted one from (x, z) = (2, -1) to (4, 0): inside for s <= 1/2, i.e. z from -1 to -0.5.
    c, b, w = branch_weights(kernel, np.array([0.0]), np.array([-1.0]), np.array([4.0]), np.array([2.0]), 3.0,
                             centers, 0.5)
    assert_allclose(np.bincount(b, w, 2), [1.0, 0.0], atol=1e-12)


def test_point_weights_add_up_to_one():
    kernel = make_kernel("gaussian", 0.5)
    centers = np.arange(-10.0, 2.0, 0.25)
    p, b, w = point_weights(kernel, np.array([-3.1, -4.0]), centers, 0.25)
    assert_allclose(np.bincount(p, w) * 0.25, [1.0, 1.0], atol=1e-6)
    p, b, w = point_weights(make_kernel("heaviside", 0.5), np.array([-3.1]), np.array([-3.25, -2.75]), 0.5)
    assert b.tolist() == [0] and w.tolist() == [2.0]


def test_a_hand_built_contact_list_gives_its_stress():
    """Three contacts, each wholly in one bin of width 1, with forces and branches by hand."""
    kernel = make_kernel("heaviside", 1.0)
    centers = np.array([-1.5, -0.5])
    z1 = np.array([-0.2, -0.4, -1.1])
    z2 = np.array([-0.8, -0.4, -1.9])
    x1 = np.array([0.0, 0.5, 1.0])
    x2 = np.array([0.0, -0.5, 1.0])
    branch = np.column_stack([x1 - x2, z1 - z2, [0.0, 0.0, 0.0]])
    force = np.array([[0.1, 2.0, 0.0], [1.5, 0.0, 0.0], [-0.3, 4.0, 0.2]])
    out = contact_stress(kernel, z1, z2, x1, x2, force, branch, 3.0, centers, 1.0)
    top = force[0, :, None] * branch[0, None, :] + force[1, :, None] * branch[1, None, :]
    bottom = force[2, :, None] * branch[2, None, :]
    assert_allclose(out[1], top, atol=1e-12)  # bin of width 1: per unit depth = the sum itself
    assert_allclose(out[0], bottom, atol=1e-12)
    assert out[1, 1, 1] == pytest.approx(2.0 * 0.6)  # f_z l_z of the vertical contact
    assert out[1, 0, 0] == pytest.approx(1.5 * 1.0)
    assert out[0, 0, 1] == pytest.approx(-0.3 * 0.8)  # f_x l_z: x-momentum across z planes


def test_side_force_counts_what_crosses_the_strip_sides_above_each_depth():
    centers = np.array([-2.0, -1.0, 0.0])
    # Grain 1 inside at x = 2.5, grain 2 outside at 3.5, crossing x = 3 at z = -1.25; force on 1: +2 along x.
    # Grain 2 inside at x = -2.8, grain 1 outside at -3.4, crossing at z = -0.2; force on 1 (outside): +1.
    out = side_force_above(np.array([-1.0, -0.1]), np.array([-1.5, -0.3]), np.array([2.5, -3.4]),
                           np.array([3.5, -2.8]), np.array([2.0, 1.0]), 3.0, centers)
    assert_allclose(out, [2.0 - 1.0, -1.0, 0.0])


# --- lattice beds ------------------------------------------------------------------------


def lattice_bed(theta_deg=35.0, radius=12.0, gap=3, periodic=True, alpha=0.0, n_frames=40, seed=7):
    """Frames, pair and wall contact frames and the geometry of a lattice bed in force balance."""
    rng = np.random.default_rng(seed)
    theta = math.radians(theta_deg)
    t = np.array([math.cos(theta), -math.sin(theta), 0.0])  # downhill, towards +X
    n = np.array([math.sin(theta), math.cos(theta), 0.0])  # out of the bed
    e_a = np.array([0.0, 0.0, 1.0])
    sin, cos = math.sin(theta), math.cos(theta)
    box_lo = np.array([-(radius + 0.5), -(radius + 0.5), 0.0]) * D_SI
    box_hi = np.array([radius + 0.5, radius + 0.5, gap]) * D_SI
    boundary = "ff ff pp" if periodic else "ff ff ff"
    columns = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")
    span = int(radius) + 2
    I, J, L = np.meshgrid(np.arange(-span, span + 1), np.arange(span + 1), np.arange(gap), indexing="ij")
    frames, pairs, walls = [], [], []
    for k in range(n_frames):
        ox, oz = rng.uniform(0.0, 1.0, 2)
        x, z = I + ox, -(J + 0.5) + oz
        pos = x[..., None] * t + z[..., None] * n + (L + 0.5)[..., None] * e_a
        present = np.hypot(pos[..., 0], pos[..., 1]) <= radius - 0.5
        index = np.where(present, np.cumsum(present.ravel()).reshape(present.shape) - 1, -1)
        top = np.where(present, J, span + 1).min(axis=1, keepdims=True)  # the column's top layer
        above = J - top  # grains above in the column
        pressure = (J + 0.5) * MASS * cos  # the overburden at the grain's centre
        wall_layer = np.zeros_like(present) if periodic else (L == 0) | (L == gap - 1)
        share = np.where(wall_layer, alpha, 0.0)
        rows = []  # (grain 1 indices, grain 2 indices, force on grain 1 in the lab)

        def link(one, two, force, present=present, index=index, rows=rows):
            ok = present[one] & present[two]
            rows.append((index[one][ok], index[two][ok], force[ok]))

        vertical = (-(above + 1) * (1.0 - share) * MASS * sin)[..., None] * t + ((above + 1) * MASS * cos)[..., None] * n
        link((slice(None), slice(0, -1), slice(None)), (slice(None), slice(1, None), slice(None)), vertical[:, :-1])
        lateral = pressure[..., None] * t
        link((slice(1, None), slice(None), slice(None)), (slice(0, -1), slice(None), slice(None)), lateral[1:])
        axial = pressure[..., None] * e_a
        link((slice(None), slice(None), slice(1, None)), (slice(None), slice(None), slice(0, -1)), axial[:, :, 1:])
        if periodic:
            link((slice(None), slice(None), slice(0, 1)), (slice(None), slice(None), slice(gap - 1, gap)),
                 axial[:, :, :1])
        flat = pos[present]
        one = np.concatenate([r[0] for r in rows])
        two = np.concatenate([r[1] for r in rows])
        force = np.concatenate([r[2] for r in rows])
        p1, p2 = flat[one], flat[two]
        step = 1000 + 100 * k
        header = FrameHeader(path=Path("lattice"), frame_in_file=k, step=step, natoms=len(flat),
                             box_lo_si=tuple(box_lo), box_hi_si=tuple(box_hi), boundary=boundary, columns=columns,
                             kind="text", data_start=0, data_stop=0)
        velocity = rng.normal(0.0, 1e-3, flat.shape) * math.sqrt(G_SI * D_SI)
        frames.append(DumpFrame(header=header, index=k, ids=np.arange(1, len(flat) + 1), positions_si=flat * D_SI,
                                velocities_si=velocity, radii_si=np.full(len(flat), 0.5 * D_SI)))
        table = np.column_stack([p1 * D_SI, p2 * D_SI, np.zeros((one.size, 3)), force * FORCE_UNIT,
                                 0.5 * (p1 + p2) * D_SI])
        pairs.append(ContactFrame("pair", step, f"lattice frame {k}", box_lo, box_hi, boundary,
                                  {name: table[:, c].copy() for c, name in enumerate(PAIR_COLUMNS)}))
        on_wall = present & wall_layer
        inward = np.where(L == 0, 1.0, -1.0)[on_wall]
        wall_force = ((-share * MASS * sin)[on_wall][:, None] * t + (inward * pressure[on_wall])[:, None] * e_a)
        grain = pos[on_wall]
        point = grain.copy()
        point[:, 2] = np.where(L[on_wall] == 0, 0.0, gap)
        mesh = np.where(L[on_wall] == 0, 0.0, 1.0)
        table = np.column_stack([point * D_SI, grain * D_SI, mesh, np.zeros(mesh.size), index[on_wall] + 1.0,
                                 wall_force * FORCE_UNIT])
        walls.append(ContactFrame("wall", step, f"lattice frame {k}", box_lo, box_hi, boundary,
                                  {name: table[:, c].copy() for c, name in enumerate(WALL_COLUMNS)}))
    geometry = DrumGeometry(grain_diameter_si=D_SI, thickness=None if periodic else float(gap), drum_radius=radius,
                            timestep_si=1e-5)
    return frames, pairs, (None if periodic else walls), geometry


LATTICE_SETTINGS = ProfileSettings(surface_reference="mean", start_frame=0, n_blocks=8, z_top=2.0)
# A Gaussian of one diameter smooths the lattice's layering away in each frame (its period-1
# component by exp(-2 pi^2) ~ 3e-9), so the errors are small; with the 0.5 d bins the layering
# survives in each frame and only the random shifts average it (errors about 15% at 40 frames).
KERNELS = {"gaussian": {"kernel": "gaussian", "kernel_width": 1.0, "spacing": 0.5}, "heaviside": {}}


@pytest.fixture(scope="module", params=sorted(KERNELS))
def hydrostatic(request):
    frames, pairs, walls, geometry = lattice_bed(periodic=True)
    settings = ProfileSettings(surface_reference="mean", start_frame=0, n_blocks=8, z_top=2.0, **KERNELS[request.param])
    return coarse_grain_stress_frames(frames, pairs, geometry, density_si=DENSITY_SI, settings=settings,
                                      wall_contacts=walls)


@pytest.fixture(scope="module")
def walled():
    frames, pairs, walls, geometry = lattice_bed(periodic=False, alpha=0.6)
    return coarse_grain_stress_frames(frames, pairs, geometry, density_si=DENSITY_SI, settings=LATTICE_SETTINGS,
                                      wall_contacts=walls)


def bed_rows(profile, top=-3.0, bottom=-8.0):
    return (profile.z < top) & (profile.z > bottom)


def test_hydrostatic_bed_pressure_equals_the_overburden(hydrostatic):
    profile, stress = hydrostatic
    rows = bed_rows(profile)
    theta = math.radians(profile.theta_deg)
    overburden = stress["weight_downhill"] / math.sin(theta)  # the weight of the grains above, per unit area
    expected = math.cos(theta) * overburden
    for name in ("pressure", "normal_stress", "stress_xx", "stress_aa"):
        err = stress[f"{name}_err"][rows]
        deviation = np.abs(stress[name][rows] - expected[rows])
        assert np.all(deviation < 4.0 * err + 0.01 * expected[rows]), name
    assert np.all(stress["pressure"][rows] > 1.0)  # not trivially zero
    assert np.median(stress["pressure_err"][rows] / stress["pressure"][rows]) < 0.2
    deviation = np.abs(stress["shear_stress"][rows] - stress["weight_downhill"][rows])
    assert np.all(deviation < 4.0 * stress["shear_stress_err"][rows] + 0.01 * stress["weight_downhill"][rows])
    assert np.all(np.abs(stress["pressure_kinetic"][rows]) < 1e-5)


def test_hydrostatic_bed_closes_its_momentum_balance(hydrostatic):
    profile, stress = hydrostatic
    balance = stress.metadata["momentum_balance"]["all"]
    assert balance["rows"] > 10
    assert balance["chi2_dof"] < 4.0 and balance["median_relative"] < 0.02
    assert np.all(stress["wall_share"] == 0.0)
    assert abs(profile.theta_deg - 35.0) < 0.5
    rows = bed_rows(profile)  # the lateral contacts push both sides alike: nothing through the sides
    assert np.all(np.abs(stress["side_load_downhill"][rows]) < 4.0 * stress["side_load_downhill_err"][rows] + 0.01)


def test_end_walls_carry_their_known_share(walled):
    profile, stress = walled
    rows = bed_rows(profile)
    # Two of the three layers touch a wall, each wall grain held back by 0.6 of its downhill weight.
    share = 2.0 / 3.0 * 0.6
    err = stress["wall_share_err"][rows]
    assert np.all(np.abs(stress["wall_share"][rows] - share) < 4.0 * err + 0.01)
    assert_allclose(stress["shear_stress"][rows], (1.0 - share) * stress["weight_downhill"][rows], rtol=0.03)
    balance = stress.metadata["momentum_balance"]["all"]
    assert balance["chi2_dof"] < 4.0 and balance["median_relative"] < 0.03
    assert np.all(stress["wall_shear_traction"][rows] < 0)  # the walls hold the grains back
    # The walls' normal stress is the pressure at the grains' depth.
    theta = math.radians(profile.theta_deg)
    expected = math.cos(theta) * stress["weight_downhill"] / math.sin(theta)
    deviation = np.abs(stress["wall_pressure"][rows] - expected[rows])
    assert np.all(deviation < 4.0 * stress["wall_pressure_err"][rows] + 0.02 * expected[rows])


def test_balance_residual_shows_a_missing_wall(walled):
    """Leaving out the wall contacts must break the balance: the check can fail."""
    frames, pairs, walls, geometry = lattice_bed(periodic=False, alpha=0.6)
    _, stress = coarse_grain_stress_frames(frames, pairs, geometry, density_si=DENSITY_SI, settings=LATTICE_SETTINGS)
    balance = stress.metadata["momentum_balance"]["all"]
    assert balance["median_relative"] > 0.2 and balance["chi2_dof"] > 25.0


# --- the kinetic part, the table, the errors ------------------------------------------------


@pytest.fixture(scope="module")
def synthetic_stress(synthetic_run):
    """The synthetic drum's frames, with empty contact lists at every frame: the stress is its kinetic part."""
    root = synthetic_run["binary"]
    geometry = DrumGeometry.from_scene(root / "scene.json")
    frames = list(read_dumps(expand_dump_paths([root / "dumps"]), reader="binary", columns=geometry.dump_columns))
    profile, stress = coarse_grain_stress_frames(frames, _no_contacts(frames), geometry, density_si=DENSITY_SI)
    return frames, geometry, profile, stress


def _no_contacts(frames, kind="pair"):
    columns = PAIR_COLUMNS if kind == "pair" else WALL_COLUMNS
    return [ContactFrame(kind, f.step, f.label, np.zeros(3), np.ones(3), "ff ff ff",
                         {name: np.zeros(0) for name in columns}) for f in frames]


def test_kinetic_pressure_is_nu_times_the_temperature(synthetic_stress):
    frames, geometry, profile, stress = synthetic_stress
    assert stress.metadata["frames_used"] == profile.metadata["frames_used"]
    assert_allclose(stress["pressure_kinetic"], profile.temperature * profile.volume_fraction, rtol=1e-9, atol=1e-14)
    assert_allclose(stress["pressure"], stress["pressure_kinetic"], rtol=1e-12)


def test_the_table_appends_the_stress_columns(synthetic_stress, tmp_path):
    frames, geometry, profile, stress = synthetic_stress
    csv_path, json_path = write_stress_profile(profile, stress, tmp_path / "p.csv")
    header = csv_path.read_text().splitlines()[0].split(",")
    assert tuple(header[: len(PROFILE_COLUMNS)]) == PROFILE_COLUMNS
    assert tuple(header[-len(STRESS_COLUMNS):]) == STRESS_COLUMNS
    table = read_profile_table(csv_path, STRESS_COLUMNS, require_sidecar=True)  # every value finite
    assert table.n_rows == profile.z.size and "stress" in table.sidecar
    assert set(table["stress_resolved"]) <= {0.0, 1.0}


def test_contact_frames_outside_the_window_are_refused(synthetic_stress):
    frames, geometry, profile, _ = synthetic_stress
    early = _no_contacts(frames[:3])
    with pytest.raises(StressError, match="no grain-grain contact frame inside the averaging window"):
        coarse_grain_stress_frames(frames, early, geometry, density_si=DENSITY_SI, profile=profile)
    with pytest.raises(StressError, match="no end-wall contact frame at step"):
        coarse_grain_stress_frames(frames, _no_contacts(frames), geometry, density_si=DENSITY_SI, profile=profile,
                                   wall_contacts=_no_contacts(frames[:-1], "wall"))
    with pytest.raises(SettingsError, match="density_si=0"):
        coarse_grain_stress_frames(frames, _no_contacts(frames), geometry, density_si=0, profile=profile)
    with pytest.raises(StressError, match="not those of the profile"):
        coarse_grain_stress_frames(frames[1:], _no_contacts(frames), geometry, density_si=DENSITY_SI, profile=profile)


def test_density_and_friction_come_from_the_scene_json(smoke_dir, tmp_path):
    assert density_from_scene(smoke_dir) == 7800.0
    assert friction_from_scene(smoke_dir / "scene.json") == (0.4, 0.3)
    (tmp_path / "scene.json").write_text('{"scene": {"friction": {"particle_particle": 0.5}}, "derived": {}}')
    assert friction_from_scene(tmp_path) == (0.5, None)  # no end-wall friction: periodic or frictionless walls
    with pytest.raises(StressError, match=r"scene.json: derived.particle_density_si is missing$"):
        density_from_scene(tmp_path)
    (tmp_path / "scene.json").write_text('{"scene": {}, "derived": {}}')
    with pytest.raises(StressError, match=r"scene.json: scene.friction.particle_particle is missing$"):
        friction_from_scene(tmp_path)
