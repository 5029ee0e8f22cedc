"""Censored quantiles over seeds (`rl.common.stats`): a seed that never balanced counts
as the budget, or as more than any."""

import math

import numpy as np
import pytest

from rl.common import stats
from rl.common.stats import censored_quantiles


def test_a_censored_quantile_counts_unbalanced_seeds_as_the_budget():
    failures = [4, None, 2, 9, 1, 3, 6, 8, 5, 7]        # 9 of 10 balanced
    assert stats.censored_quantile(failures, 30, 0.9) == 9   # the 9th smallest: all balanced
    assert stats.censored_quantile(failures, 30, 0.95) == 30   # the 10th: beyond the budget
    assert stats.censored_quantile(failures, 30, 0.5) == stats.censored_median(failures, 30) == 5


def test_censored_median_agrees_with_the_experiments_quartiles():
    rng = np.random.default_rng(0)
    for _ in range(50):
        count = rng.integers(0, 30, size=rng.integers(1, 9))
        balanced = rng.random(count.size) < 0.6
        median = censored_quantiles(count, balanced)[1]
        ours = stats.censored_median([int(c) if b else None for c, b in zip(count, balanced)], 30)
        assert ours == (30 if np.isinf(median) else median)


def test_an_unbalanced_seed_counts_as_more_than_any_count_or_as_the_censor():
    count, balanced = np.array([5, 1, 99, 3]), np.array([True, True, False, True])
    assert censored_quantiles(count, balanced) == (1.0, 3.0, 5.0)
    assert censored_quantiles(count, balanced, (1.0,)) == (math.inf,)     # its own 99 unused
    assert censored_quantiles(count, balanced, (1.0,), censored=30) == (30.0,)
    assert censored_quantiles(count, ~balanced, (0.5,)) == (math.inf,)


def test_a_censored_quantile_is_an_order_statistic_never_an_interpolation():
    failures = [10, 20]
    assert stats.censored_quantile(failures, 100, 0.5) == 10      # numpy's linear would say 15
    assert stats.censored_quantile(failures, 100, 0.51) == 20
    assert stats.censored_quantile([None, None], 100, 0.25) == 100
    with pytest.raises(ValueError, match="failures must be counts >= 0 or None"):
        stats.censored_quantile([1, "2"], 10)
