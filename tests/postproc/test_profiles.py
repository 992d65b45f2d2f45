"""Synthetic drums with prescribed profiles must come back out of the coarse-graining.

The truth is the prescribed profile smoothed by the same kernel, computed by
quadrature in :meth:`SyntheticDrum.expected_profile`, and shifted by the
measured surface offset (the surface search is tested on its own in
test_geometry.py). Tolerances are a few block standard errors plus
a small relative allowance, from the deviations measured when this was
written (given per test).
"""

import json
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose

from model.profile_fit import fit_profile_file
from postproc.dumps import read_dumps
from postproc.errors import EmptyStripError, SettingsError
from postproc.geometry import DrumGeometry
from postproc.kernels import make_kernel
from postproc.profiles import PROFILE_COLUMNS, ProfileSettings, coarse_grain, coarse_grain_dumps, noise_floor
from postproc.synthetic import SyntheticDrum

SEED = 99991


@pytest.fixture(scope="module")
def frames(synthetic_run):
    return list(read_dumps([synthetic_run["binary"] / "dumps"]))


@pytest.fixture(scope="module")
def geometry(synthetic_run):
    return DrumGeometry.from_scene(synthetic_run["binary"] / "scene.json")


def _truth(drum, profile, kernel, quantity):
    shift = profile.metadata["surface_offset"] - drum.offset
    return drum.expected_profile(kernel, profile.z + shift, quantity)


def _check(measured, err, truth, select, n_err, rel):
    dev = np.abs(measured[select] - truth[select])
    allowed = n_err * err[select] + rel * np.abs(truth[select])
    assert np.all(dev <= allowed), f"worst: {np.max(dev - allowed):.3g} beyond the tolerance"


@pytest.mark.parametrize("reference", ["frame", "mean"])
@pytest.mark.parametrize("kernel_name", ["heaviside", "gaussian"])
def test_prescribed_profiles_come_back(drum, frames, geometry, kernel_name, reference):
    settings = ProfileSettings(kernel=kernel_name, kernel_width=0.5, surface_reference=reference)
    profile = coarse_grain(frames, geometry, settings)
    kernel = make_kernel(kernel_name, 0.5)
    z = profile.z
    md = profile.metadata
    # Theta and the bed rotation (measured: 40.5 +- 0.4 deg, 0.02001 +- 0.00005).
    assert abs(md["theta_deg"] - drum.theta_deg) <= 3 * md["theta_err_deg"] + 0.3
    assert abs(md["bed_omega"] - drum.bed_omega) <= 4 * md["bed_omega_err"]
    assert md["rotation_sense"] == "counter-clockwise"
    # The 3-frame transient is cut, and not much more (measured: 25 of 60).
    assert 5 <= md["window"]["start_frame"] <= 30
    # Volume fraction: two plateaus, 0.6 in the bed and 0.5 in the layer
    # (measured: within 2.7 errors, 0.04 at worst).
    nu = _truth(drum, profile, kernel, "volume_fraction")
    bed = (z > -13) & (z < -4.5)
    layer = (z > -2.5) & (z < -1.0)
    _check(profile.volume_fraction, profile.volume_fraction_err, nu, bed | layer, 4.0, 0.01)
    assert_allclose(np.mean(profile.volume_fraction[bed]), 0.6, atol=0.01)
    assert_allclose(np.mean(profile.volume_fraction[layer]), 0.5, atol=0.015)
    # Velocity relative to the bed: linear layer plus exponential creep
    # (measured: within 3 errors), and in the lab frame.
    flowing = (z > -12) & (z < -0.5)
    v_rel = _truth(drum, profile, kernel, "velocity_rel")
    _check(profile.velocity_rel, profile.velocity_rel_err, v_rel, flowing, 4.0, 0.02)
    v_lab = _truth(drum, profile, kernel, "velocity")
    _check(profile.velocity, profile.velocity_err, v_lab, flowing, 4.0, 0.02)
    # Granular temperature (measured: 5% high with the mean surface, 10-13%
    # high with per-frame surfaces, whose jitter adds to the variance).
    temp = _truth(drum, profile, kernel, "temperature")
    _check(profile.temperature, profile.temperature_err, temp, (z > -10) & (z < -0.5), 4.0, 0.08 if reference == "mean" else 0.18)


def test_creep_is_resolved_over_decades_down_to_the_floor(synthetic_profile):
    p = synthetic_profile
    floor = p.noise_floor
    top = np.max(p.velocity_rel[p.z < 0])
    assert floor < 2e-3
    assert np.log10(top / floor) > 3.0
    md = p.metadata
    assert md["noise_floor"] == max(md["noise_floor_statistical"], md["noise_floor_systematic"])
    # Subtracting the nominal rotation (0.3% faster than the bed here) leaves a
    # false creep growing with depth, (Omega_nominal - Omega_bed) |z + z0|, on
    # average: each bin weights the frames' fitted rates (scatter 1.3% per
    # frame in this noisy bed) a little differently.
    deep = p.z < -10
    lever = np.abs(p.z[deep] + md["surface_offset"])
    difference = p.velocity_rel_nominal[deep] - p.velocity_rel[deep]
    assert np.all(difference > 0)
    assert_allclose(np.mean(difference / lever), md["omega"] - md["bed_omega"], rtol=0.5)


def test_text_through_mdanalysis_gives_the_binary_profiles(synthetic_run, synthetic_profile):
    root = synthetic_run["text"]
    text = coarse_grain_dumps([root / "dumps"], DrumGeometry.from_scene(root / "scene.json"), reader="mdanalysis")
    b = synthetic_profile
    assert text.metadata["reader"] == "mdanalysis" and b.metadata["reader"] == "binary"
    assert text.metadata["window"] == b.metadata["window"]
    assert_allclose(text.z, b.z)
    # 6 significant digits in the text dumps: profiles agree to 1e-4 of their errors' scale.
    assert_allclose(text.velocity, b.velocity, rtol=0, atol=1e-3 * np.max(b.velocity_err))
    assert_allclose(text.velocity_rel, b.velocity_rel, rtol=0, atol=1e-3 * np.max(b.velocity_rel_err))
    assert_allclose(text.volume_fraction, b.volume_fraction, rtol=0, atol=1e-4)
    assert_allclose(text.temperature, b.temperature, rtol=1e-3, atol=1e-7)
    assert_allclose(text.metadata["theta_deg"], b.metadata["theta_deg"], atol=1e-3)


def test_other_axis_gravity_and_rotation_sense(tmp_path):
    """Drum axis along x, gravity along -z, turning clockwise, axis off the origin."""
    drum = SyntheticDrum(axis="x", gravity_direction=(0.0, 0.0, -1.0), axis_point_si=(0.01, 0.2, -0.1), rotation_sense=-1, theta_deg=35.0)
    drum.write_dumps(tmp_path, 50, seed=SEED, kind="binary", transient_frames=2.0)
    profile = coarse_grain_dumps([tmp_path / "dumps"], DrumGeometry.from_scene(tmp_path), ProfileSettings(start_frame=15))
    md = profile.metadata
    assert md["rotation_sense"] == "clockwise"
    assert abs(md["theta_deg"] - 35.0) <= 3 * md["theta_err_deg"] + 0.3
    assert abs(md["bed_omega"] - drum.bed_omega) <= 4 * md["bed_omega_err"]
    assert md["omega"] > 0  # the nominal rate in the same (rolling) sense
    kernel = make_kernel("heaviside", 0.5)
    v_rel = _truth(drum, profile, kernel, "velocity_rel")
    _check(profile.velocity_rel, profile.velocity_rel_err, v_rel, (profile.z > -12) & (profile.z < -0.5), 4.0, 0.02)


def test_estimated_thickness_and_radius(frames, geometry):
    bare = replace(geometry, thickness=None, drum_radius=None)
    p = coarse_grain(frames, bare, ProfileSettings())
    # Grain centres fill [r, W - r] and the outermost grains touch the wall.
    assert_allclose(p.metadata["drum_thickness"], 3.0, atol=0.01)
    assert_allclose(p.metadata["drum_radius"], 16.0, atol=0.05)
    assert "estimated" in p.metadata["drum_radius_source"]


def test_profile_table_and_sidecar(synthetic_profile):
    table = synthetic_profile.to_dataframe()
    assert tuple(table.columns[: len(PROFILE_COLUMNS)]) == PROFILE_COLUMNS
    assert "velocity_z" in table.columns
    assert synthetic_profile.bin_edges.size == synthetic_profile.z.size + 1
    assert_allclose(np.diff(synthetic_profile.bin_edges), 0.5)
    assert np.all(np.diff(table["z"]) > 0)
    side = synthetic_profile.sidecar()
    for key in ("theta_deg", "theta_err_deg", "frames_total", "frames_used", "t_start_s", "strip_half_width",
                "kernel", "kernel_width", "bed_omega", "noise_floor", "omega", "drum_radius"):
        assert side[key] is not None, key
    assert side["frames_total"] == 60 and side["frames_used"] == 60 - side["window"]["start_frame"]
    assert len(side["time_series"]["theta_deg"]) == 60


def test_the_steady_flag_reaches_the_sidecar_and_the_fit_record(synthetic_profile, tmp_path):
    """A run still relaxing when its frames end says so in its sidecar and its fit, not only in a warning."""
    side = synthetic_profile.sidecar()
    assert (side["steady"], side["steady_reason"]) == (True, None)

    drum = SyntheticDrum()
    drum.write_dumps(tmp_path / "run", 40, seed=1, kind="binary", transient_frames=20.0)
    profile = coarse_grain_dumps([tmp_path / "run" / "dumps"], DrumGeometry.from_scene(tmp_path / "run" / "scene.json"))
    csv_path, json_path = profile.write(tmp_path / "profiles.csv")
    sidecar = json.loads(json_path.read_text())
    assert sidecar["steady"] is False
    assert sidecar["steady_reason"].startswith(
        "the kinetic energy series is still drifting at the middle of the 40 frames read:"
        " MSER-5 would cut the most it may, 20 of 40 frames")
    record = fit_profile_file(csv_path, wall_margin=1.0)
    assert (record["steady"], record["steady_reason"]) == (False, sidecar["steady_reason"])


def test_a_strip_of_no_grains(frames, geometry):
    with pytest.raises(EmptyStripError, match=r"frame 0 \(step \d+\): the strip"):
        coarse_grain(frames, geometry, ProfileSettings(strip_half_width=1e-6))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [(dict(strip_half_width=0.0), "strip_half_width"), (dict(kernel="box"), "kernel"),
     (dict(surface_reference="lab"), "surface_reference"), (dict(n_blocks=1), "n_blocks"),
     (dict(rotation_fit="slow"), "rotation_fit"), (dict(z_top=-1.0), "z_top")],
)
def test_bad_settings(kwargs, message):
    with pytest.raises(SettingsError, match=message):
        ProfileSettings(**kwargs)


@pytest.mark.parametrize(("H", "residual"), [(20.0, lambda z: -4e-4 * np.exp(-((z + 14.5) / 2.5) ** 2)),
                                             (75.0, lambda z: 1.5e-5 * np.sin(z / 10.0))])
def test_the_systematic_floor_is_the_residual_the_creep_sinks_into(H, residual):
    """A creep decaying onto the bed's residual motion, plus grains slipping at the wall: the floor is the residual."""
    z = np.arange(-H + 0.25, 0.0, 0.5)
    wall = 3e-3 * np.exp(-(z + H) / 0.7)
    v = 2.0 * np.exp(z / 0.6) + residual(z) + wall
    floor = noise_floor(z, v, np.full(z.size, 1e-8), deep_depth=H / 2)
    typical = np.median(np.abs(residual(z[(z < -15.0) & (z > -H + 1.5)])))
    assert 0.5 * typical < floor["systematic"] < 2.0 * typical
    assert floor["noise_floor"] == floor["systematic"]
    assert floor["depth"] > -H
    assert 2.0 * np.exp(floor["depth"] / 0.6) < 10.0 * typical  # the creep has sunk into the residual there
