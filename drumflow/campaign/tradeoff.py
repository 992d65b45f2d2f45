r"""What a DEM or analysis setting changes in the fitted quantities, judged from seeds.

The speed/accuracy table (``benchmarks/results/tradeoff.csv``, written by
``benchmarks/tradeoff.py``) moves one knob at a time away from a reference
case and runs several seeds of each setting. This module holds its
statistics:

* :func:`compare_to_reference`: the shift of a setting's mean from the
  reference's mean, its standard error and Student's t 95% interval, from
  the seeds alone (a seed's own fit error is not used: the scatter between
  seeds is the error a user meets). The reference's seeds are never counted
  among the setting's. With five or more seeds on both sides the two
  scatters are used as they are (Welch); with fewer on the setting's side
  its scatter is taken as the one pooled over every setting
  (:func:`pooled_scatter`), whose many degrees of freedom a two- or
  three-seed standard deviation does not have. Settings measured on the
  same runs as the reference (another kernel, a shorter window of the same
  averaging) are compared seed by seed (``paired``).
* the smallest shift each comparison could have detected: the difference
  that a two-sided 5% test finds 80% of the time, ``(t_0.975 + t_0.80)``
  standard errors.
* :func:`tolerance_verdict`: whether the relative shift lies within a
  tolerance, by the verdicts' own rule (:func:`~drumflow.campaign.statistics.verdict_from_bounds`).
* :func:`error_law`: the power law by which an error falls with the
  averaging time, fitted in log-log with its 95% interval.
* :func:`seed_pulls`: whether one run's claimed error covers another
  seed's value, from each run's leave-one-out pull.

Examples
--------
>>> import numpy as np
>>> reference = np.array([1.00, 1.02, 0.98, 1.01, 0.99, 1.00])
>>> setting = np.array([1.10, 1.12, 1.08, 1.11, 1.09])
>>> shift = compare_to_reference(setting, reference)
>>> shift.basis, round(shift.relative, 3), round(shift.shift, 1)
('welch', 0.1, 11.0)
>>> tolerance_verdict(shift, 0.05)
'fails'
"""

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy import stats

from drumflow.campaign.statistics import CONFIDENCE, verdict_from_bounds

__all__ = ["MIN_SEEDS", "POWER", "ErrorLaw", "Shift", "compare_to_reference", "error_law", "pooled_scatter",
           "seed_pulls", "tolerance_verdict"]

MIN_SEEDS = 5
"""Seeds a setting needs for its own scatter to be used (Welch); with fewer, the pooled scatter is."""

POWER = 0.80
"""The power at which the detectable shift is quoted."""


@dataclass(frozen=True)
class Shift:
    """A setting's mean against the reference's.

    Attributes
    ----------
    difference : float
        Setting mean minus reference mean.
    se : float
        Standard error of the difference.
    dof : float
        Degrees of freedom of `se` (Welch-Satterthwaite, pooled or paired).
    reference : float
        The reference mean, which the relative numbers divide by.
    basis : {"welch", "pooled", "paired"}
        How `se` was formed.
    """

    difference: float
    se: float
    dof: float
    reference: float
    basis: str

    @property
    def shift(self) -> float:
        """The difference in standard errors."""
        return self.difference / self.se if self.se > 0 else math.nan

    @property
    def t95(self) -> float:
        """Student's t at the 95% two-sided level for `dof`."""
        return float(stats.t.ppf(0.5 + CONFIDENCE / 2.0, self.dof))

    @property
    def interval(self) -> tuple[float, float]:
        """The 95% interval of the difference."""
        half = self.t95 * self.se
        return self.difference - half, self.difference + half

    @property
    def relative(self) -> float:
        """The difference as a fraction of the reference mean."""
        return self.difference / abs(self.reference)

    @property
    def relative_interval(self) -> tuple[float, float]:
        """The 95% interval of :attr:`relative`."""
        lo, hi = self.interval
        return lo / abs(self.reference), hi / abs(self.reference)

    @property
    def detectable(self) -> float:
        """The smallest relative shift this comparison finds with 80% power at the 5% level."""
        t_power = float(stats.t.ppf(POWER, self.dof))
        return (self.t95 + t_power) * self.se / abs(self.reference)


def pooled_scatter(groups: Iterable[np.ndarray]) -> tuple[float, int]:
    """The seed-to-seed standard deviation pooled over groups, and its degrees of freedom.

    Each group is one setting's values over its seeds; a group of one seed
    adds nothing. NaNs (failed fits) are dropped.

    Examples
    --------
    >>> sd, dof = pooled_scatter([np.array([1.0, 3.0]), np.array([10.0, 12.0, 14.0])])
    >>> round(sd, 4), dof
    (1.8257, 3)
    """
    squares, dof = 0.0, 0
    for values in groups:
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size >= 2:
            squares += float(np.sum((v - v.mean()) ** 2))
            dof += v.size - 1
    if dof == 0:
        return math.nan, 0
    return math.sqrt(squares / dof), dof


def seed_pulls(values, claimed_errors) -> np.ndarray:
    """Each run's distance from the mean of the other seeds, in its claimed error combined with theirs.

    With `n` seeds of one setting, run `i`'s pull is
    ``(x_i - mean(x_others)) / sqrt(e_i**2 + mean(e_others**2) / (n - 1))``.
    If each claimed error is the whole error of its run, the pulls have
    unit variance (rms 1, 95% within 1.96); a part of the run-to-run scatter
    that the claimed errors miss makes them wider.

    Parameters
    ----------
    values, claimed_errors : array_like of shape (n,)
        One setting's runs; NaNs (failed fits) are dropped in pairs.

    Returns
    -------
    ndarray
        One pull per run; empty with fewer than three runs.

    Examples
    --------
    >>> seed_pulls([1.0, 1.0, 4.0], [1.0, 1.0, 1.0]).round(3)
    array([-1.225, -1.225,  2.449])
    """
    x = np.asarray(values, dtype=float)
    e = np.asarray(claimed_errors, dtype=float)
    if x.shape != e.shape or x.ndim != 1:
        msg = f"values and claimed_errors must be 1-d of one length, not {x.shape} and {e.shape}"
        raise ValueError(msg)
    keep = np.isfinite(x) & np.isfinite(e)
    x, e = x[keep], e[keep]
    n = x.size
    if n < 3:
        return np.empty(0)
    others_mean = (x.sum() - x) / (n - 1)
    others_var = ((e**2).sum() - e**2) / (n - 1) / (n - 1)
    return (x - others_mean) / np.sqrt(e**2 + others_var)


def compare_to_reference(values, reference, *, pooled: tuple[float, int] | None = None,
                         paired: bool = False) -> Shift:
    """The shift of `values` (one setting, a value per seed) from `reference` (the reference's seeds).

    Parameters
    ----------
    values, reference : array_like
        One value per seed; NaNs are dropped (with `paired`, seed by seed).
    pooled : (float, int), optional
        The pooled seed scatter and its degrees of freedom
        (:func:`pooled_scatter`), used when `values` has fewer than
        :data:`MIN_SEEDS` seeds. Required then.
    paired : bool
        `values[i]` and `reference[i]` come from the same run (the same
        dumps analysed otherwise): the difference's error is the scatter
        of the seed-by-seed differences.

    Raises
    ------
    ValueError
        If there are too few seeds to form an error.
    """
    v = np.asarray(values, dtype=float)
    r = np.asarray(reference, dtype=float)
    if paired:
        if v.shape != r.shape:
            msg = f"paired comparison needs as many values as reference seeds, not {v.size} and {r.size}"
            raise ValueError(msg)
        keep = np.isfinite(v) & np.isfinite(r)
        d = v[keep] - r[keep]
        if d.size < 2:
            msg = f"paired comparison needs 2 or more seeds with both values, not {d.size}"
            raise ValueError(msg)
        return Shift(float(d.mean()), float(d.std(ddof=1) / math.sqrt(d.size)), d.size - 1,
                     float(r[keep].mean()), "paired")
    v, r = v[np.isfinite(v)], r[np.isfinite(r)]
    if r.size < 2 or v.size < 1:
        msg = f"a comparison needs 2 or more reference seeds and 1 or more of the setting, not {r.size} and {v.size}"
        raise ValueError(msg)
    difference = float(v.mean() - r.mean())
    if v.size >= MIN_SEEDS:
        a, b = v.var(ddof=1) / v.size, r.var(ddof=1) / r.size
        se = math.sqrt(a + b)
        dof = (a + b) ** 2 / (a**2 / (v.size - 1) + b**2 / (r.size - 1)) if a + b > 0 else float(v.size + r.size - 2)
        return Shift(difference, se, float(dof), float(r.mean()), "welch")
    if pooled is None or not math.isfinite(pooled[0]) or pooled[1] < 1:
        msg = f"a setting with {v.size} seeds (< {MIN_SEEDS}) needs the pooled scatter"
        raise ValueError(msg)
    sd, dof = pooled
    return Shift(difference, sd * math.sqrt(1.0 / v.size + 1.0 / r.size), float(dof), float(r.mean()), "pooled")


def tolerance_verdict(shift: Shift, tolerance: float) -> str:
    """``holds`` when the 95% interval of the relative shift lies within +-`tolerance`, ``fails`` outside it."""
    lo, hi = shift.relative_interval
    return verdict_from_bounds(lo, hi, 0.0, tolerance)


@dataclass(frozen=True)
class ErrorLaw:
    """``error = prefactor * T**exponent``, fitted in log-log.

    Attributes
    ----------
    exponent : float
    exponent_interval : (float, float)
        Its 95% interval (Student's t with n - 2 degrees of freedom).
    prefactor : float
        The error at T = 1.
    """

    exponent: float
    exponent_interval: tuple[float, float]
    prefactor: float


def error_law(times, errors) -> ErrorLaw:
    """Fit ``errors = a * times**b`` by least squares in log-log (3 or more positive points).

    Examples
    --------
    >>> law = error_law([1, 2, 4, 8], [1.0, 0.7071, 0.5, 0.3536])
    >>> round(law.exponent, 3)
    -0.5
    """
    t, e = np.asarray(times, dtype=float), np.asarray(errors, dtype=float)
    keep = (t > 0) & (e > 0) & np.isfinite(t) & np.isfinite(e)
    if keep.sum() < 3:
        msg = f"an error law needs 3 or more positive points, not {int(keep.sum())}"
        raise ValueError(msg)
    fit = stats.linregress(np.log(t[keep]), np.log(e[keep]))
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2.0, keep.sum() - 2)) * fit.stderr
    return ErrorLaw(float(fit.slope), (float(fit.slope - half), float(fit.slope + half)), float(math.exp(fit.intercept)))
