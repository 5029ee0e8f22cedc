"""Exact planning on a known finite MDP (section 3 of the chapter).

All planners take `transitions[x, u, x']` = ρ_{x,x'}(u), `rewards[x, u, x']` =
R(x, u, x') and an optional mask `available[x, u]`, and honour the mask: a
policy never picks an unavailable action and a max never looks at one.
"""

import dataclasses

import numpy as np

from tasks import checks, mdp


@dataclasses.dataclass(frozen=True)
class Plan:
    """What a planner found: V(x), η(x), W(x, u) and the iterations it took."""

    values: np.ndarray
    policy: np.ndarray
    action_values: np.ndarray
    iterations: int


def _backup(transitions, rewards, values, discount):
    return mdp.expected_rewards(transitions, rewards) + discount * transitions @ values


def action_values(transitions, rewards, values, discount, available=None):
    """W(x, u) = Σ_x' ρ_{x,x'}(u) [R(x, u, x') + γ V(x')], -inf where u is unavailable."""
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount, allow_one=True)
    values = checks.check_real_array("values", values)
    if values.shape != (transitions.shape[0],) or not np.all(np.isfinite(values)):
        raise ValueError(f"values must be {transitions.shape[0]} finite numbers, got {values!r}")
    return _finite(np.where(available, _backup(transitions, rewards, values, discount),
                            -np.inf), available)


def lookahead(transitions, rewards, horizon, discount=1.0, available=None):
    """Finite-horizon value iteration: the optimal n-step lookahead values.

    V_1(x) = max_u Q(x, u) and V_i(x) = max_u [Q(x, u) + γ Σ_x' ρ_{x,x'}(u) V_{i-1}(x')],
    the chapter's V_n recurrence with the best action at each stage; γ = 1 (no
    discount) is allowed since the horizon is finite.

    Returns:
      `(values, policies)`, each of shape (n, S): row i - 1 holds V_i and the best
      first action with i steps to go.
    """
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount, allow_one=True)
    horizon = checks.check_count("lookahead horizon n", horizon)
    mdp.check_value_range(rewards, discount, horizon, available)
    values = np.zeros((horizon, transitions.shape[0]))
    policies = np.zeros((horizon, transitions.shape[0]), dtype=np.int64)
    previous = np.zeros(transitions.shape[0])
    for i in range(horizon):
        w = _backup(transitions, rewards, previous, discount)
        values[i] = previous = mdp.masked_max(w, available)
        policies[i] = mdp.greedy_policy(w, available)
    return values, policies


def _stopping_threshold(tolerance, discount):
    """Largest sup-norm change of one sweep that guarantees ||V - V*|| <= tolerance.

    For a γ-contraction, ||V_{k+1} - V*|| <= γ/(1 - γ) ||V_{k+1} - V_k||.
    """
    if not (checks.is_real(tolerance) and np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a positive number, got {tolerance!r}")
    return np.inf if discount == 0 else tolerance * (1 - discount) / discount


def value_iteration(transitions, rewards, discount, available=None, tolerance=1e-10,
                    max_iterations=100_000):
    """Discounted value iteration (Bellman 1957), synchronous sweeps.

    V_{k+1}(x) = max_u [Q(x, u) + γ Σ_x' ρ_{x,x'}(u) V_k(x')] from V_0 = 0, until
    the returned values are within `tolerance` of V* in the sup norm.

    Raises:
      RuntimeError: if `max_iterations` sweeps do not reach the tolerance.
    """
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount)
    mdp.check_value_range(rewards, discount, available=available)
    threshold = _stopping_threshold(tolerance, discount)
    checks.check_count("max_iterations", max_iterations)
    values = np.zeros(transitions.shape[0])
    for iteration in range(1, max_iterations + 1):
        w = _backup(transitions, rewards, values, discount)
        new_values = mdp.masked_max(w, available)
        change = np.max(np.abs(new_values - values))
        values = new_values
        if change <= threshold:
            return _plan(transitions, rewards, values, discount, available, iteration)
    raise RuntimeError(
        f"value iteration did not reach tolerance {tolerance} in {max_iterations} sweeps"
    )


def asynchronous_value_iteration(transitions, rewards, discount, available=None, order=None,
                                 random=None, tolerance=1e-10, max_iterations=100_000):
    """In-place value iteration: states are backed up one at a time, in any order.

    Each backup V(x) := max_u [Q(x, u) + γ Σ_x' ρ_{x,x'}(u) V(x')] uses the newest
    values of the other states. A sweep visits the states in `order` (a sequence of
    state indices; repeats allowed, but every state must appear), or in a fresh
    random permutation drawn from `random` (a seed or Generator) when `order` is
    None. As long as every state is backed up infinitely often, V converges to V*
    (Watkins 1989). Stops when a sweep changes no value by more than the
    contraction threshold for `tolerance`.
    """
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount)
    mdp.check_value_range(rewards, discount, available=available)
    threshold = _stopping_threshold(tolerance, discount)
    checks.check_count("max_iterations", max_iterations)
    num_states = transitions.shape[0]
    if order is not None:
        order = checks.check_real_array("order", order, dtype=None)
        if order.ndim != 1 or order.dtype.kind not in "iu" or order.size == 0:
            raise ValueError(f"order must be a 1-D sequence of state indices, got {order!r}")
        if order.min() < 0 or order.max() >= num_states:
            raise ValueError(f"order holds indices outside [0, {num_states}): {order!r}")
        if np.unique(order).size != num_states:
            raise ValueError("order must visit every state at least once per sweep")
    rng = np.random.default_rng(random)
    q = mdp.expected_rewards(transitions, rewards)
    values = np.zeros(num_states)
    for iteration in range(1, max_iterations + 1):
        sweep = rng.permutation(num_states) if order is None else order
        change = 0.0
        for x in sweep:
            backed_up = np.max(np.where(
                available[x], q[x] + discount * transitions[x] @ values, -np.inf))
            change = max(change, abs(backed_up - values[x]))
            values[x] = backed_up
        if change <= threshold:
            return _plan(transitions, rewards, values, discount, available, iteration)
    raise RuntimeError(
        f"asynchronous value iteration did not reach tolerance {tolerance} "
        f"in {max_iterations} sweeps"
    )


def check_policy(policy, available):
    """Returns η as an int array (S,) after checking it picks an available action everywhere."""
    policy = checks.check_real_array("policy", policy, dtype=None)
    num_states, num_actions = available.shape
    if policy.shape != (num_states,):
        raise ValueError(f"policy must have shape ({num_states},), got {policy.shape}")
    if policy.dtype.kind not in "iu":
        if policy.dtype.kind != "f" or not np.all(np.isfinite(policy)) \
                or not np.all(policy == np.round(policy)):
            raise ValueError(f"policy must hold integer action indices, got {policy!r}")
    policy = policy.astype(np.int64)
    outside = (policy < 0) | (policy >= num_actions)
    if outside.any():
        x = int(np.argmax(outside))
        raise ValueError(f"policy[{x}] = {policy[x]} is not an action in [0, {num_actions})")
    unavailable = ~available[np.arange(num_states), policy]
    if unavailable.any():
        x = int(np.argmax(unavailable))
        raise ValueError(
            f"policy[{x}] = {policy[x]} is not available in state {x}; available actions "
            f"are {np.flatnonzero(available[x]).tolist()}"
        )
    return policy


def value_determination(transitions, rewards, policy, discount, available=None):
    """V^η by a linear solve: (I - γ P_η) V = Q_η (Howard 1960).

    P_η[x, x'] = ρ_{x,x'}(η(x)) and Q_η(x) = Q(x, η(x)).
    """
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount)
    mdp.check_value_range(rewards, discount, available=available)
    policy = check_policy(policy, available)
    states = np.arange(transitions.shape[0])
    p_policy = transitions[states, policy]
    q_policy = mdp.expected_rewards(transitions, rewards)[states, policy]
    return _finite(np.linalg.solve(np.eye(states.size) - discount * p_policy, q_policy))


def policy_iteration(transitions, rewards, discount, available=None, initial_policy=None,
                     max_iterations=10_000):
    """Howard's policy iteration: value determination, then policy improvement.

    Improvement keeps the current action unless another is strictly better (by more
    than 1e-12 relative), so the loop cannot cycle between equally good policies.
    Starts from `initial_policy`, or from the greedy policy of the quick rewards Q.
    """
    transitions, rewards, available = mdp.validate(transitions, rewards, available)
    discount = mdp.check_discount(discount)
    mdp.check_value_range(rewards, discount, available=available)
    checks.check_count("max_iterations", max_iterations)
    if initial_policy is None:
        policy = mdp.greedy_policy(mdp.expected_rewards(transitions, rewards), available)
    else:
        policy = check_policy(initial_policy, available)
    states = np.arange(transitions.shape[0])
    for iteration in range(1, max_iterations + 1):
        values = value_determination(transitions, rewards, policy, discount, available)
        w = np.where(available, _backup(transitions, rewards, values, discount), -np.inf)
        best = w.argmax(axis=1)
        current = w[states, policy]
        margin = 1e-12 * np.maximum(1.0, np.abs(current))
        improved = w[states, best] > current + margin
        if not improved.any():
            return Plan(values, policy, _finite(w, available), iteration)
        policy = np.where(improved, best, policy)
    raise RuntimeError(f"policy iteration did not settle in {max_iterations} iterations")


def _plan(transitions, rewards, values, discount, available, iterations):
    w = np.where(available, _backup(transitions, rewards, values, discount), -np.inf)
    return Plan(_finite(values), mdp.greedy_policy(w, available), _finite(w, available),
                iterations)


def _finite(values, available=None):
    """`values` after checking they are finite (where `available`): a planner never
    returns an overflowed result."""
    if not np.isfinite(values if available is None else values[available]).all():
        raise ValueError("the values overflow the floats; scale the rewards down")
    return values
