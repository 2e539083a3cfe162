"""Spread over scenarios: a suite's mean with a bootstrap interval, and paired differences.

One scenario gives one number; a suite gives a sample of them. The mean of
a metric over a suite's scenarios comes with a percentile bootstrap
interval (scenarios resampled with replacement, `scipy.stats.bootstrap`),
and two trackers run on the same scenarios are compared by the paired
bootstrap of their per-scenario differences: when that interval holds 0,
the suite cannot tell them apart (a tie). Resampling is seeded, so the same
values give the same interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["N_RESAMPLES", "Difference", "Interval", "mean_interval", "paired_difference"]

N_RESAMPLES = 10_000
"""Bootstrap resamples per interval."""


@dataclass(frozen=True)
class Interval:
    """The mean of ``n`` finite values and its bootstrap interval [``low``, ``high``]
    at ``level`` (NaN bounds with fewer than 2 values)."""

    mean: float
    low: float
    high: float
    n: int
    level: float

    def __str__(self) -> str:
        if not np.isfinite(self.mean):
            return "-"
        if not np.isfinite(self.low):
            return f"{self.mean:.3f}"
        return f"{self.mean:.3f} [{self.low:.3f}, {self.high:.3f}]"


@dataclass(frozen=True)
class Difference:
    """Mean of ``a - b`` over the scenarios both have, with its paired bootstrap interval;
    ``tie`` when the interval holds 0 (or cannot be computed)."""

    interval: Interval

    @property
    def tie(self) -> bool:
        i = self.interval
        return not (np.isfinite(i.low) and (i.low > 0 or i.high < 0))


def mean_interval(
    values: Sequence[float] | np.ndarray,
    level: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> Interval:
    """Mean of the finite ``values`` (one per scenario) and its percentile bootstrap interval.

    NaN values (a metric a scenario does not define, e.g. occlusion recovery
    without occlusions) are left out, and ``n`` says how many remained.
    """
    from scipy.stats import bootstrap

    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return Interval(float("nan"), float("nan"), float("nan"), 0, level)
    mean = float(x.mean())
    if x.size < 2:
        return Interval(mean, float("nan"), float("nan"), int(x.size), level)
    if np.all(x == x[0]):  # every resample has the same mean
        return Interval(mean, mean, mean, int(x.size), level)
    res = bootstrap(
        (x,),
        np.mean,
        n_resamples=n_resamples,
        confidence_level=level,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    ci = res.confidence_interval
    return Interval(mean, float(ci.low), float(ci.high), int(x.size), level)


def paired_difference(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    level: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> Difference:
    """``a - b`` per scenario (the same scenarios, in the same order), resampled in pairs:
    the mean difference and its interval; scenarios where either is NaN are left out."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f"paired values differ in length: {x.shape} and {y.shape}")
    return Difference(mean_interval(x - y, level, n_resamples, seed))
