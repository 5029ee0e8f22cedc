"""The rules stochastic value iteration shares with SVIC, as pure functions (rlax style).

`scheduled_greedy_probability` is Section 4's exploration schedule ξ_t and
`watkins_backup` one step of its n-step return with Watkins' cut;
`greedy_probability` and `n_step_return` apply them to arrays. Both scalar rules
are numba-compiled, so `rl.tabular.svi`'s kernel calls the very functions that
`rl.svic.rules` re-exports; called from Python on numpy arrays they compute
elementwise.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def scheduled_greedy_probability(xi, decay, t):
    """ξ_t of the schedule 1 − ξ_t = (1 − ξ) τ / (τ + t), τ = `decay` > 0, which takes
    the exploration rate 1 − ξ to zero; scalars or arrays."""
    return 1 - (1 - xi) * decay / (decay + t)


def greedy_probability(xi, decay, t):
    """ξ_t at steps (or trials) t: ξ itself without decay (`decay` None), else
    `scheduled_greedy_probability`; float64 of t's shape."""
    t = np.asarray(t, dtype=float)
    if decay is None:
        return np.full(t.shape, float(xi))
    return np.asarray(scheduled_greedy_probability(float(xi), float(decay), t), dtype=float)


@numba.njit(cache=True)
def watkins_backup(value, trace, reward, discount, backup):
    """B_j = (1 − λ_j) V(x_j) + λ_j (r_j + γ_j B_{j+1}): one step back of an n-step
    return, λ_j = `trace` (0 after an exploratory action, Watkins' cut onto
    V(x_j) = `value`; λ after a greedy one, 1 for Watkins); scalars or arrays."""
    return (1 - trace) * value + trace * (reward + discount * backup)


def n_step_return(rewards, discounts, traces, values, bootstrap, count):
    """Section 4's n-step return with Watkins' cut, of each run's oldest transition.

    With the run's `count` transitions queued oldest first (x_j, u_j, r_j, x_{j+1}):
    B_count = bootstrap, B_j = `watkins_backup` of B_{j+1} for 0 < j < count, and
    G = r_0 + γ_0 B_1. Read literally, the chapter's nested formula drops everything
    after a cut, the bootstrap included; a cut here falls back on V(x_j) (Watkins'
    Q(λ)), on purpose.

    Args:
      rewards, discounts: r_j and γ_j (γ times the task's discount), (B, n).
      traces: λ_j, float or bool (B, n): 0 (False) after an exploratory action u_j,
        λ (True: 1) after a greedy one (u_0's is not used).
      values: V(x_j) = max_u W(x_j, u), (B, n).
      bootstrap: V(x') after the newest transition, (B,).
      count: the transitions queued, int (B,), each in [1, n].

    Returns:
      G, float64 (B,).
    """
    rewards = np.asarray(rewards, dtype=float)
    discounts = np.asarray(discounts, dtype=float)
    traces = np.asarray(traces, dtype=float)
    values = np.asarray(values, dtype=float)
    backup = np.asarray(bootstrap, dtype=float)
    for j in range(rewards.shape[1] - 1, 0, -1):
        through = watkins_backup(values[:, j], traces[:, j], rewards[:, j], discounts[:, j],
                                 backup)
        backup = np.where(j < count, through, backup)
    return rewards[:, 0] + discounts[:, 0] * backup
