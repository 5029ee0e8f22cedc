"""ASE/ACE: the 162-box decoder, the update rule by hand, seeds in batches, learning."""

import itertools
import math

import numpy as np
import pytest

from rl import ase_ace
from rl.ase_ace import ASEACE, ASEACEConfig, Weights, ase_ace_update, box_index

DEG = math.pi / 180
RULE = dict(alpha=1000.0, beta=0.5, action_trace_decay=0.9, critic_trace_decay=0.8)


def _get_box(x, x_dot, theta, theta_dot):
    """pole.c's get_box, transcribed (without its failure test)."""
    box = 0 if x < -0.8 else 1 if x < 0.8 else 2
    box += 0 if x_dot < -0.5 else 3 if x_dot < 0.5 else 6
    if theta < -6 * DEG:
        pass
    elif theta < -DEG:
        box += 9
    elif theta < 0:
        box += 18
    elif theta < DEG:
        box += 27
    elif theta < 6 * DEG:
        box += 36
    else:
        box += 45
    box += 0 if theta_dot < -50 * DEG else 54 if theta_dot < 50 * DEG else 108
    return box


def test_every_box_is_reached_once():
    xs, x_dots = (-1.5, 0.0, 1.5), (-1.0, 0.0, 1.0)
    thetas = tuple(d * DEG for d in (-9, -3, -0.5, 0.5, 3, 9))
    theta_dots = (-1.5, 0.0, 1.5)
    states = np.array(list(itertools.product(xs, x_dots, thetas, theta_dots)))
    boxes = box_index(*states.T)
    assert sorted(boxes) == list(range(ase_ace.NUM_BOXES))
    assert list(boxes) == [_get_box(*s) for s in states]


@pytest.mark.parametrize("axis, thresholds", [
    (0, ase_ace.X_THRESHOLDS), (1, ase_ace.X_DOT_THRESHOLDS),
    (2, ase_ace.THETA_THRESHOLDS), (3, ase_ace.THETA_DOT_THRESHOLDS)])
def test_a_threshold_belongs_to_the_box_above_it(axis, thresholds):
    stride = (1, 3, 9, 54)[axis]
    for t in thresholds:
        state = np.zeros((3, 4))
        state[:, axis] = (np.nextafter(t, -np.inf), t, np.nextafter(t, np.inf))
        below, at, above = box_index(*state.T)
        assert at == above == below + stride
        assert at == _get_box(*state[1])


def test_decoder_agrees_with_pole_c_on_random_states():
    rng = np.random.default_rng(0)
    states = rng.uniform([-2.4, -2, -12 * DEG, -2], [2.4, 2, 12 * DEG, 2], (2000, 4))
    assert list(box_index(*states.T)) == [_get_box(*s) for s in states]
    observation = {"state": states[:, [2, 3, 1]], "cart_position": states[:, 0]}
    np.testing.assert_array_equal(ase_ace.observation_boxes(observation), box_index(*states.T))


def test_push_probability_is_pole_c_logistic():
    np.testing.assert_allclose(ase_ace.push_probability([0.0, 2.0, -2.0]),
                               [0.5, 1 / (1 + math.exp(-2)), 1 / (1 + math.exp(2))])
    assert ase_ace.push_probability(1e9) == ase_ace.push_probability(50.0)
    assert ase_ace.push_probability(-1e9) == ase_ace.push_probability(-50.0) > 0.0


def test_update_rule_by_hand():
    """Three steps of one run, computed by hand from pole.c's loop: a quiet step
    (r̂ = 0, traces mark and decay), a failure (r̂ = −1, traces reset), and a step
    whose r̂ = γ v_b' − v_b comes from the critic's new values."""
    zeros = np.zeros((1, ase_ace.NUM_BOXES))
    weights = Weights(zeros, zeros, zeros, zeros)
    weights, rhat = ase_ace_update(weights, np.array([10]), np.array([1]), np.array([0.0]),
                                   np.array([0.95]), np.array([20]), np.array([False]), **RULE)
    assert rhat[0] == 0 and not weights.action.any() and not weights.critic.any()
    assert weights.action_traces[0, 10] == pytest.approx(0.9 * 0.1 * 0.5)
    assert weights.critic_traces[0, 10] == pytest.approx(0.8 * 0.2)

    weights, rhat = ase_ace_update(weights, np.array([20]), np.array([0]), np.array([-1.0]),
                                   np.array([0.0]), np.array([0]), np.array([True]), **RULE)
    assert rhat[0] == -1.0
    assert weights.action[0, 10] == pytest.approx(-45.0)     # 1000 · (−1) · 0.045
    assert weights.action[0, 20] == pytest.approx(50.0)      # 1000 · (−1) · (−0.05)
    assert weights.critic[0, 10] == pytest.approx(-0.08)     # 0.5 · (−1) · 0.16
    assert weights.critic[0, 20] == pytest.approx(-0.1)      # 0.5 · (−1) · 0.2
    assert not weights.action_traces.any() and not weights.critic_traces.any()

    weights, rhat = ase_ace_update(weights, np.array([10]), np.array([1]), np.array([0.0]),
                                   np.array([0.95]), np.array([20]), np.array([False]), **RULE)
    assert rhat[0] == pytest.approx(0.95 * -0.1 + 0.08)      # −0.015
    assert weights.action[0, 10] == pytest.approx(-45.0 + 1000 * -0.015 * 0.05)
    assert weights.critic[0, 10] == pytest.approx(-0.08 + 0.5 * -0.015 * 0.2)
    assert weights.action[0, 20] == pytest.approx(50.0)
    assert weights.critic[0, 20] == pytest.approx(-0.1)


def test_update_rule_runs_are_independent_and_inputs_untouched():
    rng = np.random.default_rng(1)
    weights = Weights(*(rng.normal(size=(3, ase_ace.NUM_BOXES)) for _ in range(4)))
    before = [array.copy() for array in weights]
    args = (np.array([5, 70, 161]), np.array([1, 0, 1]), np.array([0.0, -1.0, 0.0]),
            np.array([0.95, 0.0, 0.95]), np.array([6, 0, 100]), np.array([False, True, False]))
    together, rhat = ase_ace_update(weights, *args, **RULE)
    for array, old in zip(weights, before):
        np.testing.assert_array_equal(array, old)
    for i in range(3):
        alone, rhat_i = ase_ace_update(Weights(*(a[i:i + 1] for a in weights)),
                                       *(a[i:i + 1] for a in args), **RULE)
        assert rhat_i[0] == rhat[i]
        for a, b in zip(alone, together):
            np.testing.assert_array_equal(a[0], b[i])


def test_a_seed_learns_the_same_alone_or_in_any_batch():
    config = ASEACEConfig(max_trials=6)
    alone = ASEACE(config, seeds=[7]).run()
    batch = ASEACE(config, seeds=[3, 7, 11]).run()
    assert alone == [r for r in batch if r.seed == 7]
    assert [r.trial for r in alone] == list(range(1, 7)) and all(r.failed for r in alone)
    assert alone != [r._replace(seed=7) for r in batch if r.seed == 3]
    assert ASEACE(config, seeds=[7]).run() == alone


def test_learns_to_balance_within_a_small_budget():
    """Barto's task with a shorter criterion (1000 steps, 20 s): most seeds reach
    it within 40 trials, from first trials of a few dozen steps."""
    learner = ASEACE(ASEACEConfig(max_trials=40, balance_steps=1000), seeds=range(8))
    records = learner.run()
    summary = learner.summary()
    balanced = [row for row in summary if row["balanced_trial"] is not None]
    assert len(balanced) >= 6
    assert np.mean([r.steps for r in records if r.trial == 1]) < 100
    for row in balanced:
        last = [r for r in records if r.seed == row["seed"]][-1]
        assert last.balanced and not last.failed and last.steps == 1000
        assert row["failures"] == row["balanced_trial"] - 1


@pytest.mark.parametrize("kwargs, error, match", [
    ({"action_learning_rate": -1}, ValueError, "action_learning_rate"),
    ({"discount": 1.5}, ValueError, "discount"),
    ({"critic_trace_decay": "0.8"}, TypeError, "critic_trace_decay"),
    ({"critic_learning_rate": math.inf}, ValueError, "critic_learning_rate"),
    ({"max_trials": 0}, ValueError, "max_trials"),
    ({"balance_steps": 1.5}, TypeError, "balance_steps"),
    ({"integrator": "rk45"}, ValueError, "integrator"),
])
def test_config_validates(kwargs, error, match):
    with pytest.raises(error, match=match):
        ASEACEConfig(**kwargs)


def test_learner_validates():
    with pytest.raises(TypeError, match="config"):
        ASEACE({"max_trials": 3})
    for seeds in ([], [1, 1], [-1], "ab"):
        with pytest.raises(ValueError, match="seeds"):
            ASEACE(ASEACEConfig(), seeds=seeds)
