"""Measures of learning runs, fed with the learner's `Experience` blocks.

Policy stabilization (section 5): a run's policy stabilization time is the
iteration at which its greedy policy η_t = argmax_u W_t(x, u) first takes a value
that it then keeps for at least `window` (500) iterations; that policy is the
run's earliest stable policy.
"""

import numpy as np


class PolicyStabilization:
    """Finds, for B runs, the earliest policy that holds for `window` iterations.

    An observer for `SVI.run`, made with the learner's policy before its first
    step. `time[b]` is run b's stabilization time: the number of iterations after
    which its earliest stable policy first held (0 for the initial policy).
    `policy[b]` is that policy. A run that has not yet kept a policy for
    `window` iterations has `time[b] = -1` and `stabilized[b] = False`.
    """

    def __init__(self, initial_policy, window=500):
        if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
            raise ValueError(f"window must be an integer >= 1, got {window!r}")
        initial_policy = np.asarray(initial_policy)
        if initial_policy.ndim != 2:
            raise ValueError(f"initial_policy must have shape (runs, states), "
                             f"got {initial_policy.shape}")
        self.window = int(window)
        self.time = np.full(initial_policy.shape[0], -1, dtype=np.int64)
        self.policy = np.full(initial_policy.shape, -1, dtype=np.int64)
        self._last = initial_policy.copy()
        self._since = np.zeros(initial_policy.shape[0], dtype=np.int64)

    @property
    def stabilized(self):
        return self.time >= 0

    def observe(self, experience):
        policy = experience.policy  # (B, T, S): η after iterations first_step + 1 ...
        iteration = experience.first_step + 1 + np.arange(policy.shape[1])
        previous = np.concatenate([self._last[:, None], policy[:, :-1]], axis=1)
        changed = np.any(policy != previous, axis=2)
        since = np.maximum(self._since[:, None],
                           np.maximum.accumulate(np.where(changed, iteration, -1), axis=1))
        hit = (iteration - since >= self.window) & ~self.stabilized[:, None]
        found = hit.any(axis=1)
        first = hit.argmax(axis=1)[found]
        self.time[found] = since[found, first]
        self.policy[found] = policy[found, first]
        self._since = since[:, -1]
        self._last = policy[:, -1].astype(self._last.dtype)


def policy_matches(policies, optimal):
    """Whether each policy (..., S) equals `optimal` (S,) in every state."""
    return np.all(np.asarray(policies) == np.asarray(optimal), axis=-1)
