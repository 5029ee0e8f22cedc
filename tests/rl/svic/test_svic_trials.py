"""Each seed's trials (`rl.svic.trials.Trials`): the counters a learning step moves, a
trial's end, its records, and ξ_t now and at x'."""

import math
import types

import numpy as np

from rl.svic import SVICConfig, greedy_probability
from rl.svic.trials import DONE, LEARN, PHASES, Trials


def ended_step(steps, failed, truncated, cart_position):
    return types.SimpleNamespace(steps=np.array(steps), failed=np.array(failed),
                                 truncated=np.array(truncated),
                                 observation={"cart_position": np.array(cart_position)})


def test_a_learning_step_counts_and_tracks_the_peak_speed():
    trials = Trials(3)
    assert PHASES == (LEARN, 1, DONE) and (trials.phase == LEARN).all()
    trials.stepped(np.array([True, False, True]), np.array([0.5, 9.0, 1.0]))
    trials.stepped(np.array([True, False, False]), np.array([0.25, 9.0, 3.0]))
    np.testing.assert_array_equal(trials.learn_steps, [2, 0, 1])
    np.testing.assert_array_equal(trials.trial_start, [False, True, False])
    np.testing.assert_array_equal(trials.peak, [0.5, 0.0, 1.0])
    trials.restart(np.array([0]))
    assert trials.trial_start[0] and trials.peak[0] == 0.0 and trials.learn_steps[0] == 2


def test_an_ended_trial_is_recorded_with_or_without_its_judgement():
    trials = Trials(2)
    trials.stepped(np.array([True, True]), np.array([0.5, 2.0]))
    trials.end(np.array([0, 1]), ended_step([7, 100], [True, False], [False, True], [0.3, -1.5]))
    np.testing.assert_array_equal(trials.trial, [1, 1])
    np.testing.assert_array_equal(trials.balanced, [False, True])
    first, = trials.records(np.array([0]), [10, 11], np.array([4, 0]))
    assert first[:8] == (10, 1, 7, True, False, 0.5, 0.3, -1) and first.clipped == 4
    assert first.greedy_balanced is False and math.isnan(first.greedy_peak_speed)
    second, = trials.records(np.array([1]), [10, 11], np.array([4, 0]),
                             np.array([[100, 1, 0.75, 0.5]]))
    assert second.balanced and second.final_position == 1.5
    assert second[7:11] == (100, True, 0.75, 0.5)


def test_greedy_probabilities_now_and_at_the_next_state():
    trials = Trials(2)
    trials.learn_steps[:] = [0, 40]
    trials.trial[:] = [3, 5]
    steps = SVICConfig(exploration_decay=10.0)
    np.testing.assert_array_equal(trials.greedy_probabilities(steps),
                                  greedy_probability(0.85, 10.0, [0, 40]))
    np.testing.assert_array_equal(trials.greedy_probabilities(steps, ahead=True),
                                  greedy_probability(0.85, 10.0, [1, 41]))
    by_trial = SVICConfig(exploration_decay=10.0, decay_unit="trials")
    for ahead in (False, True):
        np.testing.assert_array_equal(trials.greedy_probabilities(by_trial, ahead),
                                      greedy_probability(0.85, 10.0, [3, 5]))
    np.testing.assert_array_equal(trials.greedy_probabilities(SVICConfig()), [0.85, 0.85])
