"""Quantiles over seeds where some never got there: censored order statistics.

A seed that never balanced (never reached the goal, ...) within its budget has no
count; it counts as more than any count (+inf, the experiments' reports) or as the
budget (a tuning's score). The quantiles are order statistics, numpy's
"inverted_cdf" with no interpolation, so each is a count some seed measured, or the
censored value where fewer seeds than that share got there.
"""

import math

import numpy as np

from tasks.checks import is_real


def censored_quantiles(count, balanced, qs=(0.25, 0.5, 0.75), censored=math.inf):
    """The quantiles `qs` of per-seed `count`s, a seed not `balanced` counting as
    `censored` (+inf: more than any budget) whatever its count; a tuple of floats."""
    values = np.where(balanced, count, censored)
    return tuple(float(np.quantile(values, q, method="inverted_cdf")) for q in qs)


def censored_quantile(failures, budget, quantile=0.5):
    """The `quantile` of failures before balance, a seed that never balanced (None)
    counting as `budget` (`censored_quantiles` at one quantile): a measured count, or
    the budget where fewer than that share of the seeds balanced. At 0.5, the lower
    median. ValueError for no seed or a count that is not a number >= 0."""
    values = [budget if f is None else f for f in failures]
    if not values:
        raise ValueError("censored_quantile needs at least one seed")
    if not all(is_real(v) and v >= 0 for v in values):
        raise ValueError(f"failures must be counts >= 0 or None, got {list(failures)}")
    balanced = [f is not None for f in failures]
    return censored_quantiles(np.asarray(values, dtype=float), balanced, (quantile,), budget)[0]


def censored_median(failures, budget):
    """`censored_quantile` at 0.5: the lower middle order statistic."""
    return censored_quantile(failures, budget, 0.5)
