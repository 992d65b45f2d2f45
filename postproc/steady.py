r"""The averaging window and the error bars: MSER truncation and block averaging.

This module owns the statistics over time:

* :func:`mser_truncation` finds where the initial transient of a time series
  ends, by the marginal standard error rule (MSER-5 of White, Simulation 69,
  1997): with the series batched into means :math:`Z_j` of 5 frames, the
  truncation :math:`d^*` minimises

  .. math:: \mathrm{MSER}(d) = \frac{1}{(m-d)^2} \sum_{j=d+1}^{m} (Z_j - \bar Z_d)^2,
     \qquad 0 \le d \le m/2,

  the squared standard error of the mean of what is kept. Cutting too little
  keeps the transient's bias; cutting too much inflates the error. When the
  minimum falls at the limit :math:`m/2`, the series is still drifting (or
  too short).
* :func:`find_steady_window` applies it to the kinetic-energy and theta
  series and keeps the later of the two starts. Its :class:`SteadyWindow`
  says whether the window is a steady average (``steady``) and, when not,
  why (``steady_reason``, one line with the numbers): a series still
  drifting, or a window too short for :data:`MIN_BLOCKS` blocks of 3
  correlation times. :mod:`postproc.profiles` writes both into the sidecar,
  so the verdict is data that the fit, the campaign and the report carry on,
  not a warning that only a terminal sees.
* :func:`integrated_autocorrelation_time` (Sokal's windowed estimator) and
  :func:`choose_block_count` size the blocks so that each is several
  correlation times long.
* :func:`block_mean` and :func:`block_ratio` give means and standard errors
  from the scatter of contiguous block averages, since successive frames are
  correlated.

Times are counted in frames here; the caller converts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from postproc.errors import SteadyStateError


MIN_BLOCKS = 4
"""A steady window holds at least this many blocks of 3 correlation times."""


@dataclass(frozen=True)
class SteadyWindow:
    """The frames averaged over, and how they were chosen.

    Attributes
    ----------
    start, stop : int
        Frames ``start <= k < stop`` of the sequence are averaged.
    start_kinetic_energy, start_theta : int or None
        The MSER truncation of each series (``None`` if the start was given).
    n_blocks : int
        Number of blocks for the standard errors.
    autocorrelation_frames : float
        The larger integrated autocorrelation time of the two series in the
        window, in frames.
    method : str
        ``"mser-5"`` or ``"given"``.
    steady : bool
        False when the run may not have reached a steady state within the
        frames read (a series still drifting) or the window is too short for
        :data:`MIN_BLOCKS` blocks of 3 correlation times, so that the
        standard errors may be underestimated.
    steady_reason : str or None
        None when steady; else one line saying which test failed, with its
        numbers.
    """

    start: int
    stop: int
    start_kinetic_energy: int | None
    start_theta: int | None
    n_blocks: int
    autocorrelation_frames: float
    method: str
    steady: bool = True
    steady_reason: str | None = None

    @property
    def n_frames(self) -> int:
        """Frames in the window."""
        return self.stop - self.start

    @property
    def block_frames(self) -> float:
        """Mean number of frames per block."""
        return self.n_frames / self.n_blocks


def mser_truncation(series, batch_size: int = 5) -> int:
    """Frames to drop from the start of `series` by the MSER-`batch_size` rule.

    Parameters
    ----------
    series : array_like of shape (n,)
        One value per frame.
    batch_size : int
        Frames per batch mean (5 is the usual MSER-5).

    Returns
    -------
    int
        The number of leading frames to discard, a multiple of `batch_size`,
        at most half the series.

    Raises
    ------
    ValueError
        If the series has fewer than 2 batches or is not finite.

    Example
    -------
    >>> import numpy as np
    >>> y = np.r_[np.linspace(5, 1, 20), np.ones(80)] + 0.01 * np.sin(np.arange(100))
    >>> 15 <= mser_truncation(y) <= 25
    True
    """
    return _mser(series, batch_size)[0] * batch_size


def _mser(series, batch_size: int) -> tuple[int, int, int]:
    """(chosen, minimising, largest allowed) truncation, in batches."""
    y = np.asarray(series, dtype=np.float64)
    if batch_size < 1:
        msg = f"batch_size={batch_size!r} must be >= 1"
        raise ValueError(msg)
    if not np.all(np.isfinite(y)):
        raise ValueError("series must be finite")
    m = y.size // batch_size
    if m < 2:
        msg = f"series of {y.size} values is too short for MSER-{batch_size} (need {2 * batch_size})"
        raise ValueError(msg)
    z = y[: m * batch_size].reshape(m, batch_size).mean(axis=1)
    # Suffix sums give every truncation's mean and spread at once.
    rev = z[::-1]
    s1 = np.cumsum(rev)[::-1]
    s2 = np.cumsum(rev * rev)[::-1]
    kept = np.arange(m, 0, -1, dtype=np.float64)
    ss = np.maximum(s2 - s1 * s1 / kept, 0.0)
    stat = ss / kept**2
    d_max = m // 2
    best = int(np.argmin(stat[: d_max + 1]))
    return best, best, d_max


def integrated_autocorrelation_time(series, c: float = 5.0) -> float:
    r"""Integrated autocorrelation time in frames, by Sokal's automatic window.

    :math:`\tau = 1 + 2\sum_{k=1}^{M} \rho_k`, with the smallest window
    :math:`M \ge c\,\tau(M)`. White noise gives 1.

    Parameters
    ----------
    series : array_like of shape (n,)
    c : float
        Window factor.

    Returns
    -------
    float
        At least 1.
    """
    y = np.asarray(series, dtype=np.float64)
    n = y.size
    if n < 4:
        return 1.0
    y = y - y.mean()
    var = float(np.dot(y, y))
    if var <= 0:
        return 1.0
    nfft = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(y, nfft)
    acf = np.fft.irfft(f * np.conj(f), nfft)[:n] / var
    tau = 1.0
    for window in range(1, n):
        tau = 1.0 + 2.0 * float(np.sum(acf[1 : window + 1]))
        if window >= c * tau:
            break
    return max(1.0, tau)


def choose_block_count(n_frames: int, tau: float, min_blocks: int = MIN_BLOCKS, max_blocks: int = 20) -> int:
    """Blocks of at least 3 correlation times, between `min_blocks` and `max_blocks`.

    A window too short for `min_blocks` such blocks still gets `min_blocks`
    (at most half its frames); :func:`short_window_reason` says so, since the
    errors may then be underestimated.
    """
    length = max(1.0, 3.0 * tau)
    n_blocks = max(int(n_frames // length), min_blocks)
    return int(min(n_blocks, max_blocks, n_frames // 2))


def short_window_reason(n_frames: int, tau: float, min_blocks: int = MIN_BLOCKS) -> str | None:
    """Why a window of `n_frames` is too short for `min_blocks` blocks of 3 correlation times, or None."""
    if n_frames >= min_blocks * max(1.0, 3.0 * tau):
        return None
    return (f"the averaging window holds {n_frames} frames, fewer than {min_blocks} blocks of 3 correlation times"
            f" ({tau:.1f} frames each, {min_blocks * max(1.0, 3.0 * tau):.0f} frames): the standard errors may be"
            " underestimated")


def _drift_reason(name: str, n_frames: int, cut: tuple[int, int, int], batch_size: int, where: str) -> str | None:
    """Why `name` counts as still drifting over `n_frames` frames, or None, from its MSER result."""
    _, best, d_max = cut
    if best != d_max:
        return None
    return (f"the {name} series is still drifting {where}: MSER-{batch_size} would cut the most it may,"
            f" {d_max * batch_size} of {n_frames} frames")


def find_steady_window(
    kinetic_energy,
    theta,
    start: int | None = None,
    stop: int | None = None,
    n_blocks: int | None = None,
    batch_size: int = 5,
    min_frames: int = 8,
) -> SteadyWindow:
    """Choose the averaging window from the kinetic-energy and theta series.

    Parameters
    ----------
    kinetic_energy, theta : array_like of shape (n,)
        One value per frame.
    start : int, optional
        First frame to average; default: the later of the two MSER
        truncations.
    stop : int, optional
        One past the last frame; default: all frames.
    n_blocks : int, optional
        Number of blocks; default from the autocorrelation time
        (:func:`choose_block_count`).
    batch_size : int
        MSER batch size.
    min_frames : int
        The window must hold at least this many frames.

    Returns
    -------
    SteadyWindow
        With ``steady`` False and the reason when a series is still drifting
        (with an automatic start: MSER on the frames read cuts the most it
        may; with a given start: MSER on the window itself would cut the most
        it may) or the window is too short for :data:`MIN_BLOCKS` blocks of
        3 correlation times.

    Raises
    ------
    SteadyStateError
        If there are too few frames.
    """
    ke = np.asarray(kinetic_energy, dtype=np.float64)
    th = np.asarray(theta, dtype=np.float64)
    n = ke.size
    if th.size != n:
        msg = f"kinetic_energy has {n} values but theta has {th.size}"
        raise ValueError(msg)
    stop = n if stop is None else int(stop)
    if not 0 < stop <= n:
        msg = f"stop frame {stop} is outside the {n} frames read"
        raise SteadyStateError(msg)
    if start is None:
        if stop < max(min_frames, 2 * batch_size):
            msg = (
                f"only {stop} frames: at least {max(min_frames, 2 * batch_size)} are needed "
                "to find the steady state and estimate errors"
            )
            raise SteadyStateError(msg)
        ke_cut = _mser(ke[:stop], batch_size)
        th_cut = _mser(th[:stop], batch_size)
        start_ke, start_th = ke_cut[0] * batch_size, th_cut[0] * batch_size
        start = max(start_ke, start_th)
        method = "mser-5" if batch_size == 5 else f"mser-{batch_size}"
        reasons = [_drift_reason(name, stop, cut, batch_size, f"at the middle of the {stop} frames read")
                   for name, cut in (("kinetic energy", ke_cut), ("theta", th_cut))]
    else:
        start_ke = start_th = None
        start = int(start)
        method = "given"
        reasons = []
    if not 0 <= start < stop:
        msg = f"start frame {start} must be in [0, {stop})"
        raise SteadyStateError(msg)
    if stop - start < min_frames:
        msg = f"the averaging window holds {stop - start} frames; at least {min_frames} are needed"
        raise SteadyStateError(msg)
    if method == "given" and stop - start >= 2 * batch_size:
        n_window = stop - start
        reasons = [_drift_reason(name, n_window, _mser(series[start:stop], batch_size), batch_size,
                                 f"within the given window of {n_window} frames")
                   for name, series in (("kinetic energy", ke), ("theta", th))]
    tau = max(
        integrated_autocorrelation_time(ke[start:stop]),
        integrated_autocorrelation_time(th[start:stop]),
    )
    if n_blocks is None:
        n_blocks = choose_block_count(stop - start, tau)
    elif not 2 <= n_blocks <= (stop - start):
        msg = f"blocks={n_blocks} must be between 2 and the {stop - start} frames of the window"
        raise SteadyStateError(msg)
    reasons.append(short_window_reason(stop - start, tau))
    reasons = [r for r in reasons if r]
    reason = None if not reasons else "; ".join(reasons)
    return SteadyWindow(start, stop, start_ke, start_th, int(n_blocks), float(tau), method,
                        steady=not reasons, steady_reason=reason)


def _block_slices(n: int, n_blocks: int) -> list[slice]:
    bounds = np.linspace(0, n, n_blocks + 1).round().astype(int)
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:])]


def block_mean(values, n_blocks: int):
    """Mean over frames and its standard error from `n_blocks` contiguous blocks.

    Parameters
    ----------
    values : ndarray of shape (n_frames, ...)
    n_blocks : int

    Returns
    -------
    mean, err : ndarray of shape (...)
    """
    v = np.asarray(values, dtype=np.float64)
    blocks = np.stack([v[s].mean(axis=0) for s in _block_slices(v.shape[0], n_blocks)])
    return v.mean(axis=0), blocks.std(axis=0, ddof=1) / math.sqrt(n_blocks)


def block_ratio(numerator, denominator, n_blocks: int):
    r"""Ratio of sums over frames, :math:`\sum_t N_t / \sum_t D_t`, with its block standard error.

    This is how a mass-weighted mean is averaged in time: the momentum and the
    mass are summed separately. The error is the scatter of the same ratio
    over contiguous blocks, divided by :math:`\sqrt{n_\mathrm{blocks}}`.

    Parameters
    ----------
    numerator, denominator : ndarray of shape (n_frames, ...)
    n_blocks : int

    Returns
    -------
    ratio, err : ndarray of shape (...)
        Where the total denominator is 0 the ratio is 0; callers drop those
        entries. Blocks whose denominator is 0 are left out of the error.
    """
    num = np.asarray(numerator, dtype=np.float64)
    den = np.asarray(denominator, dtype=np.float64)
    total_den = den.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(total_den > 0, num.sum(axis=0) / np.where(total_den > 0, total_den, 1.0), 0.0)
        slices = _block_slices(num.shape[0], n_blocks)
        bn = np.stack([num[s].sum(axis=0) for s in slices])
        bd = np.stack([den[s].sum(axis=0) for s in slices])
        valid = bd > 0
        br = np.where(valid, bn / np.where(valid, bd, 1.0), 0.0)
    count = valid.sum(axis=0)
    mean = np.where(count > 0, (br * valid).sum(axis=0) / np.maximum(count, 1), 0.0)
    var = ((br - mean) ** 2 * valid).sum(axis=0) / np.maximum(count - 1, 1)
    err = np.where(count > 1, np.sqrt(var / np.maximum(count, 1)), 0.0)
    return ratio, err
