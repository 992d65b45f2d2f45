"""The speed/accuracy statistics: intervals that cover a known shift, detectable shifts, error laws."""

import math

import numpy as np
import pytest

from drumflow.campaign.tradeoff import (
    Shift,
    compare_to_reference,
    error_law,
    pooled_scatter,
    seed_pulls,
    tolerance_verdict,
)

TRIALS = 2000


@pytest.mark.parametrize(("n_setting", "pooled"), [(5, False), (8, False), (3, True), (2, True)])
def test_the_95_interval_covers_a_known_shift(n_setting, pooled):
    rng = np.random.default_rng(11)
    truth, sd = 0.07, 0.03
    covered = 0
    for _ in range(TRIALS):
        reference = rng.normal(1.0, sd, 6)
        setting = rng.normal(1.0 + truth, sd, n_setting)
        others = [rng.normal(5.0, sd, 5) for _ in range(4)]  # other settings share the scatter
        scatter = pooled_scatter([reference, setting, *others]) if pooled else None
        lo, hi = compare_to_reference(setting, reference, pooled=scatter).interval
        covered += lo <= truth <= hi
    assert 0.93 <= covered / TRIALS <= 0.97, covered / TRIALS


def test_the_three_seed_std_of_the_old_script_undercovers_and_the_t_interval_does_not():
    # With 3 seeds, a normal interval on the sample std covers far less than 95%:
    # the flaw the t interval with its real degrees of freedom removes.
    rng = np.random.default_rng(3)
    normal_covered = t_covered = 0
    for _ in range(TRIALS):
        reference, setting = rng.normal(0.0, 1.0, 3), rng.normal(0.0, 1.0, 3)
        se = math.sqrt(reference.var(ddof=1) / 3 + setting.var(ddof=1) / 3)
        normal_covered += abs(setting.mean() - reference.mean()) <= 1.96 * se
        pooled = pooled_scatter([reference, setting])
        lo, hi = compare_to_reference(setting, reference, pooled=pooled).interval
        t_covered += lo <= 0.0 <= hi
    assert normal_covered / TRIALS < 0.91
    assert 0.93 <= t_covered / TRIALS <= 0.97


def test_paired_comparison_removes_the_shared_run_to_run_scatter():
    rng = np.random.default_rng(5)
    runs = rng.normal(1.0, 0.05, 6)              # seed-to-seed scatter, shared by both analyses
    other = runs * 1.02 + rng.normal(0.0, 0.002, 6)
    paired = compare_to_reference(other, runs, paired=True)
    assert paired.basis == "paired"
    lo, hi = paired.relative_interval
    assert lo < 0.02 < hi and hi - lo < 0.02
    unpaired = compare_to_reference(other, runs)
    assert unpaired.se > 5 * paired.se


def test_the_detectable_shift_is_found_with_80_percent_power():
    rng = np.random.default_rng(7)
    sd = 0.04
    ideal = Shift(0.0, sd * math.sqrt(1 / 5 + 1 / 6), 9.0, 1.0, "welch")  # the scatter known exactly
    found = 0
    for _ in range(TRIALS):
        reference = rng.normal(1.0, sd, 6)
        setting = rng.normal(1.0 + ideal.detectable, sd, 5)
        lo, hi = compare_to_reference(setting, reference).interval
        found += lo > 0.0 or hi < 0.0
    assert 0.75 <= found / TRIALS <= 0.85, found / TRIALS


def test_tolerance_verdict_follows_the_verdicts_rule():
    reference = np.array([1.0, 1.01, 0.99, 1.0, 1.0, 1.0])
    near = compare_to_reference(np.array([1.01, 1.02, 1.0, 1.01, 1.01]), reference)
    far = compare_to_reference(np.array([1.20, 1.21, 1.19, 1.2, 1.2]), reference)
    vague = compare_to_reference(np.array([1.05, 0.80, 1.30, 1.0, 1.1]), reference)
    assert tolerance_verdict(near, 0.05) == "holds"
    assert tolerance_verdict(far, 0.05) == "fails"
    assert tolerance_verdict(vague, 0.05) == "inconclusive"


def test_pooled_scatter_by_hand_and_without_groups():
    sd, dof = pooled_scatter([np.array([1.0, 3.0]), np.array([10.0, 12.0, 14.0]), np.array([7.0]),
                              np.array([np.nan, 2.0, 4.0])])
    assert dof == 4
    assert sd == pytest.approx(math.sqrt((2.0 + 8.0 + 2.0) / 4.0))
    assert math.isnan(pooled_scatter([np.array([1.0])])[0])


def test_too_few_seeds_are_refused():
    with pytest.raises(ValueError, match="needs the pooled scatter"):
        compare_to_reference([1.0, 1.1], [1.0, 1.0, 1.1])
    with pytest.raises(ValueError, match="2 or more reference seeds"):
        compare_to_reference([1.0] * 5, [1.0])
    with pytest.raises(ValueError, match="as many values"):
        compare_to_reference([1.0, 2.0], [1.0, 2.0, 3.0], paired=True)


def test_error_law_recovers_the_inverse_square_root_and_its_interval_covers_it():
    rng = np.random.default_rng(2)
    times = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    covered = 0
    for _ in range(500):
        errors = 0.1 * times**-0.5 * np.exp(rng.normal(0.0, 0.1, times.size))
        lo, hi = error_law(times, errors).exponent_interval
        covered += lo <= -0.5 <= hi
    assert 0.92 <= covered / 500 <= 0.98
    with pytest.raises(ValueError, match="3 or more positive points"):
        error_law([1.0, 2.0], [0.1, 0.07])


@pytest.mark.parametrize(("claimed_over_true", "rms", "within"), [(1.0, 1.0, 0.95), (0.7, 1 / 0.7, 0.83)])
def test_seed_pulls_are_unit_wide_for_whole_errors_and_wider_for_errors_that_miss_a_part(claimed_over_true, rms,
                                                                                         within):
    """Synthetic seeds with a known error: the pulls' rms and 95% coverage follow the claimed error's share."""
    rng = np.random.default_rng(7)
    pulls = []
    for _ in range(TRIALS // 4):
        n = int(rng.integers(3, 11))
        true_err = rng.uniform(0.01, 0.03, n)
        values = 0.5 + true_err * rng.standard_normal(n)
        pulls.extend(seed_pulls(values, claimed_over_true * true_err))
    pulls = np.asarray(pulls)
    assert math.sqrt(np.mean(pulls**2)) == pytest.approx(rms, rel=0.04)
    assert np.mean(np.abs(pulls) < 1.96) == pytest.approx(within, abs=0.015)


def test_seed_pulls_drop_failed_fits_and_need_three_runs():
    assert seed_pulls([1.0, np.nan, 1.0], [0.1, 0.1, 0.1]).size == 0
    assert seed_pulls([1.0, 2.0, 3.0, np.nan], [0.1, 0.1, 0.1, 0.1]).size == 3
    with pytest.raises(ValueError, match="one length"):
        seed_pulls([1.0, 2.0, 3.0], [0.1, 0.1])
