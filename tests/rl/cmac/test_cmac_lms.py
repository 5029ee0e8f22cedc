"""The LMS rule: the chapter's constant example, dense and sparse linear forms."""

import numpy as np
import pytest

from rl.cmac.lms import linear_lms, lms, sparse_lms


def test_lms_with_one_over_t_converges_to_the_constant():
    constant, sigma, steps, runs = 3.7, 2.0, 20_000, 8
    rng = np.random.default_rng(0)
    samples = constant + sigma * rng.standard_normal((steps, runs))
    estimate = np.full(runs, -50.0)  # h_1: anything
    for t in range(1, steps + 1):
        estimate, _ = lms(estimate, samples[t - 1], 1.0 / t)
    # β_t = 1/t makes h_{t+1} the running mean of the first t samples.
    np.testing.assert_allclose(estimate, samples.mean(axis=0), rtol=1e-9)
    assert np.all(np.abs(estimate - constant) < 4 * sigma / np.sqrt(steps))


def test_lms_with_a_constant_rate_keeps_fluctuating():
    rng = np.random.default_rng(1)
    estimate = np.zeros(2000)
    for _ in range(2000):
        estimate, error = lms(estimate, 1.0 + rng.standard_normal(2000), 0.1)
    np.testing.assert_allclose(estimate.mean(), 1.0, atol=0.02)
    # Stationary spread of h under β = 0.1: σ² β / (2 − β).
    np.testing.assert_allclose(estimate.var(), 0.1 / 1.9, rtol=0.1)


def test_linear_lms_recovers_linear_weights():
    rng = np.random.default_rng(2)
    true = np.array([[1.0, -2.0, 0.5], [0.0, 3.0, 1.0]])  # two runs
    weights = np.zeros_like(true)
    for _ in range(3000):
        features = rng.standard_normal((2, 3))
        target = (true * features).sum(axis=1) + 0.01 * rng.standard_normal(2)
        error = target - (weights * features).sum(axis=1)
        weights = linear_lms(weights, features, error, 0.05)
    np.testing.assert_allclose(weights, true, atol=0.02)


def test_linear_lms_is_pure():
    weights = np.ones((1, 2))
    new = linear_lms(weights, np.array([[1.0, 0.0]]), np.array([2.0]), 0.5)
    np.testing.assert_array_equal(weights, [[1.0, 1.0]])
    np.testing.assert_array_equal(new, [[2.0, 1.0]])


def test_sparse_lms_accumulates_repeated_indices_like_sequential_steps():
    rng = np.random.default_rng(3)
    weights = rng.standard_normal((3, 5))
    indices = np.array([[0, 0, 4], [2, 2, 2], [1, 3, 1], [4, 4, 0]])
    rows = np.array([0, 1, 2, 0])  # samples 0 and 3 both update row 0
    error = rng.standard_normal(4)
    beta = np.array([0.1, 0.2, 0.3, 0.4])
    expected = weights.copy()
    for n in range(4):
        for m in indices[n]:
            expected[rows[n], m] += beta[n] * error[n]
    result = sparse_lms(weights, indices, error, beta, rows=rows)
    np.testing.assert_array_equal(result, expected)
    assert not np.array_equal(weights, expected)  # the input is left alone
    same = sparse_lms(weights, indices, error, beta, rows=rows, out=weights)
    assert same is weights
    np.testing.assert_array_equal(weights, expected)


def test_sparse_lms_equals_dense_lms_on_count_features():
    rng = np.random.default_rng(4)
    weights = rng.standard_normal((4, 6))
    indices = rng.integers(0, 6, size=(4, 5))
    counts = np.stack([np.bincount(row, minlength=6) for row in indices])
    error, beta = rng.standard_normal(4), 0.3
    np.testing.assert_allclose(sparse_lms(weights, indices, error, beta),
                               linear_lms(weights, counts, error, beta), atol=1e-15)


@pytest.mark.parametrize("change", [
    {"indices": np.array([[0, 5]])},
    {"indices": np.array([[0, -1]])},
    {"indices": np.array([[0.0, 1.0]])},
    {"indices": np.array([0, 1])},
    {"rows": np.array([2])},
    {"rows": np.array([0, 1])},
    {"out": np.zeros((2, 4))},
    {"out": np.zeros((2, 5))[:, ::-1]},
    {"out": np.zeros((2, 5), dtype=np.float32)},
])
def test_sparse_lms_rejects_bad_arguments(change):
    weights = np.zeros((2, 5))
    arguments = {"weights": weights, "indices": np.array([[0, 1]]), "error": np.array([1.0]),
                 "learning_rate": 0.1, "rows": np.array([1]), **change}
    with pytest.raises(ValueError):
        sparse_lms(**arguments)
    np.testing.assert_array_equal(weights, 0.0)


@pytest.mark.parametrize("estimate, target, rate", [
    ([1e308], [-1e308], 1.0), ([0.0], [1.7e308], 2.0), ([-1.7e308], [1.7e308], 0.5),
    ([np.inf], [0.0], 0.1),
])
def test_lms_refuses_a_step_that_overflows(estimate, target, rate):
    with pytest.raises(ValueError, match="overflows"):
        lms(np.array(estimate), np.array(target), rate)


@pytest.mark.parametrize("error, rate", [(1.7e308, 2.0), (-1e308, 1.5), (1e300, 1e10)])
def test_linear_and_sparse_lms_refuse_steps_that_overflow_leaving_weights(error, rate):
    weights = np.full((2, 4), 1e308 * np.sign(error))
    with pytest.raises(ValueError, match="overflows"):
        linear_lms(weights, np.ones((2, 4)), np.full(2, error), rate)
    before = weights.copy()
    with pytest.raises(ValueError, match="nothing was changed"):
        sparse_lms(weights, np.array([[0, 0], [1, 3]]), np.full(2, error), rate, out=weights)
    np.testing.assert_array_equal(weights, before)


@pytest.mark.parametrize("name, call", [
    ("estimate", lambda: lms(np.ones(2) + 1j, np.ones(2), 0.1)),
    ("target", lambda: lms(np.ones(2), np.array(["1", "2"]), 0.1)),
    ("learning_rate", lambda: lms(np.ones(2), np.ones(2), 0.1j)),
    ("features", lambda: linear_lms(np.ones(3), np.ones(3, dtype=object), 1.0, 0.1)),
    ("weights", lambda: sparse_lms(np.ones((1, 3)) + 0j, np.zeros((1, 1), int), [1.0], 0.1)),
    ("error", lambda: sparse_lms(np.ones((1, 3)), np.zeros((1, 1), int), [1j], 0.1)),
])
def test_lms_refuses_arrays_that_are_not_real(name, call):
    with pytest.raises(TypeError, match=name):
        call()
