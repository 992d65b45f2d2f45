"""The averaging window (MSER-5) and block-averaged errors on series with known statistics."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import lfilter

from postproc.errors import SteadyStateError
from postproc.steady import (
    MIN_BLOCKS,
    block_mean,
    block_ratio,
    find_steady_window,
    integrated_autocorrelation_time,
    mser_truncation,
)

SEED = 12345


def _ar1(n, phi, rng, count=None):
    """x_k = phi x_(k-1) + e_k with unit innovations, started from its stationary law; `count` series as rows."""
    shape = () if count is None else (count,)
    start = rng.standard_normal(shape) / math.sqrt(1 - phi * phi)
    noise = rng.standard_normal((*shape, n))
    noise[..., 0] = start
    return lfilter([1.0], [1.0, -phi], noise, axis=-1)


@pytest.mark.parametrize("decay", [5.0, 15.0, 30.0])
def test_mser_cuts_an_exponential_transient(decay):
    rng = np.random.default_rng(SEED)
    n = 400
    t = np.arange(n)
    series = 1.0 + 3.0 * np.exp(-t / decay) + 0.05 * rng.standard_normal(n)
    cut = mser_truncation(series)
    # The transient is below the noise after about decay * ln(3 / 0.05 * sqrt(5)) frames.
    assert decay * 2.0 <= cut <= decay * 6.5 + 10


def test_mser_keeps_a_stationary_series():
    rng = np.random.default_rng(SEED)
    cuts = [mser_truncation(rng.standard_normal(200)) for _ in range(50)]
    assert np.median(cuts) <= 10
    assert max(cuts) <= 100  # never more than half


def test_mser_needs_two_batches():
    with pytest.raises(ValueError, match="too short"):
        mser_truncation(np.ones(9))


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.8])
def test_autocorrelation_time_of_ar1(phi):
    rng = np.random.default_rng(SEED)
    x = _ar1(20000, phi, rng)
    expected = (1 + phi) / (1 - phi)
    assert_allclose(integrated_autocorrelation_time(x), expected, rtol=0.15)


@pytest.mark.parametrize("phi", [0.0, 0.7])
def test_block_error_of_correlated_mean(phi):
    """Over many realisations, the block error matches the true scatter of the mean."""
    rng = np.random.default_rng(SEED)
    n = 2000
    means, errs = [], []
    for _ in range(200):
        x = _ar1(n, phi, rng)
        m, e = block_mean(x, 10)
        means.append(m)
        errs.append(e)
    true_sd = np.std(means)
    assert_allclose(np.sqrt(np.mean(np.square(errs))), true_sd, rtol=0.15)


def test_block_ratio_is_ratio_of_sums():
    rng = np.random.default_rng(SEED)
    den = rng.uniform(1, 2, (40, 3))
    num = 2.5 * den + 0.01 * rng.standard_normal((40, 3))
    ratio, err = block_ratio(num, den, 8)
    assert_allclose(ratio, num.sum(0) / den.sum(0), rtol=1e-14)
    assert np.all(err > 0) and np.all(err < 0.01)
    # A bin that is empty in every frame gives 0 and no error.
    den[:, 1] = 0
    ratio, err = block_ratio(num, den, 8)
    assert ratio[1] == 0 and err[1] == 0


def test_window_uses_the_later_cut_and_sizes_blocks():
    rng = np.random.default_rng(SEED)
    n = 300
    t = np.arange(n)
    ke = 1.0 + 2.0 * np.exp(-t / 10) + 0.02 * rng.standard_normal(n)
    theta = 40 + 8 * np.exp(-t / 25) + 0.3 * rng.standard_normal(n)
    w = find_steady_window(ke, theta)
    assert w.start == max(w.start_kinetic_energy, w.start_theta)
    assert w.start_theta > w.start_kinetic_energy
    assert w.stop == n and w.method == "mser-5"
    assert 4 <= w.n_blocks <= 20
    assert w.block_frames >= 3 * w.autocorrelation_frames - 1


def test_a_steady_window_says_so():
    rng = np.random.default_rng(SEED)
    n = 300
    t = np.arange(n)
    w = find_steady_window(1.0 + 2.0 * np.exp(-t / 10) + 0.02 * rng.standard_normal(n),
                           40 + 0.3 * rng.standard_normal(n))
    assert (w.steady, w.steady_reason) == (True, None)


def test_a_drifting_series_is_flagged_with_its_numbers_not_warned():
    """Once only a warning on stderr (an error under pytest's filterwarnings), now data in the window."""
    rng = np.random.default_rng(SEED)
    t = np.arange(200.0)
    w = find_steady_window(1 + 0.01 * t, 40 + 0.1 * rng.standard_normal(t.size))
    assert w.steady is False
    assert w.steady_reason.startswith(
        "the kinetic energy series is still drifting at the middle of the 200 frames read:"
        " MSER-5 would cut the most it may, 100 of 200 frames"
    )
    # A drifting theta is named the same way, and both when both drift.
    w = find_steady_window(1 + 0.1 * rng.standard_normal(t.size), 40 + 0.05 * t)
    assert not w.steady and w.steady_reason.startswith("the theta series is still drifting")
    w = find_steady_window(1 + 0.01 * t, 40 + 0.05 * t)
    assert not w.steady and "kinetic energy" in w.steady_reason and "; the theta series" in w.steady_reason
    assert "\n" not in w.steady_reason


def test_a_given_window_that_still_drifts_is_flagged():
    t = np.arange(100.0)
    flat = np.ones(100)
    assert find_steady_window(flat, flat, start=20).steady
    w = find_steady_window(1 + 0.01 * t, flat, start=20)
    assert not w.steady
    assert w.steady_reason.startswith("the kinetic energy series is still drifting within the given window of 80 frames")


def test_a_window_too_short_for_its_correlation_time_is_flagged():
    """An AR(1) series with tau = 19 frames: 60 frames hold fewer than 4 blocks of 3 tau."""
    rng = np.random.default_rng(SEED)
    x = _ar1(20060, 0.9, rng)[-60:]
    w = find_steady_window(x, x, start=0)
    assert w.n_blocks == MIN_BLOCKS
    assert not w.steady
    assert "the averaging window holds 60 frames, fewer than 4 blocks of 3 correlation times" in w.steady_reason
    assert f"({w.autocorrelation_frames:.1f} frames each" in w.steady_reason


def test_window_given_start_and_errors():
    ke = np.ones(50)
    w = find_steady_window(ke, ke, start=10, n_blocks=5)
    assert (w.start, w.stop, w.n_blocks, w.method) == (10, 50, 5, "given")
    with pytest.raises(SteadyStateError, match="only 6 frames"):
        find_steady_window(np.ones(6), np.ones(6))
    with pytest.raises(SteadyStateError, match="holds 4 frames"):
        find_steady_window(ke, ke, start=46)
    with pytest.raises(SteadyStateError, match="blocks=1"):
        find_steady_window(ke, ke, start=0, n_blocks=1)


def _unit_ar1(n, tau, count, rng):
    """`count` stationary AR(1) series of `n` frames, of unit variance and integrated correlation time `tau` frames."""
    phi = (tau - 1) / (tau + 1)
    return math.sqrt(1 - phi * phi) * _ar1(n, phi, rng, count)


def _not_steady_rate(theta_decay, tau, rng, n=200, count=300):
    """How often a run whose theta relaxes with `theta_decay` frames, then fluctuates, is called not steady."""
    t = np.arange(n)
    ke = 1.0 + 2.0 * np.exp(-t / 10) + 0.05 * _unit_ar1(n, tau, count, rng)
    theta = 37.0 + 10.0 * np.exp(-t / theta_decay) + 0.3 * _unit_ar1(n, tau, count, rng)
    return np.mean([not find_steady_window(ke[k], theta[k]).steady for k in range(count)])


@pytest.mark.parametrize("tau", [1.0, 3.0, 6.0])
def test_the_steady_flag_rarely_fires_on_a_run_steady_well_before_its_middle(tau):
    """Its false alarms, counted: theta's transient is below the noise by frame ~55 of 200.

    Measured: 3-6% over these correlation times (10% fails the test, four binomial standard errors above 5%).
    """
    assert _not_steady_rate(15.0, tau, np.random.default_rng(SEED)) <= 0.10


@pytest.mark.parametrize(("theta_decay", "at_least"), [(40.0, 0.85), (60.0, 0.97)])
def test_the_steady_flag_fires_on_a_transient_that_outlasts_half_the_run(theta_decay, at_least):
    """Its power, counted: the transient is below the noise only by frame ~170 (decay 40) or ~260 (60) of 200."""
    assert _not_steady_rate(theta_decay, 3.0, np.random.default_rng(SEED)) >= at_least
