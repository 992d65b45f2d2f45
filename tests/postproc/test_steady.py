"""The averaging window (MSER-5) and block-averaged errors on series with known statistics."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from postproc.errors import SteadyStateError
from postproc.steady import (
    SteadyStateWarning,
    block_mean,
    block_ratio,
    find_steady_window,
    integrated_autocorrelation_time,
    mser_truncation,
)

SEED = 12345


def _ar1(n, phi, rng):
    x = np.empty(n)
    x[0] = rng.standard_normal() / math.sqrt(1 - phi * phi)
    noise = rng.standard_normal(n)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + noise[k]
    return x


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


def test_window_warns_when_still_drifting():
    rng = np.random.default_rng(SEED)
    t = np.arange(200.0)
    with pytest.warns(SteadyStateWarning) as record:
        find_steady_window(1 + 0.01 * t, 40 + 0.1 * rng.standard_normal(t.size))
    assert any("may not have reached a steady state" in str(w.message) for w in record)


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
