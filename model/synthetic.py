"""Synthetic depth profiles drawn from the model, with known truth and known noise.

This module owns the noise model used by the tests and by
``benchmarks/model_coverage.py`` to check that fits give back their parameters
and that their error bars cover the truth as often as they claim. Its defaults
mimic the DEM profiles of a small drum: bins half a grain diameter apart, a
few per cent of relative scatter and a noise floor of 1e-4 sqrt(g d).
"""

import math

import numpy as np

from model._validate import check_scalar
from model.equations import velocity_profile

__all__ = ["depth_grid", "synthetic_profile"]


def depth_grid(*, gamma0, lam, R, noise_floor=1e-4, spacing=0.5, margin=3.0):
    """Bin centres from below the depth where the creep meets the noise floor up to the surface.

    Parameters
    ----------
    gamma0, lam, R : float
        Model parameters (sqrt(g/d), d, d), used only to choose the depth range.
    noise_floor : float, default 1e-4
        Velocity, in sqrt(g d), where the creep disappears into the noise.
    spacing : float, default 0.5
        Bin width, in grain diameters.
    margin : float, default 3.0
        Extra depth below the noise-floor crossing, in grain diameters.

    Returns
    -------
    ndarray of shape (n_bins,)
        Depths in grain diameters, increasing, the top one at ``-spacing / 2``.

    Examples
    --------
    >>> z = depth_grid(gamma0=0.5, lam=2.0, R=4.0)
    >>> float(z[-1]), bool(z[0] < -4.0 - 8.0)
    (-0.25, True)
    """
    gamma0 = check_scalar("gamma0", gamma0, gt=0.0)
    lam = check_scalar("lam", lam, gt=0.0)
    R = check_scalar("R", R, ge=0.0)
    noise_floor = check_scalar("noise_floor", noise_floor, gt=0.0)
    spacing = check_scalar("spacing", spacing, gt=0.0)
    v_interface = 0.5 * gamma0 * lam
    creep_depth = 0.5 * lam * max(math.log(v_interface / noise_floor), 0.0)
    bottom = R + creep_depth + margin
    n = int(math.ceil(bottom / spacing))
    return -spacing * (np.arange(n, 0, -1) - 0.5)


def synthetic_profile(z, *, gamma0, lam, R, omega=0.0, H=None, form="asymptotic", rel_noise=0.03, noise_floor=1e-4, rng):
    """Draw a noisy velocity profile from the model, with its exact error bars.

    Parameters
    ----------
    z : array_like of shape (n_bins,)
        Depths, in grain diameters (z <= 0).
    gamma0, lam, R, omega, H, form
        As in :func:`model.velocity_profile`.
    rel_noise : float, default 0.03
        Relative standard deviation of the noise.
    noise_floor : float, default 1e-4
        Absolute standard deviation added in quadrature, in sqrt(g d).
    rng : numpy.random.Generator
        The random generator; pass one seeded by the caller.

    Returns
    -------
    v : ndarray of shape (n_bins,)
        Noisy velocities, in sqrt(g d). Deep points scatter around zero.
    v_err : ndarray of shape (n_bins,)
        The standard deviation each point was drawn with,
        sqrt((rel_noise v)^2 + noise_floor^2), with v the true velocity
        without the drum term.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> v, v_err = synthetic_profile([-1.0, -8.0], gamma0=0.5, lam=2.0, R=4.0, rng=rng)
    >>> v_err.round(5).tolist()
    [0.06, 0.00029]
    """
    rel_noise = check_scalar("rel_noise", rel_noise, ge=0.0)
    noise_floor = check_scalar("noise_floor", noise_floor, ge=0.0)
    truth = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, omega=omega, H=H, form=form)
    shear = velocity_profile(z, gamma0=gamma0, lam=lam, R=R, form=form)
    v_err = np.sqrt((rel_noise * np.asarray(shear)) ** 2 + noise_floor**2)
    if not np.all(v_err > 0.0):
        msg = "rel_noise and noise_floor give a zero error bar; make noise_floor > 0"
        raise ValueError(msg)
    v = np.asarray(truth) + v_err * rng.standard_normal(np.shape(v_err))
    return v, v_err
