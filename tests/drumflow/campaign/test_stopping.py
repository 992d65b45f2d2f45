"""drumflow.campaign.stopping: the check that ends a run's averaging once its errors are met."""

import math

import pytest

from drumflow.campaign.stopping import ErrorTarget, relative_errors
from postproc.synthetic import SyntheticDrum

COARSE_GRAIN = {"strip_half_width": 3.0, "kernel": "heaviside", "kernel_width": 0.5, "z_top": 0.0}


def test_relative_errors_of_a_fit_record_by_hand():
    record = {"status": "fitted", "theta_deg": 40.0, "theta_err_deg": 0.4,
              "fit": {"gamma0": 0.5, "gamma0_err": 0.02, "lam": 2.0, "lam_err": -0.1,
                      "regimes": {"exponential": {"decay_length": 1.2, "decay_length_err": 0.06}}}}
    errors = relative_errors(record)
    assert errors == pytest.approx({"gamma0": 0.04, "lam": 0.05, "theta": 0.01, "decay_length": 0.05})
    unfitted = relative_errors({**record, "status": "degenerate"})
    assert math.isnan(unfitted["gamma0"]) and math.isnan(unfitted["decay_length"])
    assert unfitted["theta"] == pytest.approx(0.01)  # theta is the profile's, fitted or not
    assert math.isnan(relative_errors({"status": "fitted", "fit": {"gamma0": 0.0, "gamma0_err": 0.1}})["gamma0"])


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory):
    rundir = tmp_path_factory.mktemp("synthetic")
    drum = SyntheticDrum(drum_radius=12.0)  # stationary frames of a known profile; seed 1 is steady at 20 and 64
    paths = drum.write_dumps(rundir, n_frames=64, seed=1, dump_every=500, first_step=100000)
    steps = [100000 + 500 * k for k in range(len(paths))]
    return rundir, steps


def test_the_check_reads_only_the_frames_up_to_its_step(synthetic_run):
    rundir, steps = synthetic_run
    check = ErrorTarget({"gamma0": 0.5}, COARSE_GRAIN)
    assert check(rundir, steps[19]).summary["frames"] == 20
    early = check(rundir, steps[3])
    assert not early.stop and "not yet measurable" in early.reason  # 4 frames: too few for a steady window
    assert not check(rundir, steps[0] - 1).stop


def test_the_check_stops_once_the_error_falls_below_the_target(synthetic_run):
    rundir, steps = synthetic_run
    probe = ErrorTarget({"gamma0": 0.99, "theta": 0.99}, COARSE_GRAIN)
    short, full = probe(rundir, steps[19]), probe(rundir, steps[-1])
    assert short.stop and full.stop  # a loose target is met as soon as the profile is steady
    err_short, err_full = short.summary["errors"]["gamma0"], full.summary["errors"]["gamma0"]
    assert err_full < err_short  # three times the frames: a smaller error
    target = math.sqrt(err_short * err_full)  # between the two
    check = ErrorTarget({"gamma0": target}, COARSE_GRAIN)
    missed, met = check(rundir, steps[19]), check(rundir, steps[-1])
    assert not missed.stop and missed.reason.startswith("errors not met: gamma0")
    assert met.stop and met.reason.startswith("errors met: gamma0")
    assert met.summary["errors"]["gamma0"] == pytest.approx(err_full)


def test_a_scene_without_a_target_has_no_check(synthetic_run):
    rundir, _ = synthetic_run
    assert ErrorTarget.for_run(rundir, COARSE_GRAIN) is None


def test_two_checks_in_a_row_keep_the_coverage_of_a_fixed_length():
    import numpy as np

    from drumflow.campaign.stopping import sequential_coverage

    once = sequential_coverage(np.random.default_rng(5), replicates=400, frames=100, checks=10, tau=3.0, confirm=1)
    twice = sequential_coverage(np.random.default_rng(5), replicates=400, frames=100, checks=10, tau=3.0, confirm=2)
    assert 0.3 < twice["mean_frames"] < 0.95 and twice["stopped"] > 0.5  # the target is met, and saves frames
    assert twice["coverage_stopped"] >= twice["coverage_fixed_same"] - 0.04
    assert once["coverage_stopped"] < twice["coverage_stopped"]  # one dip below the target is not enough
