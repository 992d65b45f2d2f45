r"""The statistics every package shares: error widening, weighted fits, goodness of fit, verdicts, JSON floats.

A fit's stated errors are honest only when the scatter of the data about the
fit is no larger than the error bars say. When it is larger, chi^2 per degree
of freedom exceeds one and every standard error is widened by the Birge ratio
sqrt(chi^2 / dof) (:func:`birge_scale`), every covariance by its square
(:func:`birge_variance`); when it is smaller, nothing is narrowed.

Linear models are fitted by weighted least squares (:func:`weighted_linear_fit`
for any design matrix, :func:`weighted_polynomial` and :func:`weighted_line`
for polynomials and straight lines): each point counts by the inverse square
of its error, and the covariance returned is the one the stated errors imply,
before any widening.

How well a fit describes the data is its chi^2 as a p-value with the real
degrees of freedom (:func:`chi2_pvalue`). Whether a measurement agrees with
a prediction is decided by its 95% interval against a tolerance
(:func:`verdict_from_bounds`): an equivalence test, which asks whether the
deviation is smaller than the tolerance allows rather than whether it is
exactly zero.

Results are written as strict JSON, which has no NaN or infinity: a number
that could not be measured is written as null (:func:`json_safe`).

Every package that fits or judges calls these, so that one rule holds for
the model's profile fits, the regime fits and the campaign's verdicts.
"""

import math
from collections.abc import Mapping

import numpy as np
from scipy import stats

__all__ = [
    "birge_scale",
    "birge_variance",
    "chi2_pvalue",
    "json_safe",
    "power_factor",
    "random_effects_mean",
    "verdict_from_bounds",
    "weighted_line",
    "weighted_linear_fit",
    "weighted_polynomial",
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


def chi2_pvalue(chi2: float, dof: int) -> float | None:
    """The probability of a chi^2 at least this large with `dof` degrees of freedom, or None when dof < 1.

    Parameters
    ----------
    chi2 : float
        chi^2 of the fit.
    dof : int
        Its degrees of freedom.

    Returns
    -------
    float or None
        ``scipy.stats.chi2.sf(chi2, dof)``; None when there is no degree of
        freedom to judge the fit by.

    Examples
    --------
    With two degrees of freedom the survival function is exp(-chi2 / 2):
    chi^2 = 2 ln 20 = 5.99 is the 5% point.

    >>> round(chi2_pvalue(2.0, 2), 6), round(math.exp(-1.0), 6)
    (0.367879, 0.367879)
    >>> round(chi2_pvalue(2.0 * math.log(20.0), 2), 12)
    0.05
    >>> chi2_pvalue(3.0, 0) is None
    True
    """
    if dof < 1:
        return None
    return float(stats.chi2.sf(chi2, dof))


def verdict_from_bounds(lo: float, hi: float, prediction: float, tolerance: float) -> str:
    """``holds``, ``fails`` or ``inconclusive``: a 95% interval [`lo`, `hi`] against a prediction and a tolerance.

    The measurement agrees (``holds``) when the whole interval of the
    deviation from the prediction lies within +-`tolerance`, disagrees
    (``fails``) when the whole interval lies outside, and is
    ``inconclusive`` when it straddles a boundary (or a bound is NaN).
    Any 95% interval will do: the normal one of a value and its standard
    error, or Student's t interval of a mean over a few seeds.

    Parameters
    ----------
    lo, hi : float
        The 95% interval of the measured quantity (lo <= hi).
    prediction : float
        What the model predicts for it.
    tolerance : float
        The largest deviation |measured - prediction| that still agrees.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If `tolerance` is not a finite number > 0.

    Examples
    --------
    Deviations [-0.03, 0.04] lie within +-0.05, [-0.10, 0.02] reach past
    -0.05, and [0.06, 0.09] lie wholly above +0.05:

    >>> verdict_from_bounds(0.97, 1.04, 1.0, 0.05)
    'holds'
    >>> verdict_from_bounds(0.90, 1.02, 1.0, 0.05)
    'inconclusive'
    >>> verdict_from_bounds(1.06, 1.09, 1.0, 0.05)
    'fails'
    """
    if not (tolerance > 0.0 and math.isfinite(tolerance)):
        msg = f"tolerance={tolerance!r} must be a finite number > 0"
        raise ValueError(msg)
    lo, hi = lo - prediction, hi - prediction
    if -tolerance <= lo and hi <= tolerance:
        return "holds"
    if hi < -tolerance or lo > tolerance:
        return "fails"
    return "inconclusive"


def weighted_linear_fit(design, y, err):
    """Weighted linear least squares y ~ design @ coef: coefficients, covariance, chi^2 and dof.

    Minimises chi^2 = sum(((design @ coef - y)_i / err_i)^2), each row
    weighted by the inverse square of its standard error. Polynomials
    (:func:`weighted_polynomial`) are the case whose columns are powers of x;
    any other columns will do, known functions of one variable or several
    variables at once.

    Parameters
    ----------
    design : array_like of shape (n, k)
        The design matrix: one row per point, one column per parameter.
    y : array_like of shape (n,)
        The values.
    err : array_like of shape (n,)
        The standard errors of the values, each > 0.

    Returns
    -------
    coef : ndarray of shape (k,)
        Coefficients, in the order of the columns.
    cov : ndarray of shape (k, k)
        Their covariance (A^T W A)^-1, W = diag(1 / err^2), from the stated
        errors, not widened (multiply by :func:`birge_variance` for that).
    chi2 : float
        chi^2 at the minimum.
    dof : int
        n - k.

    Raises
    ------
    ValueError
        If `design` is not two-dimensional, if `y`, `err` and the rows of
        `design` differ in length, or if an error is not > 0 (NaN included).
    numpy.linalg.LinAlgError
        If the weighted normal matrix A^T W A is singular (columns linearly
        dependent, or fewer points than parameters).

    Examples
    --------
    One column of ones is the weighted mean: values 1 and 2 with errors 1 and
    2 have weights 1 and 1/4, so the mean is (1 + 2/4) / (5/4) = 1.2, its
    variance 1 / (5/4) = 0.8, and chi^2 = 0.2^2 / 1 + 0.8^2 / 4 = 0.2.

    >>> coef, cov, chi2, dof = weighted_linear_fit([[1.0], [1.0]], [1.0, 2.0], [1.0, 2.0])
    >>> coef.round(12).tolist(), cov.round(12).tolist(), round(chi2, 12), dof
    ([1.2], [[0.8]], 0.2, 1)

    y = a x + b x^2 through (1, 2) and (2, 2) with unit errors: a = 3, b = -1
    exactly (chi^2 = 0), and A^T A = [[5, 9], [9, 17]] of determinant 4, so
    the covariance is [[17, -9], [-9, 5]] / 4.

    >>> coef, cov, chi2, dof = weighted_linear_fit([[1.0, 1.0], [2.0, 4.0]], [2.0, 2.0], [1.0, 1.0])
    >>> coef.round(12).tolist(), cov.round(12).tolist(), round(chi2, 12), dof
    ([3.0, -1.0], [[4.25, -2.25], [-2.25, 1.25]], 0.0, 0)
    """
    A, y, err = (np.asarray(a, dtype=float) for a in (design, y, err))
    if A.ndim != 2:
        msg = f"weighted_linear_fit needs a two-dimensional design matrix (n, k), got shape {A.shape}"
        raise ValueError(msg)
    if y.ndim != 1 or err.shape != y.shape or A.shape[0] != y.size:
        msg = (f"weighted_linear_fit needs one value and one error per row of the design: design {A.shape},"
               f" y {y.shape}, err {err.shape}")
        raise ValueError(msg)
    if not np.all(err > 0.0):
        msg = f"weighted_linear_fit needs every error > 0 (NaN is not), got {err[~(err > 0.0)][:5].tolist()}"
        raise ValueError(msg)
    w = 1.0 / err
    Aw = A * w[:, None]
    coef, *_ = np.linalg.lstsq(Aw, y * w, rcond=None)
    cov = np.linalg.inv(Aw.T @ Aw)
    chi2 = float(np.sum(((A @ coef - y) * w) ** 2))
    return coef, cov, chi2, y.size - A.shape[1]


def weighted_polynomial(x, y, err, degree: int, x0: float = 0.0):
    """Weighted least-squares polynomial in (x - x0): coefficients, covariance, chi^2 and dof.

    Minimises chi^2 = sum(((p(x_i - x0) - y_i) / err_i)^2) over the
    coefficients of a polynomial p of the given degree: :func:`weighted_linear_fit`
    with the powers of (x - x0) as its columns.

    Parameters
    ----------
    x, y, err : array_like of shape (n,)
        Abscissae, values and the standard errors of the values (> 0).
    degree : int
        Degree of the polynomial (1 for a straight line).
    x0 : float, default 0.0
        The point the polynomial is expanded about; the mean of `x` makes
        the coefficients least correlated.

    Returns
    -------
    coef : ndarray of shape (degree + 1,)
        Coefficients, lowest power first.
    cov : ndarray of shape (degree + 1, degree + 1)
        Their covariance (A^T W A)^-1 from the stated errors, not widened
        (multiply by :func:`birge_variance` for that).
    chi2 : float
        chi^2 at the minimum.
    dof : int
        n - degree - 1.

    Examples
    --------
    Three points on y = 1 + 2 x with unit errors: the line goes through them
    (chi^2 = 0), and the covariance is that of any three unit-error points at
    x = 0, 1, 2, with S = 3, Sx = 3, Sxx = 5 and S Sxx - Sx^2 = 6:
    var(a) = Sxx / 6 = 5/6, var(b) = S / 6 = 1/2, cov(a, b) = -Sx / 6 = -1/2.

    >>> coef, cov, chi2, dof = weighted_polynomial([0.0, 1.0, 2.0], [1.0, 3.0, 5.0], [1.0, 1.0, 1.0], 1)
    >>> coef.round(12).tolist(), cov.round(12).tolist(), round(chi2, 12), dof
    ([1.0, 2.0], [[0.833333333333, -0.5], [-0.5, 0.5]], 0.0, 1)
    """
    x = np.asarray(x, dtype=float)
    return weighted_linear_fit(np.vander(x - x0, degree + 1, increasing=True), y, err)


def weighted_line(x, y, err):
    """Weighted straight line y = a + b x: (a, b), their covariance, chi^2 and dof.

    :func:`weighted_polynomial` of degree 1 about x = 0.

    Examples
    --------
    Two points with errors 1 and 2: the line through both, so chi^2 = 0 with
    no degree of freedom left.

    >>> coef, cov, chi2, dof = weighted_line([0.0, 2.0], [1.0, 0.0], [1.0, 2.0])
    >>> coef.round(12).tolist(), round(chi2, 12), dof
    ([1.0, -0.5], 0.0, 0)
    """
    return weighted_polynomial(x, y, err, 1)


def json_safe(value, *, nan_to_none: bool = True):
    """`value` made ready for strict JSON: numpy scalars as Python numbers, NaN and +-inf as None.

    Mappings become dicts with string keys and tuples become lists, at any
    depth; strings, Python numbers, booleans and None pass through.

    Parameters
    ----------
    value : object
        A number, a string, None, or mappings and sequences of them.
    nan_to_none : bool, default True
        Write NaN and +-inf as None (JSON null). With False they stay
        floats, for a writer that must refuse them rather than hide them:
        ``json.dumps(..., allow_nan=False)`` then raises.

    Returns
    -------
    object
        What :func:`json.dumps` writes without a ``default`` hook.

    Examples
    --------
    >>> json_safe({"chi2": np.float64(3.5), "dof": np.int64(2), "p": float("nan"), "cases": (1, np.inf)})
    {'chi2': 3.5, 'dof': 2, 'p': None, 'cases': [1, None]}
    >>> json_safe([np.float32(0.5), float("-inf")], nan_to_none=False)
    [0.5, -inf]
    """
    if isinstance(value, Mapping):
        return {str(k): json_safe(v, nan_to_none=nan_to_none) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v, nan_to_none=nan_to_none) for v in value]
    if hasattr(value, "item") and not isinstance(value, str):
        value = value.item()
    if nan_to_none and isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def random_effects_mean(values, errors, *, min_cases: int = 3, between_ratio: float | None = None):
    """Pool per-case estimates as random effects: a mean, its error, and the between-case standard deviation.

    Cases of a campaign are realisations (seeds) and conditions that each
    add their own offset to a quantity the model predicts constant, so the
    estimates scatter by their own errors plus a between-case standard
    deviation tau. With `min_cases` cases or more, tau^2 is the
    DerSimonian-Laird moment estimate, max(0, (Q - (k - 1)) / (S1 - S2 / S1)),
    Q the chi^2 about the inverse-variance mean, S1 and S2 the sums of the
    weights and of their squares; the pooled mean weighs each case by
    1 / (err^2 + tau^2). With fewer cases tau cannot be estimated from them:
    `between_ratio`, the scatter between seeds measured elsewhere as a
    multiple of the claimed error, then widens every case's error (tau^2 =
    (ratio^2 - 1) err^2 per case), and without it tau = 0.

    Parameters
    ----------
    values, errors : sequence of float
        One estimate per case and its standard error (> 0).
    min_cases : int
        Fewest cases from which tau is estimated.
    between_ratio : float, optional
        Seed scatter over claimed error, used below `min_cases` (>= 1).

    Returns
    -------
    mean : float
    err : float
        Standard error of the pooled mean.
    tau : float
        Between-case standard deviation (per case, from `between_ratio`, its
        root mean square).
    q : float
        The chi^2 about the inverse-variance mean, on len(values) - 1 dof.

    Examples
    --------
    Two equal cases: no scatter beyond their errors, tau = 0:

    >>> random_effects_mean([1.0, 1.0, 1.0], [0.1, 0.1, 0.1])
    (1.0, 0.05773502691896258, 0.0, 0.0)

    Three cases at 0, 1 and 2 with errors 0.1: Q = 200, S1 = 300, S2 = 30000,
    tau^2 = (200 - 2) / (300 - 100) = 0.99, and the mean's error is
    sqrt((0.01 + 0.99) / 3):

    >>> mean, err, tau, q = random_effects_mean([0.0, 1.0, 2.0], [0.1, 0.1, 0.1])
    >>> round(mean, 12), round(err, 6), round(tau**2, 6), round(q, 9)
    (1.0, 0.57735, 0.99, 200.0)
    """
    y = np.asarray(values, dtype=float)
    s = np.asarray(errors, dtype=float)
    if y.size == 0 or y.shape != s.shape or not np.all(s > 0.0):
        msg = "random_effects_mean needs one error > 0 per value, and at least one value"
        raise ValueError(msg)
    w = 1.0 / s**2
    fixed = float(np.sum(w * y) / np.sum(w))
    q = float(np.sum(w * (y - fixed) ** 2))
    k = y.size
    if k >= min_cases:
        s1, s2 = float(np.sum(w)), float(np.sum(w**2))
        tau2 = max(0.0, (q - (k - 1)) / (s1 - s2 / s1)) if s1 > s2 / s1 else 0.0
        var = s**2 + tau2
        tau = math.sqrt(tau2)
    elif between_ratio is not None:
        var = s**2 * max(1.0, between_ratio) ** 2
        tau = float(math.sqrt(np.mean(var - s**2)))
    else:
        var = s**2
        tau = 0.0
    ws = 1.0 / var
    mean = float(np.sum(ws * y) / np.sum(ws))
    return mean, float(math.sqrt(1.0 / np.sum(ws))), tau, q


def power_factor(value: float, stat_err: float, prediction: float, tolerance: float, *,
                 sys_err: float = 0.0, power: float = 0.8, confidence: float = 0.95) -> float | None:
    """How many times the data (seeds) a verdict needs to decide with `power` at the measured effect.

    With the deviation d = |value - prediction| taken as the truth, a
    campaign k times as large has a statistical error stat_err / sqrt(k). Its
    95% interval clears the nearer tolerance boundary with probability
    `power` when |d - tolerance| >= (z_95 + z_power) sqrt(stat_err^2 / k +
    sys_err^2), which gives k. Returns None when the systematic error alone
    keeps that from happening (or d sits on the boundary), and 1.0 when the
    data already have that power.

    Examples
    --------
    A deviation 0.05 inside a tolerance 0.1, with a statistical error 0.05:
    k = ((1.96 + 0.8416) * 0.05 / 0.05)^2 = 7.85:

    >>> round(power_factor(1.05, 0.05, 1.0, 0.1), 2)
    7.85
    >>> power_factor(1.0, 0.01, 1.0, 0.1)
    1.0
    >>> power_factor(1.2, 0.05, 1.0, 0.1, sys_err=0.1) is None
    True
    """
    z = float(stats.norm.ppf(0.5 + confidence / 2.0) + stats.norm.ppf(power))
    distance = abs(abs(value - prediction) - tolerance)
    need = (distance / z) ** 2 - sys_err**2
    if need <= 0.0:
        return None
    return max(1.0, stat_err**2 / need)
