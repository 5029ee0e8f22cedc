"""Exact planners against hand-worked cases and against each other."""

import itertools

import numpy as np
import pytest

from rl.tabular import planning
from tasks import mdp
from tasks import howard

P, R, A = howard.TAXICAB_TRANSITIONS, howard.TAXICAB_REWARDS, howard.TAXICAB_AVAILABLE


def test_quick_rewards_by_hand():
    # Q(i, u) = Σ_j ρ_ij(u) R(i, u, j), worked from Table 1-1 (Howard's q values).
    q = mdp.expected_rewards(P, R)
    expected = {(0, 0): 8, (0, 1): 2.75, (0, 2): 4.25, (1, 0): 16, (1, 1): 15,
                (2, 0): 7, (2, 1): 4, (2, 2): 4.5}
    for (x, u), value in expected.items():
        assert q[x, u] == pytest.approx(value)


def test_one_and_two_step_lookahead_by_hand():
    values, policies = planning.lookahead(P, R, 2, discount=1.0, available=A)
    np.testing.assert_allclose(values[0], [8, 16, 7])
    np.testing.assert_array_equal(policies[0], [0, 0, 0])
    # V_2(1) = max_u Q(1, u) + Σ_j ρ_1j(u) V_1(j): a gives 8 + (8/2 + 16/4 + 7/4) = 17.75.
    np.testing.assert_allclose(values[1], [17.75, 29.9375, 17.875])
    np.testing.assert_array_equal(policies[1], [0, 1, 1])


def test_lookahead_honours_the_mask():
    # If c were allowed in state 2 with a huge reward, it would be picked; masked, never.
    rewards = R.copy()
    rewards[1, 2] = 1000
    _, policies = planning.lookahead(P, rewards, 5, 0.9, available=A)
    assert not np.any(policies[:, 1] == 2)


def _brute_force_optimum(discount):
    """Best deterministic policy by value determination of all 18 policies."""
    best = None
    for policy in itertools.product([0, 1, 2], [0, 1], [0, 1, 2]):
        values = planning.value_determination(P, R, np.array(policy), discount, A)
        if best is None or np.all(values >= best[1] - 1e-9):
            best = (np.array(policy), values)
    return best


@pytest.mark.parametrize("discount", [0.0, 0.4, 0.8, 0.95])
def test_planners_agree_with_brute_force(discount):
    policy, values = _brute_force_optimum(discount)
    for plan in (planning.value_iteration(P, R, discount, A),
                 planning.policy_iteration(P, R, discount, A),
                 planning.asynchronous_value_iteration(P, R, discount, A, random=0),
                 planning.asynchronous_value_iteration(P, R, discount, A, order=[2, 0, 2, 1])):
        np.testing.assert_array_equal(plan.policy, policy)
        np.testing.assert_allclose(plan.values, values, atol=1e-8)
        assert np.all(plan.action_values[~A] == -np.inf)


def test_value_iteration_reaches_its_tolerance():
    exact = planning.policy_iteration(P, R, 0.95, A).values
    for tolerance in (1e-2, 1e-6):
        plan = planning.value_iteration(P, R, 0.95, A, tolerance=tolerance)
        assert np.max(np.abs(plan.values - exact)) <= tolerance


def test_value_determination_is_the_discounted_sum():
    policy = np.array([1, 0, 2])
    states = np.arange(3)
    p_policy = P[states, policy]
    q_policy = mdp.expected_rewards(P, R)[states, policy]
    series = sum(np.linalg.matrix_power(0.7 * p_policy, k) @ q_policy for k in range(200))
    np.testing.assert_allclose(planning.value_determination(P, R, policy, 0.7, A), series)


def test_value_determination_rejects_unavailable_actions():
    with pytest.raises(ValueError, match=r"policy\[1\] = 2 is not available in state 1"):
        planning.value_determination(P, R, [0, 2, 0], 0.4, A)
    with pytest.raises(ValueError, match="shape"):
        planning.value_determination(P, R, [0, 1], 0.4, A)


def test_two_state_threshold_is_0_9():
    # Looping costs -0.1/(1 - γ); leaving costs -1: leave iff γ > 0.9.
    p, r = howard.TWO_STATE_TRANSITIONS, howard.TWO_STATE_REWARDS
    assert planning.policy_iteration(p, r, 0.89).policy[0] == 1
    assert planning.policy_iteration(p, r, 0.91).policy[0] == 0
    np.testing.assert_allclose(planning.policy_iteration(p, r, 0.5).values, [-0.2, 0.0])


def test_taxicab_optimum_at_the_chapter_discount():
    plan = planning.policy_iteration(P, R, 0.4, A)
    np.testing.assert_array_equal(plan.policy, [0, 1, 0])  # a, b, a
    np.testing.assert_allclose(plan.values, [14.722222222, 24.166666667, 13.611111111])


@pytest.mark.parametrize("discount", [-0.1, 1.0, np.nan, 2])
def test_discount_is_checked(discount):
    with pytest.raises(ValueError, match="discount"):
        planning.value_iteration(P, R, discount, A)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="horizon"):
        planning.lookahead(P, R, 0, available=A)
    with pytest.raises(ValueError, match="order"):
        planning.asynchronous_value_iteration(P, R, 0.4, A, order=[0, 0, 1])
    with pytest.raises(ValueError, match="tolerance"):
        planning.value_iteration(P, R, 0.4, A, tolerance=0)
    with pytest.raises(RuntimeError, match="did not reach"):
        planning.value_iteration(P, R, 0.99, A, tolerance=1e-12, max_iterations=3)


def test_action_values_honour_the_mask():
    values = planning.policy_iteration(P, R, 0.4, A).values
    w = planning.action_values(P, R, values, 0.4, A)
    assert w[1, 2] == -np.inf and np.all(np.isfinite(w[A]))
    np.testing.assert_allclose(w.max(axis=1), values)


@pytest.mark.parametrize("bad", ["0.4", True, None])
def test_discount_must_be_a_number(bad):
    with pytest.raises(TypeError, match="discount"):
        planning.value_iteration(P, R, bad, A)


def test_tolerance_must_be_a_number():
    with pytest.raises(ValueError, match="tolerance"):
        planning.value_iteration(P, R, 0.4, A, tolerance="1e-3")


PLANNERS = {
    "value_iteration": lambda p, r, a: planning.value_iteration(p, r, 0.4, a),
    "asynchronous_value_iteration":
        lambda p, r, a: planning.asynchronous_value_iteration(p, r, 0.4, a, random=0),
    "policy_iteration": lambda p, r, a: planning.policy_iteration(p, r, 0.4, a),
    "value_determination":
        lambda p, r, a: planning.value_determination(p, r, [0, 0, 0], 0.4, a),
    "lookahead": lambda p, r, a: planning.lookahead(p, r, 50, 1.0, a),
    "lookahead_discounted": lambda p, r, a: planning.lookahead(p, r, 2000, 0.999, a),
}


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("scale", [3e307, -3e307, 1.7e308])
def test_planners_refuse_rewards_whose_values_overflow(planner, scale):
    rewards = R / np.abs(R).max() * scale
    with pytest.raises(ValueError, match="scale the rewards down"):
        PLANNERS[planner](P, rewards, A)


# 50 or 2000 undiscounted-ish lookahead steps of 1e306 do not fit, so they stop at 1e300.
@pytest.mark.parametrize("planner, scale", [
    (planner, scale) for planner in PLANNERS for scale in (1e290, 1e300, 1e306)
    if not (planner.startswith("lookahead") and scale > 1e300)])
def test_planners_take_large_rewards_that_fit(planner, scale):
    result = PLANNERS[planner](P, R / np.abs(R).max() * scale, A)
    values = result[0] if isinstance(result, tuple) else getattr(result, "values", result)
    assert np.isfinite(values).all()


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_action_values_refuse_values_that_overflow():
    with pytest.raises(ValueError, match="overflow"):
        planning.action_values(P, R / 18 * 1e308, [1.7e308] * 3, 1.0, A)


COMPLEX, STRINGS, OBJECTS = P + 0j, P.astype(str), P.astype(object)


@pytest.mark.parametrize("call, name", [
    (lambda: planning.value_iteration(COMPLEX, R, 0.4, A), "transitions"),
    (lambda: planning.value_iteration(P, R + 1j, 0.4, A), "rewards"),
    (lambda: planning.policy_iteration(STRINGS, R, 0.4, A), "transitions"),
    (lambda: planning.lookahead(P, R.astype(object), 2, available=A), "rewards"),
    (lambda: planning.value_iteration(P, R, 0.4, A + 0j), "available"),
    (lambda: planning.value_iteration(P, R, 0.4, A.astype(str)), "available"),
    (lambda: planning.action_values(P, R, np.zeros(3) + 1j, 0.4, A), "values"),
    (lambda: planning.value_determination(P, R, np.zeros(3) + 0j, 0.4, A), "policy"),
    (lambda: planning.value_determination(P, R, ["0", "0", "0"], 0.4, A), "policy"),
    (lambda: planning.asynchronous_value_iteration(P, R, 0.4, A, order=[0, 1, 2j]), "order"),
    (lambda: planning.policy_iteration(P, [[[0, 1, "x"]] * 3] * 3, 0.4, A), "rewards"),
])
def test_planners_refuse_arrays_that_are_not_real(call, name):
    with pytest.raises(TypeError, match=name):
        call()
