"""drumflow_base.stats: Birge widening by hand and at its edges."""

import doctest
import math

import pytest

import drumflow_base.stats
from drumflow_base.stats import birge_scale, birge_variance


def test_docstring_examples():
    result = doctest.testmod(drumflow_base.stats)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(("chi2", "dof", "scale"), [
    (4.0, 1, 2.0),      # chi2/dof = 4: errors twice as large
    (36.0, 4, 3.0),     # chi2/dof = 9
    (10.0, 10, 1.0),    # scatter as stated
    (0.5, 10, 1.0),     # smaller scatter never narrows
    (0.0, 3, 1.0),
    (7.0, 0, 1.0),      # no degrees of freedom: nothing to judge by
    (7.0, -2, 1.0),
    (math.inf, 2, math.inf),
])
def test_birge_scale_by_hand(chi2, dof, scale):
    assert birge_scale(chi2, dof) == scale
    assert birge_variance(chi2, dof) == scale**2


def test_birge_variance_is_the_reduced_chi2_above_one():
    assert birge_variance(12.0, 3) == 4.0
    assert birge_variance(3.0000001, 3) > 1.0
    assert birge_scale(2.0, 1) == pytest.approx(math.sqrt(2.0), rel=1e-15)


def test_a_nan_chi2_does_not_widen():
    assert birge_variance(math.nan, 3) == 1.0 and birge_scale(math.nan, 3) == 1.0
