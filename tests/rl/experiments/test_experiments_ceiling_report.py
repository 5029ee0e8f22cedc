"""rl.experiments.ceiling_report: what a per-trial chance means for a learner, and where the
ceiling lies against a controller's interval (the report itself is checked through
`ceiling.write` in test_experiments_ceiling.py)."""

import math

import pytest

from rl.experiments import ceiling_report


def test_the_geometric_arithmetic_of_a_per_trial_chance():
    assert ceiling_report.expected_failures(0.5) == 1.0
    assert ceiling_report.expected_failures(0.0) == math.inf
    assert ceiling_report.within(0.5, 2) == 0.75 and ceiling_report.within(1.0, 1) == 1.0


@pytest.mark.parametrize("ceiling, where", [(0.5, "inside"), (0.9, "above"), (0.1, "below")])
def test_the_ceiling_lies_inside_above_or_below_an_interval(ceiling, where):
    assert ceiling_report.place({"low": 0.3, "high": 0.6}, ceiling) == where
