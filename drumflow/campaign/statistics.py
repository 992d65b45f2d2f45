r"""The statistics behind the verdicts: intervals, weighted fits and goodness of fit (what would decide: drumflow_base.stats.power_factor).

A verdict compares the 95% interval of a measured deviation from the model's
prediction with a named tolerance (:func:`verdict_from_interval`): it
``holds`` when the interval lies inside the tolerance, ``fails`` when it lies
outside, and is ``inconclusive`` when it straddles a boundary. This is an
equivalence test: it asks whether the deviation is smaller than what the
tolerance allows, which DEM data of any precision can answer, rather than
whether it is exactly zero, which a chi^2 at DEM precision always rejects.
The chi^2 of the prediction is still reported, as a p-value with its real
degrees of freedom (:func:`chi2_pvalue`), and a Birge ratio above one widens
every interval (:func:`birge_scale`), so that errors come from the scatter of
the data when it exceeds their stated errors.

An interval has two parts, added in quadrature: the statistical error (from
block averages and seeds, through the fits' covariances) and the systematic
error of the analysis choices (the fit window and the surface reference),
taken as half the spread of the estimate over those choices.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from drumflow_base.stats import birge_scale, chi2_pvalue, verdict_from_bounds, weighted_line, weighted_polynomial

__all__ = [
    "CONFIDENCE",
    "Estimate",
    "birge_scale",
    "chi2_pvalue",
    "verdict_from_bounds",
    "verdict_from_interval",
    "weighted_line",
    "weighted_mean",
    "weighted_polynomial",
]

CONFIDENCE = 0.95
"""The confidence of every verdict's interval."""

Z95 = float(stats.norm.ppf(0.5 + CONFIDENCE / 2.0))
"""Half-width of the 95% interval in standard errors, 1.96."""

VERDICTS = ("holds", "fails", "inconclusive", "not tested")
"""The four verdicts, in the order the report explains them."""


@dataclass(frozen=True)
class Estimate:
    """A measured quantity with its statistical and systematic standard errors.

    Attributes
    ----------
    value : float
    stat_err : float
        Standard error from the data (block averages, seeds), Birge-scaled.
    sys_err : float
        Standard error of the analysis choices (half their spread).
    """

    value: float
    stat_err: float
    sys_err: float = 0.0

    @property
    def err(self) -> float:
        """The total standard error, statistical and systematic in quadrature."""
        return math.hypot(self.stat_err, self.sys_err)

    @property
    def half_width(self) -> float:
        """Half-width of the 95% interval."""
        return Z95 * self.err

    @property
    def interval(self) -> tuple[float, float]:
        """The 95% interval."""
        return self.value - self.half_width, self.value + self.half_width

    def to_dict(self) -> dict:
        """JSON-ready: value, errors and the 95% interval."""
        lo, hi = self.interval
        return {"value": self.value, "stat_err": self.stat_err, "sys_err": self.sys_err, "ci95": [lo, hi]}


def verdict_from_interval(estimate: Estimate, prediction: float, tolerance: float) -> str:
    """``holds``, ``fails`` or ``inconclusive``: the 95% interval of the deviation against the tolerance.

    Parameters
    ----------
    estimate : Estimate
        The measured quantity.
    prediction : float
        What the model predicts for it.
    tolerance : float
        The largest deviation |measured - prediction| that still agrees (> 0).

    Examples
    --------
    >>> verdict_from_interval(Estimate(1.02, 0.01), 1.0, 0.1)
    'holds'
    >>> verdict_from_interval(Estimate(1.5, 0.1), 1.0, 0.1)
    'fails'
    >>> verdict_from_interval(Estimate(1.08, 0.05), 1.0, 0.1)
    'inconclusive'
    """
    return verdict_from_bounds(*estimate.interval, prediction, tolerance)


def weighted_mean(values: Sequence[float], errors: Sequence[float]) -> tuple[Estimate, float, int]:
    """Inverse-variance weighted mean, its Birge-scaled error, the chi^2 about it and its dof.

    Examples
    --------
    Two values 2 errors apart: the mean's error 1/sqrt(2) is widened by the
    Birge ratio sqrt(chi2 / dof) = sqrt(2):

    >>> est, chi2, dof = weighted_mean([1.0, 3.0], [1.0, 1.0])
    >>> est.value, round(est.stat_err, 4), chi2, dof
    (2.0, 1.0, 2.0, 1)
    """
    y = np.asarray(values, dtype=float)
    s = np.asarray(errors, dtype=float)
    w = 1.0 / s**2
    mean = float(np.sum(w * y) / np.sum(w))
    chi2 = float(np.sum(w * (y - mean) ** 2))
    dof = y.size - 1
    err = math.sqrt(1.0 / float(np.sum(w))) * birge_scale(chi2, dof)
    return Estimate(mean, err), chi2, dof
