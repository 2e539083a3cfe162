"""Suite spread: bootstrap intervals of a mean and of paired differences."""

from __future__ import annotations

import numpy as np
import pytest

from mhbench.metrics.bootstrap import mean_interval, paired_difference


def _by_hand(x: np.ndarray, n: int = 20_000, seed: int = 1) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(n, len(x)))].mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def test_interval_is_the_percentile_bootstrap() -> None:
    x = np.array([0.91, 0.84, 0.62, 0.97, 0.88, 0.75, 0.93, 0.55, 0.81, 0.9])
    iv = mean_interval(x)
    low, high = _by_hand(x)
    assert iv.mean == pytest.approx(x.mean()) and iv.n == 10 and iv.level == 0.95
    assert iv.low == pytest.approx(low, abs=0.01) and iv.high == pytest.approx(high, abs=0.01)
    assert x.min() < iv.low < iv.mean < iv.high < x.max()
    assert mean_interval(x) == iv  # seeded: the same values, the same interval


def test_degenerate_samples() -> None:
    same = mean_interval([0.5, 0.5, 0.5])
    assert (same.mean, same.low, same.high) == (0.5, 0.5, 0.5)
    one = mean_interval([0.7])
    assert one.mean == 0.7 and np.isnan(one.low) and np.isnan(one.high) and one.n == 1
    none = mean_interval([float("nan")])
    assert none.n == 0 and np.isnan(none.mean)
    assert str(none) == "-" and str(one) == "0.700"


def test_nan_scenarios_are_left_out() -> None:
    iv = mean_interval([0.2, float("nan"), 0.4, 0.6])
    assert iv.n == 3 and iv.mean == pytest.approx(0.4)


def test_paired_difference_and_ties() -> None:
    a = np.array([0.90, 0.80, 0.70, 0.95, 0.60, 0.85])
    better = paired_difference(a + 0.02, a)  # 0.02 better on every scenario: no tie
    assert better.interval.mean == pytest.approx(0.02) and not better.tie
    worse = paired_difference(a - 0.05 + np.array([0, 0.01, -0.01, 0, 0.02, -0.02]), a)
    assert worse.interval.high < 0 and not worse.tie
    noise = np.array([0.03, -0.02, 0.01, -0.04, 0.02, 0.0])
    assert paired_difference(a + noise, a).tie  # as often better as worse: a tie
    # unpaired, the same 0.02 gain would drown in the spread between scenarios
    assert mean_interval(a + 0.02).low < mean_interval(a).high


def test_paired_difference_needs_the_same_scenarios() -> None:
    with pytest.raises(ValueError, match="differ in length"):
        paired_difference([1.0, 2.0], [1.0])
    d = paired_difference([0.5, float("nan"), 0.7], [0.4, 0.3, float("nan")])
    assert d.interval.n == 1 and d.tie  # one pair left: no interval, so no claim
