r"""The model's domain a scene falls in, predicted before it runs: R/lambda and the claims it cannot test.

Bonamy & Mills derive Eqs. 9-12 and 17 for :math:`\lambda \ll R \ll H`.
Before a run, the flowing layer's thickness R is predicted from the model's
own flux condition (Q = 0 with the Eq. 11 profile) without the
:math:`\lambda \ll R` step,

.. math::

    R^2 + \lambda R + \lambda^2/2 = R_{17}^2,
    \qquad R_{17} = H \left(\frac{4\Omega}{3\dot\gamma_0}\right)^{1/2},

with the :math:`\dot\gamma_0` and :math:`\lambda` measured in the paper-scale
drum (:data:`SHEAR_RATE`, :data:`SCREENING_LENGTH`). Both relations are the
model's (:func:`model.equations.flowing_layer_thickness`, Eq. 17, and
:func:`model.equations.finite_lambda_thickness`): this module is the one
place ``dem_cases`` imports ``model``, and only ``model.equations``
(the ``dem-cases-alone`` contract of ``pyproject.toml``).

Where the model gives no prediction without the :math:`\lambda \ll R` step
(the creep below -R, the linear layer, gamma0 constant, the volume fraction's
two plateaus), a claim is judged only at R/lambda >= :data:`R_OVER_LAMBDA_MIN`,
where the dropped :math:`e^{-R/\lambda}` terms are 5%
(:data:`CLAIMS_NEEDING_R_OVER_LAMBDA`). Eq. 17's scaling is judged at any
R/lambda with the finite-lambda relation, but needs H/R >=
:data:`SCALE_SEPARATION` (:data:`CLAIMS_NEEDING_H_OVER_R`). The Omega at a
given H and the H at a given Omega that bring a scene to R/lambda = 3 are
roots of the same two relations (:func:`omega_reaching`, :func:`radius_reaching`).

Units as everywhere in drumflow: lengths in d, Omega in sqrt(g/d).
"""

import math

from scipy.optimize import brentq

from model.equations import finite_lambda_thickness, flowing_layer_thickness

__all__ = ["CLAIMS_NEEDING_H_OVER_R", "CLAIMS_NEEDING_R_OVER_LAMBDA", "R_OVER_LAMBDA_MIN", "SCALE_SEPARATION",
           "SCREENING_LENGTH", "SHEAR_RATE", "Layer", "claims_outside", "increasing_root", "layer_thickness",
           "omega_reaching", "radius_reaching"]

SHEAR_RATE = 0.65
"""gamma0 (sqrt(g/d)) used to predict R: measured in the paper-scale drum (0.650, docs/benchmarks.md)."""

SCREENING_LENGTH = 2.85
"""lambda (d) used to predict R and to compare it with: measured in the paper-scale drum (docs/benchmarks.md)."""

SCALE_SEPARATION = 3.0
"""H/R below which R is not small against H, as Eq. 17 assumes."""

R_OVER_LAMBDA_MIN = 3.0
"""R/lambda from which the e^(-R/lambda) terms that Eqs. 9-12 drop are 5% (e^-3 = 0.050)."""

CLAIMS_NEEDING_R_OVER_LAMBDA = ("creep_exponential", "creep_length", "layer_linear", "gamma0_vs_R",
                                "gamma0_vs_theta", "gamma0_vs_restitution", "nu_two_plateaus")
"""Claims of :data:`drumflow.campaign.verdicts.CLAIMS` the model gives no finite-lambda prediction for:
judged only on cases with R/lambda >= :data:`R_OVER_LAMBDA_MIN`."""

CLAIMS_NEEDING_H_OVER_R = ("R_scaling",)
"""Claims judged at any R/lambda (with the finite-lambda relation) that need H/R >= :data:`SCALE_SEPARATION`."""


class Layer:
    """The flowing layer predicted for a drum: Eq. 17's leading order and the finite-lambda R.

    Attributes
    ----------
    R_17 : float or None
        Eq. 17's leading order (d); None when it reaches the drum's radius
        (no flowing layer thinner than the drum carries the flux).
    R : float or None
        The finite-lambda R (d); 0 when R_17 <= lambda/sqrt(2), where the
        creep alone carries the flux; None with `R_17`.
    """

    __slots__ = ("H", "R", "R_17", "lam", "omega")

    def __init__(self, omega: float, H: float, R_17: float | None, R: float | None, lam: float):
        self.omega, self.H, self.R_17, self.R, self.lam = omega, H, R_17, R, lam

    @property
    def R_over_lambda(self) -> float | None:
        return None if self.R is None else self.R / self.lam

    @property
    def H_over_R(self) -> float | None:
        return None if not self.R else self.H / self.R


def layer_thickness(omega: float, H: float, *, gamma0: float = SHEAR_RATE, lam: float = SCREENING_LENGTH) -> Layer:
    r"""The flowing layer of a drum of radius `H` (d) turning at `omega` (sqrt(g/d)).

    Examples
    --------
    The 30 d drum at Omega = 0.015: R_17 = 30 (0.06 / 1.95)^(1/2) = 5.262 d,
    and R = (-2.85 + (4 R_17^2 - 2.85^2)^(1/2)) / 2 = 3.641 d:

    >>> layer = layer_thickness(0.015, 30.0)
    >>> round(layer.R_17, 3), round(layer.R, 3), round(layer.R_over_lambda, 3)
    (5.262, 3.641, 1.277)
    """
    if not omega > 0.0:
        return Layer(omega, H, 0.0, 0.0, lam)
    try:
        R_17 = flowing_layer_thickness(H=H, omega=omega, gamma0=gamma0)
    except ValueError:  # R_17 >= H: the layer would fill the drum
        return Layer(omega, H, None, None, lam)
    if not R_17 > lam / math.sqrt(2.0):
        return Layer(omega, H, R_17, 0.0, lam)
    return Layer(omega, H, R_17, finite_lambda_thickness(R_17, lam), lam)


def claims_outside(layer: Layer) -> dict[str, str]:
    """The claims a case with this layer cannot test, each with why (empty when it can test them all).

    Examples
    --------
    >>> sorted(claims_outside(layer_thickness(0.015, 30.0)))[:2]
    ['creep_exponential', 'creep_length']
    >>> claims_outside(layer_thickness(0.015, 60.0))
    {}
    """
    ratio, depth = layer.R_over_lambda, layer.H_over_R
    out = {}
    if ratio is None:
        why = "no flowing layer thinner than the drum: Eq. 17 gives R_17 >= H"
        return dict.fromkeys(CLAIMS_NEEDING_R_OVER_LAMBDA + CLAIMS_NEEDING_H_OVER_R, why)
    if ratio < R_OVER_LAMBDA_MIN:
        why = (f"R/lambda = {ratio:.3g} < {R_OVER_LAMBDA_MIN:g}, where the e^(-R/lambda) terms that Eqs. 9-12 drop"
               " exceed 5%, and the model has no finite-lambda prediction for them")
        out.update(dict.fromkeys(CLAIMS_NEEDING_R_OVER_LAMBDA, why))
    if depth is None or depth < SCALE_SEPARATION:
        shown = "no flowing layer" if depth is None else f"H/R = {depth:.3g}"
        out.update(dict.fromkeys(CLAIMS_NEEDING_H_OVER_R, f"{shown} < {SCALE_SEPARATION:g}: Eq. 17 needs H >> R"))
    return out


def increasing_root(excess, start: float, limit: float) -> float | None:
    """The root of an increasing function above `start`, bracketed by doubling up to `limit`, then Brent's method.

    `start` itself when ``excess(start) >= 0``; None when `excess` stays
    negative up to `limit`, or returns None (out of its domain) first.

    Examples
    --------
    >>> round(increasing_root(lambda x: x * x - 2.0, 1e-3, 1e3), 12)
    1.414213562373
    """
    lo = start
    if excess(lo) >= 0.0:
        return lo
    hi = lo
    while True:
        hi = min(2.0 * hi, limit)
        value = excess(hi)
        if value is None:
            return None
        if value >= 0.0:
            return brentq(excess, lo, hi, xtol=1e-14 * hi, rtol=1e-14)
        if hi >= limit:
            return None
        lo = hi


def omega_reaching(H: float, ratio: float = R_OVER_LAMBDA_MIN, *, gamma0: float = SHEAR_RATE,
                   lam: float = SCREENING_LENGTH) -> float | None:
    r"""The smallest Omega (sqrt(g/d)) at which a drum of radius `H` (d) has R/lambda = `ratio`.

    The finite-lambda R rises with Omega; the root is found on the model's
    two relations. None when even a layer as thick as the drum falls short.

    Examples
    --------
    R = 3 lambda needs R_17^2 = (9 + 3 + 1/2) lambda^2 = 12.5 lambda^2, so
    Omega = 3 gamma0 12.5 lambda^2 / (4 H^2); at H = 30 d:

    >>> round(omega_reaching(30.0), 5), round(3 * 0.65 * 12.5 * 2.85**2 / (4 * 30.0**2), 5)
    (0.055, 0.055)
    """
    def excess(omega):
        R = layer_thickness(omega, H, gamma0=gamma0, lam=lam).R
        return None if R is None else R / lam - ratio

    # Eq. 17's R_17 reaches H at Omega = 3 gamma0 / 4: every Omega below it has a layer inside the drum.
    return increasing_root(excess, 1e-12, 0.75 * gamma0 * (1.0 - 1e-12))


def radius_reaching(omega: float, ratio: float = R_OVER_LAMBDA_MIN, *, gamma0: float = SHEAR_RATE,
                    lam: float = SCREENING_LENGTH) -> float | None:
    r"""The smallest drum radius H (d) at which a drum turning at `omega` (sqrt(g/d)) has R/lambda = `ratio`.

    None when no drum has a layer thinner than itself at this Omega
    (Omega >= 3 gamma0 / 4).

    Examples
    --------
    R_17^2 = 12.5 lambda^2 again, so H = (12.5)^(1/2) lambda (3 gamma0 / (4 Omega))^(1/2);
    at Omega = 0.015:

    >>> round(radius_reaching(0.015), 3), round(12.5**0.5 * 2.85 * (3 * 0.65 / (4 * 0.015))**0.5, 3)
    (57.444, 57.444)
    """
    if not 0.0 < omega < 0.75 * gamma0:
        return None

    def excess(H):
        R = layer_thickness(omega, H, gamma0=gamma0, lam=lam).R
        return None if R is None else R / lam - ratio

    return increasing_root(excess, 1e-6, 1e12)
