"""The CMAC's fused Q-learning step (SVIC's predict-update-predict) and its clip count."""

import numpy as np
import pytest

from rl.cmac import CMAC, CMACConfig

CONFIG = CMACConfig(lower=(-0.2, -2.0, -3.0), upper=(0.2, 2.0, 3.0), resolution=(4, 4, 4),
                    num_partitions=4, num_storage=64, hash_per_run=True)


def _batch(seed, runs=6):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.3, 1.3, (runs, 3)) * np.array([0.2, 2.0, 3.0])
    x_next = x + rng.normal(0, 0.3, (runs, 3)) * np.array([0.2, 2.0, 3.0])
    return (x, rng.integers(0, 3, runs), np.where(rng.random(runs) < 0.3, -1.0, 0.0),
            np.where(rng.random(runs) < 0.3, 0.0, 0.9), x_next)


def _trained(runs=6):
    q = CMAC(CONFIG, num_runs=runs, num_outputs=3)
    q.weights = np.random.default_rng(1).normal(0, 0.5, q.weights.shape)
    return q


def test_fused_step_equals_predict_update_predict_bit_for_bit():
    fused, plain = _trained(), _trained()
    for seed in range(20):
        x, k, r, discount, x_next = _batch(seed)
        error, q_next, clipped = fused.td_update(x, k, r, discount, x_next, 0.1)
        target = r + discount * plain.predict(x_next).max(axis=1)
        expected = plain.update(x, target, 0.1, output=k)
        np.testing.assert_array_equal(error, expected)
        np.testing.assert_array_equal(q_next, plain.predict(x_next))
        np.testing.assert_array_equal(fused.weights, plain.weights)
        np.testing.assert_array_equal(
            clipped, (np.abs(x_next) > np.array([0.2, 2.0, 3.0])).any(axis=1))


def test_inactive_runs_are_left_alone():
    q = _trained()
    before = q.weights.copy()
    x, k, r, discount, x_next = _batch(0)
    active = np.array([True, False, True, False, False, True])
    error, q_next, _ = q.td_update(x, k, r, discount, x_next, 0.5, active=active)
    np.testing.assert_array_equal(q.weights[~active], before[~active])
    assert (q.weights[active] != before[active]).any()
    assert (error[~active] == 0).all() and (q_next[~active] == 0).all()


def test_traces_without_decay_are_the_one_step_rule():
    with_traces, plain = _trained(), _trained()
    traces = np.zeros(with_traces.weights.shape)
    for seed in range(10):
        x, k, r, discount, x_next = _batch(seed)
        one, _, _ = with_traces.td_update(x, k, r, discount, x_next, 0.1, traces=traces,
                                          trace_decay=np.zeros(6))
        two, _, _ = plain.td_update(x, k, r, discount, x_next, 0.1)
        np.testing.assert_allclose(one, two, rtol=0, atol=1e-12)
    np.testing.assert_allclose(with_traces.weights, plain.weights, rtol=0, atol=1e-12)


def test_traces_carry_credit_back_along_a_path():
    q = CMAC(CONFIG, num_runs=1, num_outputs=3)
    traces = np.zeros(q.weights.shape)
    path = [np.array([[0.01 * i, 0.0, 0.0]]) for i in range(-15, 15, 3)]
    for i, (x, x_next) in enumerate(zip(path, path[1:])):
        last = i == len(path) - 2
        q.td_update(x, [0], [-1.0 if last else 0.0], [0.0 if last else 1.0], x_next, 0.5,
                    traces=traces, trace_decay=[0.9 if i else 0.0])
    # the failure at the end moved the value of the path's start
    assert q.predict(path[0])[0, 0] < 0


def test_count_clipped():
    q = CMAC(CONFIG, num_runs=2, num_outputs=3)
    x = np.array([[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, -3.5]],
                  [[0.2, 2.0, 3.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    np.testing.assert_array_equal(q.count_clipped(x), [2, 0])


@pytest.mark.parametrize("change, match", [
    ({"x": np.zeros((6, 2))}, "shape"),
    ({"output": np.full(6, 3)}, "output"),
    ({"reward": np.full(6, np.nan)}, "reward"),
    ({"discount": np.full(6, 1.5)}, "discount"),
    ({"learning_rate": -0.1}, "learning_rate"),
    ({"active": np.ones(6)}, "active"),
    ({"traces": np.zeros((6, 3, 32))}, "traces"),
    ({"trace_decay": np.zeros(6)}, "trace_decay needs traces"),
])
def test_td_update_validates_and_changes_nothing(change, match):
    q = _trained()
    before = q.weights.copy()
    x, k, r, discount, x_next = _batch(3)
    arguments = {**dict(x=x, output=k, reward=r, discount=discount, x_next=x_next,
                        learning_rate=0.1), **change}
    if "traces" in change:
        arguments["trace_decay"] = np.zeros(6)
    with pytest.raises((ValueError, TypeError), match=match):
        q.td_update(**arguments)
    np.testing.assert_array_equal(q.weights, before)
    with pytest.raises(ValueError, match="outputs"):
        CMAC(CONFIG, num_runs=6).td_update(x, k, r, discount, x_next, 0.1)
