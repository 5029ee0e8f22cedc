"""SVIC's memory-based options, each a small class holding its arrays (a leading run axis B):
experience replay's ring buffer (Lin 1991), Dyna's learned linear model and its planning
(Sutton 1990), and the queue of Section 4's n-step returns.

Each names the arrays a checkpoint keeps in `STATE` (its attributes of those names);
`rl.svic.SVIC` owns one of each and passes in its update, called as
`update(x, k, r, γ·discount, x', active)` or `move_toward(x, k, target, active)`.
"""

import numpy as np

from rl.svic.rules import n_step_return
from rl.svic.streams import Draws
from tasks import cartpole_logic as logic
from tasks.checks import check_count


def check_memory(config):
    """Checks `config`'s memory fields and how they fit its others; returns them as ints.

      replay_size: 0 (off), or the past transitions (x, k, r, γ·discount, x') each
        seed keeps for experience replay (Lin 1991, `ReplayMemory`): after each
        step, replay_updates updates on transitions drawn uniformly from them (the
        seed's own replay stream). Needs trace = 0 and a target of (x, k, r, x')
        alone ("max" or "expected_sarsa").
      planning_updates: 0 (off), or Dyna's (Sutton 1990) planning updates after
        each step, on simulated transitions (`Dyna`): a remembered state, a random
        action, x' from the seed's learned model and r, discount from the balance
        task's failure rule at x'. Needs replay_size > 0 and the balance task;
        replay_updates may then be 0.
    """
    checked = {name: check_count(name, getattr(config, name), 0)
               for name in ("replay_size", "replay_updates", "planning_updates")}
    if checked["planning_updates"] and not (checked["replay_size"] and config.task == "balance"):
        raise ValueError("planning_updates (Dyna) needs replay_size > 0 (its memory of "
                         "states) and the balance task (its failure rule)")
    if checked["replay_size"] and config.trace > 0:
        raise ValueError("replay (replay_size > 0) needs the one-step rule (trace = 0)")
    if config.target == "sarsa" and checked["replay_size"]:
        raise ValueError("SARSA's target needs the next action taken, unknown for "
                         "remembered or simulated transitions: replay and Dyna need "
                         "target='max' or 'expected_sarsa'")
    return checked


class ReplayMemory:
    """Each seed's last `size` transitions (x, k, r, γ·discount, x') in a ring buffer,
    drawn uniformly from the seed's replay stream.

    Attributes:
      size: n, transitions kept per seed (0: off; the arrays are then empty).
      x, next: float64 (B, n, d); action: int64 (B, n); reward, discount: float64 (B, n).
      count: int64 (B,), transitions stored so far (the ring's next slot mod n).
      stream: the `Draws` (width 2) of the seeds' replay Generators.
    """

    STATE = ("x", "next", "action", "reward", "discount", "count")

    def __init__(self, size, num_runs, num_dims, generators):
        self.size = size
        self.x = np.zeros((num_runs, size, num_dims))
        self.next = np.zeros((num_runs, size, num_dims))
        self.action = np.zeros((num_runs, size), np.int64)
        self.reward, self.discount = np.zeros((num_runs, size)), np.zeros((num_runs, size))
        self.count = np.zeros(num_runs, np.int64)
        self.stream = Draws(generators, 2)

    def remember(self, ids, x, actions, reward, discount, x_next):
        """Stores the transition of each seed in `ids` (indices into the (B, ...) arguments)."""
        slot = self.count[ids] % self.size
        self.x[ids, slot] = x[ids]
        self.next[ids, slot] = x_next[ids]
        self.action[ids, slot] = actions[ids]
        self.reward[ids, slot] = reward[ids]
        self.discount[ids, slot] = discount[ids]
        self.count[ids] += 1

    def sample(self, active):
        """A slot of each seed's memory drawn uniformly (the replay stream, consumed
        for the seeds `active`), and a second draw (for a random action)."""
        draws = self.stream.take(active)
        filled = np.minimum(self.count, self.size)
        slot = np.minimum((draws[:, 0] * filled).astype(np.int64), np.maximum(filled - 1, 0))
        return slot, draws[:, 1]

    def replay(self, updates, active, update):
        """`updates` updates of the seeds `active` on remembered transitions."""
        ids = np.arange(len(self.count))
        for _ in range(updates):
            slot, _ = self.sample(active)
            update(self.x[ids, slot], self.action[ids, slot], self.reward[ids, slot],
                   self.discount[ids, slot], self.next[ids, slot], active)


class Dyna:
    """Dyna's learned model and planning, per seed: for each action k the least-squares
    fit x' − x ≈ [x, 1] · A_k over the seed's real transitions, from its sums
    gram = Σ [x, 1]ᵀ[x, 1] (B, K, d+1, d+1) and cross = Σ [x, 1]ᵀ(x' − x) (B, K, d+1, d).

    Planning simulates from remembered states: a uniformly random action, x' from the
    model, and r, discount from the balance task's failure rule at x'.
    """

    STATE = ("gram", "cross")

    def __init__(self, config, num_runs):
        d = config.num_dims
        self.config = config
        self.gram = np.zeros((num_runs, config.num_actions, d + 1, d + 1))
        self.cross = np.zeros((num_runs, config.num_actions, d + 1, d))

    def observe(self, ids, x, actions, x_next):
        """Adds the real transitions of the seeds `ids` to their sums."""
        features = np.concatenate([x[ids], np.ones((ids.size, 1))], axis=1)
        k = actions[ids]
        self.gram[ids, k] += features[:, :, None] * features[:, None, :]
        self.cross[ids, k] += features[:, :, None] * (x_next[ids] - x[ids])[:, None, :]

    def model(self):
        """A, float64 (B, K, d+1, d): the least-squares fits (with a 1e-6 ridge)."""
        ridge = 1e-6 * np.eye(self.config.num_dims + 1)
        return np.linalg.solve(self.gram + ridge, self.cross)

    def plan(self, replay, active, update):
        """config.planning_updates updates of the seeds `active` on simulated transitions
        from states of `replay` (a `ReplayMemory`, whose stream it draws from)."""
        config = self.config
        num_runs = len(replay.count)
        ids = np.arange(num_runs)
        model = self.model()
        task = config.task_config()
        for _ in range(config.planning_updates):
            slot, draw = replay.sample(active)
            x = replay.x[ids, slot]
            k = np.minimum((draw * config.num_actions).astype(np.int64), config.num_actions - 1)
            features = np.concatenate([x, np.ones((num_runs, 1))], axis=1)
            x_next = x + np.einsum("bi,bij->bj", features, model[ids, k])
            x_next = np.where(np.isfinite(x_next), x_next, x)
            failed = ~(np.abs(x_next[:, 0]) < task.failure_angle)
            if config.include_cart_position and task.track_limit is not None:
                failed |= ~(np.abs(x_next[:, 3]) < task.track_limit)
            update(x, k, np.where(failed, logic.FAILURE_REWARD, 0.0),
                   np.where(failed, 0.0, config.discount), x_next, active)


class ReturnQueue:
    """Each seed's transitions (x_j, k_j, r_j, γ·discount_j, greedy_j) awaiting their
    n-step update, oldest first (`SVICConfig.return_steps` = n).

    Attributes:
      cut: Watkins' cut after exploratory actions (Figure 1-3's off-policy max);
        without it every greedy_j counts as greedy (the on-policy targets).
      x: float64 (B, n, d); action: int64 (B, n); reward, discount: float64 (B, n);
      greedy: bool (B, n), whether k_j was greedy; count: int64 (B,), queued.
    """

    STATE = ("x", "action", "reward", "discount", "greedy", "count")

    def __init__(self, steps, num_runs, num_dims, cut=True):
        self.steps = steps
        self.cut = cut
        self.x = np.zeros((num_runs, steps, num_dims))
        self.action = np.zeros((num_runs, steps), np.int64)
        self.reward = np.zeros((num_runs, steps))
        self.discount = np.zeros((num_runs, steps))
        self.greedy = np.zeros((num_runs, steps), bool)
        self.count = np.zeros(num_runs, np.int64)

    def push(self, ids, x, actions, reward, discount, greedy):
        """Queues the transition of each seed in `ids` (indices into the (B, ...) arguments)."""
        slot = self.count[ids]
        self.x[ids, slot] = x[ids]
        self.action[ids, slot] = actions[ids]
        self.reward[ids, slot] = reward[ids]
        self.discount[ids, slot] = discount[ids]
        self.greedy[ids, slot] = greedy[ids]
        self.count[ids] += 1

    def update(self, active, ended, x_next, predict, move_toward, value):
        """A seed `active` holding n moves CMAC_k(x_0) toward its oldest transition's
        return; a seed whose trial `ended` does so for all it holds, oldest first.

        Args:
          active, ended: bool (B,); x_next: x' after the newest transitions, (B, d).
          predict: the CMACs, x (B, d) -> CMAC_i(x) (B, K), as they are at each update.
          move_toward: moves CMAC_k(x) toward a target for the seeds it is given.
          value: a state's value under the target, from its CMAC_i, (B, K) -> (B,):
            max_i for Figure 1-3's, SARSA's or expected SARSA's for theirs.
        """
        due = active & ((self.count == self.steps) | ended)
        while due.any():
            move_toward(self.x[:, 0], self.action[:, 0], self._returns(predict, x_next, value),
                        due)
            for queue in (self.x, self.action, self.reward, self.discount, self.greedy):
                queue[due] = np.roll(queue[due], -1, axis=1)
            self.count -= due
            due = ended & (self.count > 0)

    def _returns(self, predict, x_next, value):
        """`n_step_return` of each seed's queue, with the CMACs as they are now: λ_j = 1
        after a greedy k_j, 0 (the cut) after an exploratory one."""
        if not self.cut:
            return n_step_return(self.reward, self.discount, np.ones_like(self.greedy),
                                 np.zeros_like(self.reward), value(predict(x_next)),
                                 self.count)
        values = np.stack([value(predict(self.x[:, j])) for j in range(self.steps)], axis=1)
        return n_step_return(self.reward, self.discount, self.greedy, values,
                             value(predict(x_next)), self.count)
