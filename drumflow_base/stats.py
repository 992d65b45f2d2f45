r"""The statistics every package shares: error widening, weighted fits, goodness of fit, verdicts, JSON floats.

A fit's stated errors are honest only when the scatter of the data about the
fit is no larger than the error bars say. When it is larger, chi^2 per degree
of freedom exceeds one and every standard error is widened by the Birge ratio
sqrt(chi^2 / dof) (:func:`birge_scale`), every covariance by its square
(:func:`birge_variance`); when it is smaller, nothing is narrowed.

Every package that fits or judges calls these, so that one rule holds for
the model's profile fits, the regime fits and the campaign's verdicts.
"""

import math

__all__ = [
    "birge_scale",
    "birge_variance",
]


def birge_variance(chi2: float, dof: int) -> float:
    """max(1, chi2 / dof): the factor a covariance is widened by when the scatter exceeds the error bars.

    Parameters
    ----------
    chi2 : float
        chi^2 of the fit, with the stated errors.
    dof : int
        Its degrees of freedom (points minus fitted parameters).

    Returns
    -------
    float
        chi2 / dof when that exceeds 1, else 1; also 1 when dof <= 0 (nothing
        to judge the scatter by) or chi2 is NaN.

    Examples
    --------
    Twelve units of chi^2 over three degrees of freedom: the scatter is twice
    the error bars, the variance four times the stated one.

    >>> birge_variance(12.0, 3)
    4.0
    >>> birge_variance(1.5, 3), birge_variance(5.0, 0)
    (1.0, 1.0)
    """
    return max(1.0, chi2 / dof) if dof > 0 else 1.0


def birge_scale(chi2: float, dof: int) -> float:
    """sqrt(max(1, chi2 / dof)): the factor that widens standard errors when the scatter exceeds them.

    The square root of :func:`birge_variance`.

    Parameters
    ----------
    chi2 : float
        chi^2 of the fit, with the stated errors.
    dof : int
        Its degrees of freedom.

    Returns
    -------
    float
        The Birge ratio sqrt(chi2 / dof) when it exceeds 1, else 1; also 1
        when dof <= 0.

    Examples
    --------
    chi^2 = 8 over 2 degrees of freedom: errors twice as large as stated.

    >>> birge_scale(8.0, 2)
    2.0
    >>> birge_scale(0.5, 2), birge_scale(3.0, 0)
    (1.0, 1.0)
    """
    return math.sqrt(birge_variance(chi2, dof))
