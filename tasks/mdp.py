"""A finite MDP as arrays, and the checks every consumer of one relies on.

States X and actions U are indices. `transitions[x, u, x']` is ρ_{x,x'}(u),
`rewards[x, u, x']` is R(x, u, x'), and `available[x, u]` says whether action u
may be taken in state x.
"""

import numpy as np

from tasks import checks

SUM_TOLERANCE = 1e-9


def validate(transitions, rewards, available=None):
    """Returns `(transitions, rewards, available)` as float64, float64 and bool arrays.

    Checks that the shapes agree ((S, U, S), (S, U, S), (S, U)), that every
    probability is finite and non-negative, that each available action's row sums
    to 1 (to 1e-9), that rewards are finite, and that every state has an action.
    `available=None` makes every action available everywhere.

    Raises:
      ValueError: naming the state and action at fault.
      TypeError: for an array that does not hold real numbers (complex, object, strings).
    """
    transitions = checks.check_real_array("transitions", transitions)
    rewards = checks.check_real_array("rewards", rewards)
    if transitions.ndim != 3 or transitions.shape[0] != transitions.shape[2]:
        raise ValueError(
            f"transitions must have shape (states, actions, states), got {transitions.shape}"
        )
    num_states, num_actions, _ = transitions.shape
    if num_states == 0 or num_actions == 0:
        raise ValueError(f"an MDP needs at least one state and one action, got {transitions.shape}")
    if rewards.shape != transitions.shape:
        raise ValueError(
            f"rewards must have the shape of transitions {transitions.shape}, got {rewards.shape}"
        )
    if available is None:
        available = np.ones((num_states, num_actions), dtype=bool)
    else:
        available = np.asarray(available)
        if available.dtype != bool:
            checks.check_real_array("available", available, dtype=None)
        if available.shape != (num_states, num_actions):
            raise ValueError(
                f"available must have shape (states, actions) = {(num_states, num_actions)}, "
                f"got {available.shape}"
            )
        if available.dtype != bool:
            if not np.all((available == 0) | (available == 1)):
                raise ValueError("available must hold booleans (or 0/1)")
            available = available.astype(bool)
    bad = ~np.isfinite(transitions) | (transitions < 0)
    if bad.any():
        x, u, y = np.argwhere(bad)[0]
        raise ValueError(
            f"transitions[{x}, {u}, {y}] = {float(transitions[x, u, y])}: probabilities must be "
            "finite and non-negative"
        )
    bad = ~np.isfinite(rewards)
    if bad.any():
        x, u, y = np.argwhere(bad)[0]
        raise ValueError(f"rewards[{x}, {u}, {y}] = {float(rewards[x, u, y])} is not finite")
    empty = ~available.any(axis=1)
    if empty.any():
        raise ValueError(f"state {int(np.argmax(empty))} has no available action")
    sums = transitions.sum(axis=2)
    bad = available & (np.abs(sums - 1.0) > SUM_TOLERANCE)
    if bad.any():
        x, u = np.argwhere(bad)[0]
        raise ValueError(
            f"transitions[{x}, {u}, :] sums to {float(sums[x, u]):.12g}, not 1: each available "
            "action's next-state probabilities must sum to 1"
        )
    return transitions, rewards, available


def check_discount(discount, allow_one=False):
    """Returns γ as a float after checking 0 <= γ < 1 (or <= 1 with `allow_one`)."""
    if not checks.is_real(discount):
        raise TypeError(f"discount γ must be a real number, got {discount!r}")
    value = float(discount)
    upper_ok = value <= 1.0 if allow_one else value < 1.0
    if not (np.isfinite(value) and value >= 0.0 and upper_ok):
        allowed = "[0, 1]" if allow_one else "[0, 1)"
        raise ValueError(f"discount γ must lie in {allowed}, got {discount!r}")
    return value


VALUE_LIMIT = float(np.finfo(np.float64).max) / 4


def check_value_range(rewards, discount, horizon=None, available=None):
    """Checks that values stay far inside the floats: max |R| · Σ_{i<n} γ^i, the largest
    |V| (n = `horizon`, or unbounded for γ < 1; R over the `available` actions), must not
    exceed `VALUE_LIMIT`, so that no backup, sum or difference of values can overflow.
    ValueError otherwise."""
    largest = float(np.max(np.abs(rewards if available is None else rewards[available])))
    if horizon is None:
        scale = 1.0 / (1.0 - discount)
    else:
        scale = float(horizon) if discount == 1.0 else (1.0 - discount**horizon) / (1.0 - discount)
    if largest * scale > VALUE_LIMIT:
        over = f"over {horizon} steps" if horizon is not None else f"at discount γ = {discount}"
        raise ValueError(
            f"rewards up to |R| = {largest:.4g} {over} give values up to {largest * scale:.4g}, "
            f"beyond {VALUE_LIMIT:.4g} (a quarter of the largest float); scale the rewards down")


def expected_rewards(transitions, rewards):
    """Q(x, u) = Σ_x' ρ_{x,x'}(u) R(x, u, x'), the expected immediate ("quick") reward."""
    return np.einsum("xuy,xuy->xu", transitions, rewards)


def masked_max(action_values, available):
    """max_u W(x, u) over the available actions u, along the last axis."""
    return np.where(available, action_values, -np.inf).max(axis=-1)


def greedy_policy(action_values, available):
    """η(x) = argmax_u W(x, u) over available actions; ties go to the lowest index."""
    return np.where(available, action_values, -np.inf).argmax(axis=-1)


def cumulative_transitions(transitions):
    """Σ_{j<=x'} ρ_{x,j}(u) along the last axis, made +inf from each row's last
    positive entry on, so that inverting it with a draw from [0, 1) never lands on
    a next state of probability zero, whatever the rounding of the sums."""
    num_states = transitions.shape[-1]
    cumulative = np.cumsum(transitions, axis=-1)
    last = num_states - 1 - np.argmax(transitions[..., ::-1] > 0, axis=-1)
    cumulative[np.arange(num_states) >= last[..., None]] = np.inf
    return cumulative


class Simulator:
    """Simulate(x, u) -> (x', r) of Figure 1-1 for arrays of states and actions.

    x' is the first state whose cumulative probability (`cumulative_transitions`)
    exceeds a draw from [0, 1), so one uniform makes one transition and the same
    draws give the same transitions, for one state or a batch.
    """

    def __init__(self, transitions, rewards):
        num_states, num_actions, _ = transitions.shape
        cumulative = cumulative_transitions(transitions)
        # Column x * U + u holds the cumulative row of (x, u): gathering columns
        # keeps the reduction over next states on the leading axis, which numpy
        # does far faster than over a short trailing one.
        self._columns = cumulative.reshape(num_states * num_actions, num_states).T.copy()
        self._rewards = np.ascontiguousarray(rewards, dtype=np.float64).reshape(-1)
        self._num_actions = num_actions
        self._num_states = num_states

    def __call__(self, state, action, uniform):
        pair = np.asarray(state) * self._num_actions + np.asarray(action)
        next_state = (self._columns[:, pair] <= uniform).sum(axis=0)
        return next_state, self._rewards.take(pair * self._num_states + next_state)
