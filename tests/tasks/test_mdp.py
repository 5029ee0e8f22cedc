"""A finite MDP as arrays (`tasks.mdp`): the checks every planner and learner relies on,
the quick reward, masked maxima and Simulate(x, u) of Figure 1-1."""

import numpy as np
import pytest

from tasks import howard, mdp

P, R, AVAILABLE = howard.TAXICAB_TRANSITIONS, howard.TAXICAB_REWARDS, howard.TAXICAB_AVAILABLE


def test_validate_returns_typed_arrays_and_a_full_mask_by_default():
    transitions, rewards, available = mdp.validate(P.tolist(), R.astype(int),
                                                   AVAILABLE.astype(int))
    assert transitions.dtype == rewards.dtype == np.float64 and available.dtype == bool
    np.testing.assert_array_equal(transitions, P)
    np.testing.assert_array_equal(rewards, R)
    np.testing.assert_array_equal(available, AVAILABLE)
    _, _, available = mdp.validate(howard.TWO_STATE_TRANSITIONS, howard.TWO_STATE_REWARDS)
    assert available.shape == (2, 2) and available.all()


@pytest.mark.parametrize("change, message", [
    (lambda p, r, a: (p[:, :, :2], r, a), r"shape \(states, actions, states\)"),
    (lambda p, r, a: (p, r[:, :2], a), "rewards must have the shape"),
    (lambda p, r, a: (p, r, a[:, :2]), "available must have shape"),
    (lambda p, r, a: (p, r, np.full_like(a, 2, dtype=int)), "booleans"),
    (lambda p, r, a: (np.where(np.arange(3) == 1, -0.25, p), r, a), r"transitions\[0, 0, 1\]"),
    (lambda p, r, a: (p, np.where(np.arange(3) == 2, np.inf, r), a), r"rewards\[0, 0, 2\]"),
    (lambda p, r, a: (p, r, np.array([[1, 1, 1], [0, 0, 0], [1, 1, 1]], bool)),
     "state 1 has no available action"),
    (lambda p, r, a: (p * 0.9, r, a), r"transitions\[0, 0, :\] sums to 0.9"),
])
def test_validate_names_the_entry_at_fault(change, message):
    with pytest.raises(ValueError, match=message):
        mdp.validate(*change(P.copy(), R.copy(), AVAILABLE.copy()))


def test_validate_ignores_the_rows_of_unavailable_actions():
    transitions = P.copy()
    transitions[1, 2] = 0.0                 # state 2's action c: masked, need not sum to 1
    mdp.validate(transitions, R, AVAILABLE)
    with pytest.raises(ValueError, match=r"transitions\[1, 2, :\]"):
        mdp.validate(transitions, R)


@pytest.mark.parametrize("value", [np.array([1j]), ["a"], [[0.5], [0.5, 0.5]]])
def test_validate_refuses_what_is_not_real_numbers(value):
    with pytest.raises(TypeError):
        mdp.validate(value, R)


def test_check_discount():
    assert mdp.check_discount(0) == 0.0 and mdp.check_discount(np.float32(0.5)) == 0.5
    assert mdp.check_discount(1, allow_one=True) == 1.0
    for bad in (1.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match=r"\[0, 1\)"):
            mdp.check_discount(bad)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        mdp.check_discount(1.5, allow_one=True)
    for bad in (True, "0.5", None):
        with pytest.raises(TypeError, match="discount"):
            mdp.check_discount(bad)


def test_check_value_range_bounds_the_largest_value():
    mdp.check_value_range(R, 0.9)
    huge = np.full_like(R, mdp.VALUE_LIMIT / 5)
    mdp.check_value_range(huge, 0.0)                 # |V| = |R|
    with pytest.raises(ValueError, match="at discount γ = 0.9"):
        mdp.check_value_range(huge, 0.9)             # 10 |R|
    with pytest.raises(ValueError, match="over 6 steps"):
        mdp.check_value_range(huge, 1.0, horizon=6)
    mdp.check_value_range(huge, 1.0, horizon=1)
    masked = huge.copy()
    masked[~AVAILABLE] = mdp.VALUE_LIMIT            # only where no action is taken
    mdp.check_value_range(np.where(AVAILABLE[..., None], R, masked), 0.9, available=AVAILABLE)


def test_expected_rewards_are_the_quick_rewards_of_table_1_1():
    q = mdp.expected_rewards(P, R)
    # state 1, action a: 1/2·10 + 1/4·4 + 1/4·8 = 8
    assert q[0, 0] == pytest.approx(8.0) and q[1, 1] == pytest.approx(15.0)
    np.testing.assert_allclose(q, (P * R).sum(axis=2))


def test_masked_max_and_greedy_policy_never_pick_an_unavailable_action():
    values = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 9.0], [5.0, 5.0, 0.0]])
    np.testing.assert_array_equal(mdp.masked_max(values, AVAILABLE), [3.0, 2.0, 5.0])
    np.testing.assert_array_equal(mdp.greedy_policy(values, AVAILABLE), [2, 1, 0])  # tie: lowest
    batch = np.stack([values, -values])
    np.testing.assert_array_equal(mdp.greedy_policy(batch, AVAILABLE), [[2, 1, 0], [0, 0, 2]])


def test_cumulative_transitions_end_at_infinity_from_the_last_possible_state():
    cumulative = mdp.cumulative_transitions(P)
    assert np.isinf(cumulative[..., -1][AVAILABLE]).all()
    # state 2 under a: ρ = (1/2, 0, 1/2), so inf from the third state on
    np.testing.assert_array_equal(cumulative[1, 0], [0.5, 0.5, np.inf])
    rounded = np.array([[[0.1] * 10]])       # sums to 0.9999999999999999
    assert (mdp.cumulative_transitions(rounded)[0, 0] <= np.nextafter(1.0, 0)).sum() == 9


def test_simulator_draws_follow_the_table_and_batch_like_single_calls():
    simulate = mdp.Simulator(P, R)
    rng = np.random.default_rng(0)
    n = 200_000
    next_states, rewards = simulate(np.zeros(n, int), np.ones(n, int), rng.random(n))
    np.testing.assert_allclose(np.bincount(next_states, minlength=3) / n, P[0, 1], atol=0.005)
    np.testing.assert_array_equal(rewards, R[0, 1][next_states])
    states, actions, draws = rng.integers(0, 3, 50), rng.integers(0, 2, 50), rng.random(50)
    batch = simulate(states, actions, draws)
    single = [simulate(x, u, d) for x, u, d in zip(states, actions, draws)]
    np.testing.assert_array_equal(batch[0], [s for s, _ in single])
    np.testing.assert_array_equal(batch[1], [r for _, r in single])
    assert simulate(1, 0, 0.5) == (2, 18.0)   # a draw at 1/2 skips state 2's zero
