"""The least chance of failing under exploration (`rl.true_model.survival.SurvivalTable`):
what it holds at rest and past the failure angle, and its hazard's extrapolation past
the backups solved."""

import math

import numpy as np
import pytest

from rl.true_model.survival import SurvivalTable


def test_the_table_extrapolates_its_hazard():
    short = SurvivalTable(angle_points=31, rate_points=61).solve(150)
    long = SurvivalTable(angle_points=31, rate_points=61).solve(300)
    assert 0 < long.survival(300) < short.survival(150) < 1
    assert short.survival(300) == pytest.approx(long.survival(300), rel=0.02)
    assert SurvivalTable(greedy_probability=1.0, angle_points=31,
                         rate_points=61).solve(50).survival(50) == 1.0


def test_the_table_is_the_chance_of_failing_and_one_past_the_failure_angle():
    table = SurvivalTable(angle_points=31, rate_points=61).solve(60)
    rest = np.zeros((1, 4))                         # (x, θ, ẋ, θ̇) upright at rest
    assert table(rest)[0] == pytest.approx(1 - table.survival(60))
    fallen = np.array([[0.0, math.radians(12), 0.0, 0.0], [3.0, -math.radians(13), 1.0, 0.0]])
    np.testing.assert_array_equal(table(fallen), [1.0, 1.0])
    tilted = np.array([[0.0, math.radians(6), 0.0, 1.0]])
    assert table(rest)[0] <= table(tilted)[0] <= 1.0
    assert SurvivalTable(angle_points=31, rate_points=61).solve(30).survival(30) >= (
        table.survival(60))
