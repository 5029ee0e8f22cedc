"""SVIC's one-step update toward `SVICConfig.target`, the step every option shares:
Figure 1-3's rule and its traces (Q(λ), SARSA(λ)), replay's and Dyna's updates, and
the n-step returns' moves."""

import numpy as np

from rl.svic.rules import td_target, trace_update


class CMACUpdate:
    """The updates of B seeds' CMACs.

    Args:
      config: the `SVICConfig`; cmac: the seeds' CMACs (`SVIC.cmac`);
      trials: their `rl.svic.trials.Trials`, whose counters give ξ_t of the
        on-policy targets and the multiresolution CMACs' rates.
    """

    def __init__(self, config, cmac, trials):
        self.config = config
        self.cmac = cmac
        self.trials = trials

    def td(self, x, actions, reward, discount, x_next, active, next_actions=None, q_next=None,
           **traces):
        """Figure 1-3's update of the seeds `active`, toward the config's target:
        returns (q', x' clipped). `next_actions`: SARSA's k' (-1 where none);
        `q_next`: CMAC_i(x') before the update where it is known; `traces`:
        `traces` e and `trace_decay` γλ of Q(λ) or SARSA(λ), if any."""
        config = self.config
        if (config.target == "max" and config.multiresolution is None
                and not config.replacing_traces):
            _, q_next, clipped = self.cmac.td_update(
                x, actions, reward, discount, x_next, config.learning_rate,
                active=active, **traces)
            return q_next, clipped
        # the same step with the target from q(x') before it (level by level for
        # multiresolution CMACs, rl.cmac.multiresolution)
        if q_next is None:
            q_next = self.cmac.predict(x_next)
        target = td_target(config.target, reward, discount, q_next,
                           self.trials.greedy_probabilities(config, ahead=True), next_actions)
        if traces:
            self._trace_step(x, actions, target, active, **traces)
        else:
            self.move_toward(x, actions, target, active)
        return self.cmac.predict(x_next), self.clipped(x_next)

    def _trace_step(self, x, actions, target, active, traces, trace_decay):
        """Q(λ)'s or SARSA(λ)'s step (`trace_update`) of the seeds `active` toward `target`."""
        runs = np.flatnonzero(active)
        weights = self.cmac.weights
        weights[runs], traces[runs] = trace_update(
            weights[runs], traces[runs], trace_decay[runs], self.cmac.addresses(x)[runs],
            actions[runs], target[runs], self.config.learning_rate,
            self.config.replacing_traces)

    def move_toward(self, x, actions, target, active):
        """w_k += β [target − CMAC_k(x)] φ_k(x) for the seeds `active` (by level,
        at the schedule's rates, for multiresolution CMACs)."""
        if self.config.multiresolution is None:
            self.cmac.update(x, target, self.config.learning_rate * active, output=actions)
            return
        schedule = self.config.level_schedule()
        rates = np.stack([schedule.rates(int(t), len(self.cmac.levels))
                          for t in self.trials.learn_steps])
        self.cmac.update(x, target, rates * active[:, None], output=actions)

    def clipped(self, x):
        """Whether each seed's x lies outside the CMAC's box, bool (B,)."""
        cmac = self.cmac if self.config.multiresolution is None else self.cmac.levels[0]
        return cmac.count_clipped(x[:, None]) > 0
