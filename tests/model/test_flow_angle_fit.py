"""The fit of Eq. 14 has the straight line's analytic error bars and refuses what it cannot fit."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from model import FitError, fit_flow_angle


def test_flow_angle_fit_known_errors():
    # equal errors s on a straight line: var(p) = s^2 / sum (omega - mean)^2,
    # var(phi_M) = s^2 sum omega^2 / (n sum (omega - mean)^2)
    omega = np.array([0.0005, 0.001, 0.002, 0.003, 0.004])
    phi_M, p, s = math.radians(27.5), 32.6, 1e-3
    noise = np.array([1, -1, 0.5, -0.5, 0.0]) * 1e-4  # small, so chi2_red < 1 and no widening
    fit = fit_flow_angle(omega, phi_M + p * omega + noise, np.full(5, s))
    sxx = float(np.sum((omega - omega.mean()) ** 2))
    assert_allclose(fit.p_err, s / math.sqrt(sxx), rtol=1e-10)
    assert_allclose(fit.phi_M_err, s * math.sqrt(np.sum(omega**2) / (5 * sxx)), rtol=1e-10)
    assert abs(fit.p - p) < 3 * fit.p_err and abs(fit.phi_M - phi_M) < 3 * fit.phi_M_err


def test_flow_angle_fit_rejects_bad_input():
    with pytest.raises(FitError, match="at least 3 points"):
        fit_flow_angle([0.001, 0.002], [0.5, 0.55])
    with pytest.raises(FitError, match="two different rotation rates"):
        fit_flow_angle([0.001] * 3, [0.5, 0.55, 0.6])
    with pytest.raises(ValueError, match=r"^theta contains nan"):
        fit_flow_angle([0.001, 0.002, 0.003], [0.5, np.nan, 0.6])
