r"""Coarse-graining kernels: how much of a grain's volume a depth bin receives.

A kernel turns a grain of radius :math:`r` centred at depth :math:`z_i` into a
volume per unit depth :math:`q(z - z_i)` seen at depth :math:`z`, with
:math:`\int q\,dz = V = \tfrac{4}{3}\pi r^3`. The grain's cross-section
:math:`A(\zeta) = \pi (r^2 - \zeta^2)` for :math:`|\zeta| \le r` is always
resolved exactly, so the volume fraction of a packing comes out right at any
bin width:

``heaviside`` (width :math:`w`)
    the exact volume of the sphere inside the bin
    :math:`[z - w/2, z + w/2]`, divided by :math:`w`;
``gaussian`` (width :math:`w`, the standard deviation)
    the cross-section convolved with a Gaussian:
    :math:`q(u) = \int_{-r}^{r} A(\zeta)\, G_w(u - \zeta)\, d\zeta`,
    evaluated in closed form with error functions.

All lengths are in grain diameters. The module owns the kernel maths only;
:mod:`postproc.profiles` applies it.

Example
-------
>>> import numpy as np
>>> k = make_kernel("gaussian", 0.5)
>>> u = np.linspace(-6, 6, 4801)
>>> round(float(np.sum(k.volume_density(u, 0.5)) * (u[1] - u[0])), 6)  # pi/6
0.523599
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

KERNELS = ("heaviside", "gaussian")

_SQRT_2PI = math.sqrt(2.0 * math.pi)


def sphere_slab_volume(lo, hi, radius):
    r"""Volume of a sphere centred at 0 lying between the planes ``lo`` and ``hi``.

    Parameters
    ----------
    lo, hi : array_like
        Positions of the two planes relative to the centre, ``lo <= hi``
        (grain diameters). Broadcast together with `radius`.
    radius : array_like
        Sphere radius (grain diameters).

    Returns
    -------
    ndarray
        :math:`\pi [r^2\zeta - \zeta^3/3]` between
        :math:`\max(lo, -r)` and :math:`\min(hi, r)`, or 0 if they do not
        overlap.

    Example
    -------
    >>> round(float(sphere_slab_volume(-1.0, 1.0, 0.5)), 6)  # whole sphere, pi/6
    0.523599
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    r = np.asarray(radius, dtype=np.float64)
    a = np.clip(lo, -r, r)
    b = np.clip(hi, -r, r)
    vol = np.pi * (r * r * (b - a) - (b**3 - a**3) / 3.0)
    return np.maximum(vol, 0.0)


@dataclass(frozen=True)
class Kernel:
    """Base class: a kernel of a given width (grain diameters)."""

    width: float

    name = "kernel"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.width) and self.width > 0):
            msg = f"kernel width={self.width!r} must be a finite number > 0 (grain diameters)"
            raise ValueError(msg)

    @property
    def support(self) -> float:
        """How far beyond the grain's surface the kernel reaches (grain diameters)."""
        raise NotImplementedError

    def volume_density(self, u, radius):
        """Volume per unit depth at offset ``u = z - z_i`` from a grain of `radius`."""
        raise NotImplementedError

    def average(self, func, z, n_points: int = 41):
        """Kernel-weighted average of ``func(z')`` around each point of `z`.

        Used for the sampled width of the strip near the drum wall.

        Parameters
        ----------
        func : callable
            Vectorised function of depth.
        z : ndarray of shape (n,)
            Where to evaluate.
        n_points : int
            Quadrature points.

        Returns
        -------
        ndarray of shape (n,)
        """
        raise NotImplementedError


@dataclass(frozen=True)
class HeavisideKernel(Kernel):
    """Bins of width `width`: the exact grain volume inside each bin, per unit depth."""

    name = "heaviside"

    @property
    def support(self) -> float:
        return 0.5 * self.width

    def volume_density(self, u, radius):
        h = 0.5 * self.width
        u = np.asarray(u, dtype=np.float64)
        return sphere_slab_volume(u - h, u + h, radius) / self.width

    def average(self, func, z, n_points: int = 41):
        z = np.asarray(z, dtype=np.float64)
        t = (np.arange(n_points) + 0.5) / n_points - 0.5
        return np.mean(func(z[:, None] + self.width * t[None, :]), axis=1)


@dataclass(frozen=True)
class GaussianKernel(Kernel):
    """A Gaussian of standard deviation `width` convolved with the grain's cross-section."""

    name = "gaussian"

    #: The Gaussian is cut at this many standard deviations (relative error < 1e-6).
    cutoff = 5.0

    @property
    def support(self) -> float:
        return self.cutoff * self.width

    def volume_density(self, u, radius):
        s = self.width
        u = np.asarray(u, dtype=np.float64)
        r = np.asarray(radius, dtype=np.float64)
        a = (u - r) / s
        b = (u + r) / s
        pa = np.exp(-0.5 * a * a) / _SQRT_2PI
        pb = np.exp(-0.5 * b * b) / _SQRT_2PI
        dphi = ndtr(b) - ndtr(a)
        q = np.pi * ((r * r - u * u) * dphi + 2.0 * u * s * (pa - pb) - s * s * (dphi + a * pa - b * pb))
        q = np.where(np.abs(u) <= r + self.support, q, 0.0)
        return np.maximum(q, 0.0)

    def average(self, func, z, n_points: int = 41):
        z = np.asarray(z, dtype=np.float64)
        t = np.linspace(-self.cutoff, self.cutoff, n_points)
        w = np.exp(-0.5 * t * t)
        w /= w.sum()
        return func(z[:, None] + self.width * t[None, :]) @ w


def make_kernel(name: str, width: float) -> Kernel:
    """Build a kernel by name.

    Parameters
    ----------
    name : {"heaviside", "gaussian"}
    width : float
        Bin width (heaviside) or standard deviation (gaussian), grain diameters.

    Returns
    -------
    Kernel

    Raises
    ------
    ValueError
        For an unknown name or a width that is not > 0.
    """
    if name == "heaviside":
        return HeavisideKernel(float(width))
    if name == "gaussian":
        return GaussianKernel(float(width))
    msg = f"kernel={name!r} must be one of {', '.join(KERNELS)}"
    raise ValueError(msg)


def spread_to_bins(kernel: Kernel, z, radius, centers, spacing: float):
    """Sparse (grain, bin, volume density) triplets for grains at depths `z`.

    Parameters
    ----------
    kernel : Kernel
    z : ndarray of shape (n,)
        Grain centre depths (grain diameters).
    radius : ndarray of shape (n,)
        Grain radii (grain diameters).
    centers : ndarray of shape (m,)
        Evenly spaced evaluation depths, ascending.
    spacing : float
        Their spacing.

    Returns
    -------
    grain : ndarray of int
        Index into `z` of each triplet.
    bin : ndarray of int
        Index into `centers`.
    q : ndarray of float
        Volume per unit depth of that grain at that bin (grain diameters squared).
    """
    z = np.asarray(z, dtype=np.float64)
    radius = np.asarray(radius, dtype=np.float64)
    n = z.size
    m = centers.size
    if n == 0 or m == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    reach = float(np.max(radius)) + kernel.support
    span = int(math.ceil(2.0 * reach / spacing)) + 2
    first = np.floor((z - reach - centers[0]) / spacing).astype(np.int64)
    offsets = np.arange(span, dtype=np.int64)
    bins = first[:, None] + offsets[None, :]
    u = centers[0] + bins * spacing - z[:, None]
    q = kernel.volume_density(u, radius[:, None])
    keep = (bins >= 0) & (bins < m) & (q > 0)
    grain = np.broadcast_to(np.arange(n)[:, None], bins.shape)[keep]
    return grain, bins[keep], q[keep]
