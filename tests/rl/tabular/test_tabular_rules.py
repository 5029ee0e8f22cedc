"""The rules SVI shares with SVIC (`rl.tabular.rules`): the exploration schedule ξ_t and
the n-step return with Watkins' cut, by hand and against their plain recursions."""

import numpy as np
import pytest

from rl.tabular.rules import (greedy_probability, n_step_return, scheduled_greedy_probability,
                              watkins_backup)


def test_the_schedule_takes_exploration_to_zero():
    np.testing.assert_allclose(greedy_probability(0.85, None, [0, 10]), [0.85, 0.85])
    np.testing.assert_allclose(greedy_probability(0.85, 10.0, [0, 10, 1e9]),
                               [0.85, 1 - 0.075, 1.0], atol=1e-8)
    assert greedy_probability(0.6, 5.0, 3).shape == ()


def test_the_compiled_schedule_is_the_same_on_scalars_and_arrays():
    t = np.random.default_rng(0).integers(0, 10_000, 50)
    array = greedy_probability(0.3, 77.0, t)
    for step, value in zip(t, array):
        assert scheduled_greedy_probability(0.3, 77.0, int(step)) == value
        assert value == 1 - (1 - 0.3) * 77.0 / (77.0 + step)


def test_watkins_backup_by_hand():
    assert watkins_backup(5.0, 0.0, 1.0, 0.9, 10.0) == 5.0          # the cut: V(x_j)
    assert watkins_backup(5.0, 1.0, 1.0, 0.9, 10.0) == 1.0 + 0.9 * 10.0
    assert watkins_backup(5.0, 0.5, 1.0, 0.9, 10.0) == pytest.approx(0.5 * 5.0 + 0.5 * 10.0)


def test_n_step_return_follows_greedy_actions_and_cuts_after_exploratory_ones():
    rewards = np.array([[0.0, 0.0, -1.0], [0.5, 1.0, 2.0], [0.5, 1.0, 2.0], [1.0, 7.0, 7.0]])
    discounts = np.array([[0.9, 0.9, 0.0], [0.9, 0.9, 0.9], [0.9, 0.9, 0.9], [0.9, 0.9, 0.9]])
    greedy = np.array([[True, True, True], [True, True, True], [True, False, True],
                       [True, True, True]])
    values = np.array([[5.0, 5.0, 5.0], [5.0, 4.0, 3.0], [5.0, 4.0, 3.0], [5.0, 4.0, 3.0]])
    bootstrap = np.array([10.0, 10.0, 10.0, 10.0])
    count = np.array([3, 3, 3, 1])
    np.testing.assert_allclose(n_step_return(rewards, discounts, greedy, values, bootstrap,
                                             count), [
        0.9 * 0.9 * -1.0,                       # a failure bootstraps nothing
        0.5 + 0.9 * (1.0 + 0.9 * (2.0 + 0.9 * 10.0)),
        0.5 + 0.9 * 4.0,                        # cut: k_1 explored, B_1 = max_i CMAC_i(x_1)
        1.0 + 0.9 * 10.0])                      # one queued: the one-step target


def _plain_return(rewards, discounts, traces, values, bootstrap, count):
    """One run's n-step return as a plain recursion (B_count = bootstrap)."""
    def backup(j):
        if j == count:
            return bootstrap
        through = rewards[j] + discounts[j] * backup(j + 1)
        return (1 - traces[j]) * values[j] + traces[j] * through
    return rewards[0] + discounts[0] * backup(1)


def test_n_step_return_is_the_plain_recursion_on_random_inputs():
    random = np.random.default_rng(3)
    runs, n = 40, 5
    rewards, values = random.normal(size=(runs, n)), random.normal(size=(runs, n))
    discounts = random.choice([0.0, 0.9, 0.99], size=(runs, n))
    traces = np.where(random.random((runs, n)) < 0.3, 0.0, random.random((runs, n)))
    bootstrap = random.normal(size=runs)
    count = random.integers(1, n + 1, runs)
    got = n_step_return(rewards, discounts, traces, values, bootstrap, count)
    for b in range(runs):
        assert got[b] == _plain_return(rewards[b], discounts[b], traces[b], values[b],
                                       bootstrap[b], count[b])


def test_greedy_flags_are_traces_of_one_and_zero():
    random = np.random.default_rng(4)
    runs, n = 30, 4
    rewards, values = random.normal(size=(runs, n)), random.normal(size=(runs, n))
    discounts = np.full((runs, n), 0.99)
    greedy = random.random((runs, n)) < 0.7
    bootstrap, count = random.normal(size=runs), random.integers(1, n + 1, runs)
    np.testing.assert_array_equal(
        n_step_return(rewards, discounts, greedy, values, bootstrap, count),
        n_step_return(rewards, discounts, greedy.astype(float), values, bootstrap, count))
    # a greedy step backs up through r + γ B, an exploratory one cuts to V(x_j)
    expected = np.asarray(bootstrap, dtype=float)
    for j in range(n - 1, 0, -1):
        step = np.where(greedy[:, j], rewards[:, j] + discounts[:, j] * expected, values[:, j])
        expected = np.where(j < count, step, expected)
    np.testing.assert_array_equal(
        n_step_return(rewards, discounts, greedy, values, bootstrap, count),
        rewards[:, 0] + discounts[:, 0] * expected)
