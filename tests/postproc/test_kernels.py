"""Kernels: exact sphere volumes, normalisation, and the Gaussian's closed form."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad

from postproc.kernels import make_kernel, sphere_slab_volume, spread_to_bins


def test_slab_volume_known_values():
    r = 0.5
    assert_allclose(sphere_slab_volume(-1.0, 1.0, r), math.pi / 6, rtol=1e-15)
    assert_allclose(sphere_slab_volume(0.0, 1.0, r), math.pi / 12, rtol=1e-15)
    # A cap of height h: pi h^2 (3 r - h) / 3.
    h = 0.2
    assert_allclose(sphere_slab_volume(r - h, r, r), math.pi * h * h * (3 * r - h) / 3, rtol=1e-14)
    assert sphere_slab_volume(0.6, 0.9, r) == 0.0


@given(
    z=st.floats(-3.0, 3.0),
    radius=st.floats(0.2, 0.8),
    width=st.floats(0.05, 2.0),
)
@settings(max_examples=60, deadline=None)
def test_heaviside_bins_share_out_the_whole_grain(z, radius, width):
    kernel = make_kernel("heaviside", width)
    centers = np.arange(-8.0, 8.0, width) + 0.5 * width
    grain, bins, q = spread_to_bins(kernel, np.array([z]), np.array([radius]), centers, width)
    assert_allclose(np.sum(q) * width, 4 / 3 * math.pi * radius**3, rtol=1e-12)


@pytest.mark.parametrize("width", [0.2, 0.5, 1.0])
@pytest.mark.parametrize("u", [0.0, 0.3, 0.9, 1.7])
def test_gaussian_closed_form_matches_quadrature(width, u):
    r = 0.5
    kernel = make_kernel("gaussian", width)

    def integrand(zeta):
        return math.pi * (r * r - zeta * zeta) * math.exp(-0.5 * ((u - zeta) / width) ** 2) / (width * math.sqrt(2 * math.pi))

    expected = quad(integrand, -r, r, epsabs=1e-14)[0]
    # atol: the Gaussian is cut 5 widths beyond the grain (1e-6 of the peak).
    assert_allclose(kernel.volume_density(u, r), expected, rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("name", ["heaviside", "gaussian"])
def test_kernels_integrate_to_the_grain_volume(name):
    kernel = make_kernel(name, 0.4)
    u = np.linspace(-5, 5, 20001)
    total = np.trapezoid(kernel.volume_density(u, 0.5), u)
    assert_allclose(total, math.pi / 6, rtol=1e-6)


@pytest.mark.parametrize("name", ["heaviside", "gaussian"])
def test_average_of_linear_function_is_exact(name):
    kernel = make_kernel(name, 0.7)
    z = np.array([-3.0, 0.0, 2.5])
    assert_allclose(kernel.average(lambda x: 2.0 * x + 1.0, z), 2.0 * z + 1.0, rtol=1e-12)


@pytest.mark.parametrize(("name", "width"), [("box", 0.5), ("gaussian", 0.0), ("heaviside", -1.0)])
def test_bad_kernel(name, width):
    with pytest.raises(ValueError, match="kernel"):
        make_kernel(name, width)
