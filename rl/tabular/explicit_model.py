"""The explicit-model approach of section 3: estimate ρ and R, then plan.

From the transitions the controller experiences, ρ̂_{x,x'}(u) = N(x, u, x') /
N(x, u) and R̂(x, u, x') = the mean reward seen on (x, u, x'); value iteration on
(ρ̂, R̂) gives the policy. A pair (x, u) not yet tried is planned as a stay in x
with reward 0, and an unseen outcome has R̂ = 0.
"""

import numpy as np

from rl.tabular import planning


class ModelEstimate:
    """Counts of the transitions of B runs, an observer for `SVI.run`."""

    def __init__(self, num_runs, num_states, num_actions):
        shape = (num_runs, num_states, num_actions, num_states)
        self.counts = np.zeros(shape, dtype=np.int64)
        self.reward_sums = np.zeros(shape)

    def observe(self, experience):
        runs = np.broadcast_to(np.arange(self.counts.shape[0])[:, None], experience.state.shape)
        index = np.ravel_multi_index(
            (runs, experience.state, experience.action, experience.next_state),
            self.counts.shape)
        self.counts.reshape(-1)[:] += np.bincount(index.ravel(), minlength=self.counts.size)
        self.reward_sums.reshape(-1)[:] += np.bincount(
            index.ravel(), weights=experience.reward.ravel(), minlength=self.counts.size)

    def estimate(self):
        """(ρ̂, R̂), each (B, S, U, S)."""
        tried = self.counts.sum(axis=-1, keepdims=True)
        num_states = self.counts.shape[1]
        stay = np.broadcast_to(np.eye(num_states)[None, :, None, :], self.counts.shape)
        transitions = np.where(tried > 0, self.counts / np.maximum(tried, 1), stay)
        rewards = np.where(self.counts > 0, self.reward_sums / np.maximum(self.counts, 1), 0.0)
        return transitions, rewards

    def plan(self, discount, available=None):
        """The optimal policy of each run's estimated model, (B, S)."""
        transitions, rewards = self.estimate()
        return np.stack([
            planning.value_iteration(p, r, discount, available).policy
            for p, r in zip(transitions, rewards)])
