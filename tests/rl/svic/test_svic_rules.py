"""SVIC's rules as pure functions (`rl.svic.rules`): the brackets of Figure 1-3 and the
on-policy targets, the ξ-greedy choice and its distribution, the traces, the mirror and
θ's regions."""

import numpy as np
import pytest

import tasks
from rl.svic import (expected_sarsa_td_error, fold, greedy_probability, policy_probabilities,
                     sarsa_td_error, select_actions, svic_td_error, td_target, trace_step,
                     trace_update, unfold_actions, warp_angle)


def test_td_error_bootstraps_except_after_failure():
    q_t = np.array([[0.0, -0.5, -0.25], [0.0, -0.5, -0.25]])
    error = svic_td_error(np.array([-0.1, -0.1]), np.array([-1.0, 0.0]),
                          np.array([0.0, 0.9]), q_t - 0.2)
    np.testing.assert_allclose(error, [-1.0 + 0.1, 0.9 * -0.2 + 0.1])


def test_action_choice():
    q = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [0.0, 1.0, 0.5]])
    actions, greedy = select_actions(q, 0.85, np.array([[0.1, 0.9], [0.5, 0.6], [0.9, 0.1]]))
    np.testing.assert_array_equal(actions, [1, 1, 0])   # greedy, tie broken, explored
    np.testing.assert_array_equal(greedy, [True, True, False])
    np.testing.assert_allclose(greedy_probability(0.85, None, [0, 10]), [0.85, 0.85])
    np.testing.assert_allclose(greedy_probability(0.85, 10.0, [0, 10, 1e9]),
                               [0.85, 1 - 0.075, 1.0], atol=1e-8)


def test_the_mirror_is_a_symmetry_of_the_cart_pole_in_mujoco():
    # the premise of `mirror`: from −(θ, θ̇, ẋ, x) the other push gives the mirrored states
    kwargs = {"random": 0, "track_limit": 2.4}
    right, left = tasks.load("cartpole", "balance", kwargs), tasks.load("cartpole", "balance", kwargs)
    for env, sign in ((right, 1.0), (left, -1.0)):
        env.reset()
        with env.physics.reset_context():
            env.physics.data.qpos[:] = sign * np.array([0.7, 0.05])     # x, θ
            env.physics.data.qvel[:] = sign * np.array([-0.4, 0.3])     # ẋ, θ̇
    for k in (0, 0, 1, 2, 1, 0, 2, 2):
        a, b = right.step(k), left.step(int(unfold_actions(k, True)))
        np.testing.assert_allclose(b.observation["state"], -a.observation["state"], atol=1e-12)
        np.testing.assert_allclose(b.observation["cart_position"], -a.observation["cart_position"],
                                   atol=1e-12)
        assert a.reward == b.reward


def test_fold_maps_the_half_with_theta_below_zero_onto_the_other():
    x = np.array([[0.1, 1.0, -2.0, 0.5], [-0.1, 1.0, -2.0, 0.5], [0.0, -1.0, 1.0, 1.0]])
    folded, flipped = fold(x, True)
    assert flipped.tolist() == [False, True, False]
    np.testing.assert_array_equal(folded, [x[0], -x[1], x[2]])
    np.testing.assert_array_equal(fold(folded[1:2] * -1, True)[0], folded[1:2])
    unchanged, none = fold(x, False)
    np.testing.assert_array_equal(unchanged, x)
    assert not none.any()
    np.testing.assert_array_equal(unfold_actions([0, 1, 2], True), [1, 0, 2])  # +F, −F, none
    np.testing.assert_array_equal(unfold_actions([0, 1, 2], [False, True, False]), [0, 0, 2])


def test_warp_angle_maps_the_edges_onto_even_boundaries():
    x = np.array([[-1.0, 5.0], [-0.2, 5.0], [0.0, 5.0], [0.1, 5.0], [0.6, 5.0], [3.0, 5.0]])
    warped = warp_angle(x, (-0.2, 0.1), -1.0, 2.0)       # regions [-1, 0), [0, 1), [1, 2]
    np.testing.assert_allclose(warped[:, 0], [-1.0, 0.0, 2 / 3, 1.0, 1 + 0.5 / 1.9, 2.0])
    np.testing.assert_array_equal(warped[:, 1], x[:, 1])
    assert warp_angle(x, (), -1.0, 2.0) is x
    assert x[1, 0] == -0.2                               # the input is left as it was


def test_sarsa_bootstraps_from_the_action_taken():
    q_t = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [4.0, 4.0, 0.0]])
    error = sarsa_td_error(np.array([0.2, 0.1, 0.0]), np.array([0.5, -1.0, 0.0]),
                           np.array([0.9, 0.0, 0.5]), q_t, np.array([0, 2, 2]))
    np.testing.assert_allclose(error, [0.5 + 0.9 * 1.0 - 0.2,    # not the max, 3
                                       -1.0 - 0.1,               # a failure bootstraps nothing
                                       0.5 * 0.0])


def test_policy_probabilities_by_hand_with_ties():
    q = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(policy_probabilities(q, 0.85), [
        [0.05, 0.85 + 0.05, 0.05],
        [0.85 / 2 + 0.05, 0.85 / 2 + 0.05, 0.05],       # two greedy actions share ξ
        [1 / 3, 1 / 3, 1 / 3]])
    np.testing.assert_allclose(policy_probabilities(q, np.array([1.0, 0.5, 0.0])), [
        [0.0, 1.0, 0.0], [0.25 + 1 / 6, 0.25 + 1 / 6, 1 / 6], [1 / 3, 1 / 3, 1 / 3]])
    np.testing.assert_allclose(policy_probabilities(np.array([[3.0, 1.0]]), 0.5), [[0.75, 0.25]])


def test_expected_sarsa_by_hand_and_at_the_ends_of_xi():
    q_t = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [0.0, 1.0, 0.5]])
    error = expected_sarsa_td_error(np.array([0.5, 0.0, 0.3]), np.array([0.0, 1.0, -1.0]),
                                    np.array([0.9, 0.5, 0.0]), q_t, 0.85)
    np.testing.assert_allclose(error, [
        0.9 * (0.9 * 1.0 + 0.05 * 0.5) - 0.5,
        1.0 + 0.5 * (2 * 0.475 * 2.0),
        -1.0 - 0.3])
    rng = np.random.default_rng(2000)
    q_t = rng.integers(0, 3, (50, 3)).astype(float)     # many ties
    args = (rng.normal(size=50), rng.normal(size=50), rng.uniform(size=50))
    np.testing.assert_allclose(expected_sarsa_td_error(args[0], args[1], args[2], q_t, 1.0),
                               svic_td_error(args[0], args[1], args[2], q_t))
    np.testing.assert_allclose(expected_sarsa_td_error(args[0], args[1], args[2], q_t, 0.0),
                               args[1] + args[2] * q_t.mean(axis=1) - args[0])


def test_td_target_names_the_rule_and_sarsa_falls_back_where_no_action_follows():
    q_t = np.array([[0.0, 1.0, 0.5], [0.0, 1.0, 0.5]])
    r_t, discount_t = np.array([1.0, 1.0]), np.array([0.5, 0.5])
    np.testing.assert_allclose(td_target("max", r_t, discount_t, q_t, 0.85), [1.5, 1.5])
    np.testing.assert_allclose(td_target("expected_sarsa", r_t, discount_t, q_t, 0.85),
                               1.0 + 0.5 * 0.925)
    np.testing.assert_allclose(td_target("sarsa", r_t, discount_t, q_t, 0.85, np.array([2, -1])),
                               [1.0 + 0.5 * 0.5, 1.0 + 0.5 * 0.925])
    with pytest.raises(ValueError, match="a_t"):
        td_target("sarsa", r_t, discount_t, q_t, 0.85)


@pytest.mark.parametrize("num_actions", [2, 3])
@pytest.mark.parametrize("xi", [0.0, 0.3, 0.85, 1.0])
def test_policy_probabilities_are_the_distribution_select_actions_draws_from(num_actions, xi):
    """Enumerates a grid of draws on which `select_actions` picks each action with
    exactly its probability: N midpoints for draws[:, 0] (ξ·N of them ≤ ξ) times M
    for draws[:, 1] (M a multiple of every tie count and of K)."""
    n, m = 20, 12
    first, second = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(m) + 0.5) / m)
    draws = np.stack([first.ravel(), second.ravel()], axis=1)
    # every pattern of ties: each q_i in {0, 1}
    patterns = np.array(np.meshgrid(*[[0.0, 1.0]] * num_actions)).reshape(num_actions, -1).T
    for q in patterns:
        actions, greedy = select_actions(np.tile(q, (len(draws), 1)), xi, draws)
        counts = np.bincount(actions, minlength=num_actions)
        np.testing.assert_allclose(counts / len(draws), policy_probabilities(q, xi),
                                   rtol=0, atol=1e-12, err_msg=str(q))
        np.testing.assert_array_equal(greedy, q[actions] == q.max())


def test_trace_step_by_hand_accumulating_and_replacing():
    # one run, K = 2 actions, M = 4 elements, P = 2 partitions; at x both partitions of
    # action 1 address element 2 (a hash collision), action 0's address elements 0, 3
    addresses = np.array([[[0, 3], [2, 2]]])
    start = np.array([[[0.5, 0.0, 0.0, 1.0], [0.0, 0.0, 0.8, 0.4]]])
    accumulating = start.copy()
    trace_step(accumulating, np.array([0.5]), addresses, np.array([1]))
    np.testing.assert_array_equal(accumulating, [[[0.25, 0.0, 0.0, 0.5],
                                                  [0.0, 0.0, 2.4, 0.2]]])
    replacing = start.copy()
    trace_step(replacing, np.array([0.5]), addresses, np.array([1]), replacing=True)
    # the other action's elements at x are cleared, the action taken's set to 1
    np.testing.assert_array_equal(replacing, [[[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.2]]])
    cut = start.copy()
    trace_step(cut, np.array([0.0]), addresses, np.array([0]), replacing=True)
    np.testing.assert_array_equal(cut, [[[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]]])


def test_trace_update_moves_every_traced_element_by_beta_delta_e():
    weights = np.arange(8.0).reshape(1, 2, 4)
    traces = np.zeros((1, 2, 4))
    traces[0, 1, 3] = 0.5
    addresses = np.array([[[0, 1], [2, 3]]])        # φ_0(x), φ_1(x), P = 2
    k, target, beta = np.array([0]), np.array([10.0]), 0.1
    new_weights, new_traces = trace_update(weights, traces, np.array([0.9]), addresses, k,
                                           target, beta)
    error = 10.0 - (0.0 + 1.0) / 2                  # target − CMAC_0(x)
    expected_traces = np.zeros((1, 2, 4))
    expected_traces[0, 0, [0, 1]] = 1.0
    expected_traces[0, 1, 3] = 0.45
    np.testing.assert_allclose(new_traces, expected_traces)
    np.testing.assert_allclose(new_weights, weights + beta * error * expected_traces)
    assert traces[0, 1, 3] == 0.5 and weights[0, 0, 0] == 0.0      # the inputs stay
    _, replaced = trace_update(weights, traces, np.array([0.9]), addresses, k, target, beta,
                               replacing=True)
    np.testing.assert_array_equal(replaced[0, 1, 3], 0.0)          # φ_1(x) cleared
