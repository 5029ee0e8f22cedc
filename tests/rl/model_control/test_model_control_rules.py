"""The explicit-model controller's rules (`rl.model_control.rules`) as pure functions: the
affine fit, the linear model, the Riccati solution and the controllers."""

import itertools

import numpy as np
import pytest

from rl.model_control import (fit_affine, linear_model, lookahead_actions, lookahead_costs,
                              lqr_actions, lqr_gain, predict, solve_dare, transition_sums)


def dare_residual(A, B, Q, R, P):
    gain = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return Q + A.T @ P @ A - A.T @ P @ B @ gain - P


def riccati_recursion(A, B, Q, R, steps):
    """The finite-horizon Riccati recursion from P = Q, `steps` times."""
    P = Q.copy()
    for _ in range(steps):
        P = Q + A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return P


def test_the_fit_recovers_a_known_affine_map_exactly():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(2, 5, 4))                  # two actions' x' = x + [x, 1] W_k
    x = rng.normal(size=(2, 40, 4))
    x_next = x + np.einsum("kni,kij->knj", np.concatenate([x, np.ones((2, 40, 1))], -1), W)
    gram, cross = transition_sums(x, x_next)
    fitted = fit_affine(gram.sum(axis=1), cross.sum(axis=1), ridge=0.0)
    np.testing.assert_allclose(fitted, W, rtol=0, atol=1e-10)
    predicted = predict(fitted, x[:, 0])            # (state, action, d)
    np.testing.assert_allclose(predicted[[0, 1], [0, 1]], x_next[:, 0], atol=1e-10)


def test_the_ridge_shrinks_toward_the_state_staying():
    gram, cross = transition_sums(np.ones((1, 3)), np.full((1, 3), 2.0))
    fitted = fit_affine(gram[0], cross[0], ridge=1e6)
    np.testing.assert_allclose(predict(fitted[None], np.ones(3))[0], np.ones(3), atol=1e-5)


def test_the_linear_model_of_two_actions_averages_and_differences():
    rng = np.random.default_rng(1)
    models = rng.normal(size=(3, 2, 5, 4))
    A, B, c = linear_model(models, [1.0, -1.0])
    linear = np.swapaxes(models[:, :, :4, :], -1, -2)
    np.testing.assert_allclose(A, np.eye(4) + linear.mean(axis=1))
    np.testing.assert_allclose(B[..., 0], (models[:, 0, 4] - models[:, 1, 4]) / 2)
    np.testing.assert_allclose(c, (models[:, 0, 4] + models[:, 1, 4]) / 2)


def test_the_linear_model_of_three_actions_recovers_an_affine_push():
    b, c = np.array([0.1, -2.0, 0.5]), np.array([0.01, 0.0, -0.02])
    models = np.zeros((3, 4, 3))
    models[:, 3] = c + np.outer([1.0, -1.0, 0.0], b)
    _, B, c_fit = linear_model(models, [1.0, -1.0, 0.0])
    np.testing.assert_allclose(B[:, 0], b, atol=1e-15)
    np.testing.assert_allclose(c_fit, c, atol=1e-15)


def test_the_double_integrator_matches_its_closed_form():
    # A = [[1, 1], [0, 1]], B = [0, 1]ᵀ, Q = diag(1, 0), R = 1: with P = [[a, b], [b, c]],
    # the DARE gives b² = 1 + c, b = c²/(c + 2), a = b(b + c)/(1 + c), so c is the
    # positive root of c⁴ − c³ − 5c² − 8c − 4.
    roots = np.roots([1.0, -1.0, -5.0, -8.0, -4.0])
    c = max(r.real for r in roots if abs(r.imag) < 1e-12)
    b = c * c / (c + 2)
    a = b * (b + c) / (1 + c)
    A, B = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
    P, converged = solve_dare(A, B, np.diag([1.0, 0.0]), np.eye(1))
    assert converged
    np.testing.assert_allclose(P, [[a, b], [b, c]], rtol=1e-12)


def test_a_decoupled_system_matches_the_scalar_closed_form():
    a, b, q, r = np.array([1.2, 0.5, 1.0]), np.array([0.3, 2.0, 1.0]), np.array([1.0, 3.0, 0.2]), 0.7
    # p = q + a²p − a²b²p²/(r + b²p): b²p² + (r − qb² − a²r) p − qr = 0
    linear = r - q * b**2 - a**2 * r
    closed = (-linear + np.sqrt(linear**2 + 4 * b**2 * q * r)) / (2 * b**2)
    P, converged = solve_dare(np.diag(a), np.diag(b), np.diag(q), r * np.eye(3))
    assert converged
    np.testing.assert_allclose(P, np.diag(closed), rtol=1e-12, atol=1e-14)


def test_the_solution_satisfies_the_dare_and_is_the_iterated_recursion():
    rng = np.random.default_rng(2)
    A = np.eye(4) + 0.05 * rng.normal(size=(3, 4, 4))       # a batch of unstable systems
    B = rng.normal(size=(3, 4, 1))
    Q, R = np.diag([4.0, 1.0, 0.5, 0.2]), np.array([[0.3]])
    P, converged = solve_dare(A, B, Q, R)
    assert converged.all()
    for i in range(3):
        assert np.abs(dare_residual(A[i], B[i], Q, R, P[i])).max() < 1e-8 * np.abs(P[i]).max()
        np.testing.assert_allclose(P[i], riccati_recursion(A[i], B[i], Q, R, 3000), rtol=1e-8)
        K = lqr_gain(A[i], B[i], P[i], R)
        assert np.abs(np.linalg.eigvals(A[i] - B[i] @ K)).max() < 1


def test_each_system_solves_alone_as_in_a_batch():
    rng = np.random.default_rng(3)
    A, B = np.eye(3) + 0.1 * rng.normal(size=(4, 3, 3)), rng.normal(size=(4, 3, 1))
    A[2] = np.diag([1.5, 1.0, 1.0])                 # not stabilisable with B = e₃
    B[2] = [[0.0], [0.0], [1.0]]
    P, converged = solve_dare(A, B, np.eye(3), np.eye(1))
    assert converged.tolist() == [True, True, False, True]
    for i in (0, 1, 3):
        alone, _ = solve_dare(A[i:i + 1], B[i:i + 1], np.eye(3), np.eye(1))
        assert np.array_equal(alone[0], P[i])


def test_lqr_actions_take_the_sign_or_the_nearest_push():
    gain = np.array([[[1.0, 0.0]], [[1.0, 0.0]], [[1.0, 0.0]]])
    x = np.array([[-0.8, 0.0], [0.2, 0.0], [0.9, 0.0]])      # forces 0.8, −0.2, −0.9
    assert lqr_actions(gain, x, [1.0, -1.0]).tolist() == [0, 1, 1]
    assert lqr_actions(gain, x, [1.0, -1.0, 0.0]).tolist() == [0, 2, 1]


def test_the_lookahead_costs_every_sequence_as_a_brute_force_does():
    rng = np.random.default_rng(4)
    models = 0.1 * rng.normal(size=(2, 3, 3, 2))
    x, P = rng.normal(size=(2, 2)), np.array([np.eye(2), 2 * np.eye(2)])
    weights, R, directions = np.array([1.0, 0.5]), 0.3, np.array([1.0, -1.0, 0.0])

    def failed(states):
        return np.abs(states[..., 0]) > 1.0

    costs = lookahead_costs(models, x, P, weights, R, directions, 3, failed, 100.0)
    assert costs.shape == (2, 27)
    for b in range(2):
        for s, sequence in enumerate(itertools.product(range(3), repeat=3)):
            state, cost = x[b], 0.0
            for t, k in enumerate(sequence):
                state = predict(models[b], state)[k]
                cost += R * directions[k] ** 2 + 100.0 * failed(state)
                cost += state @ (P[b] if t == 2 else np.diag(weights)) @ state
            assert costs[b, s] == pytest.approx(cost, rel=1e-12)
    best = np.array([min(range(27), key=lambda s: costs[b, s]) // 9 for b in range(2)])
    assert np.array_equal(lookahead_actions(costs, 3), best)
    costs[0, :9] = np.nan                               # a diverging model: never chosen
    assert lookahead_actions(costs, 3)[0] != 0
