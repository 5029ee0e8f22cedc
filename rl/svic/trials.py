"""Each SVIC seed's trials: its phase, counters and the current learning trial's running
measures, and the `TrialRecord`s they come to."""

import math

import numpy as np

from rl.svic.records import TrialRecord
from rl.svic.rules import greedy_probability

LEARN, GREEDY, DONE = 0, 1, 2       # a seed's phase: learning trial, greedy trial, finished
PHASES = (LEARN, GREEDY, DONE)


class Trials:
    """The trials of B seeds.

    Attributes (what a checkpoint keeps, in `STATE`):
      phase: int64 (B,), each seed's `PHASES` entry.
      trial: learning trials finished; learn_steps: learning steps so far, int64 (B,).
      trial_start: bool (B,), whether the next learning step starts a trial.
      peak: the current learning trial's peak |ẋ| so far, (B,).
      pending: the last learning trial's steps, failed, truncated, peak |ẋ| and
        final |x|, (B, 5), recorded once its judgement (b) is done.
      balanced: bool (B,), whether a learning trial lasted the time limit (judgement a).
    """

    STATE = ("phase", "trial", "learn_steps", "trial_start", "peak", "pending", "balanced")

    def __init__(self, num_runs):
        self.phase = np.full(num_runs, LEARN, np.int64)
        self.trial = np.zeros(num_runs, np.int64)
        self.learn_steps = np.zeros(num_runs, np.int64)
        self.trial_start = np.ones(num_runs, bool)
        self.peak = np.zeros(num_runs)
        self.pending = np.zeros((num_runs, 5))
        self.balanced = np.zeros(num_runs, bool)

    def greedy_probabilities(self, config, ahead=False):
        """ξ_t of each seed's choice at x now, or `ahead` at x' (the on-policy targets'
        π), under `config`'s schedule, float64 (B,)."""
        t = (self.learn_steps + ahead if config.decay_unit == "steps" else self.trial)
        return greedy_probability(config.greedy_probability, config.exploration_decay, t)

    def stepped(self, learning, speed):
        """The seeds `learning` took a learning step, reaching |ẋ| = speed (B,)."""
        self.learn_steps += learning
        self.trial_start &= ~learning
        self.peak = np.where(learning, np.maximum(self.peak, speed), self.peak)

    def end(self, ids, step):
        """The learning trials of seeds `ids` ended with the batch's time step `step`."""
        self.trial[ids] += 1
        self.pending[ids, 0] = step.steps[ids]
        self.pending[ids, 1] = step.failed[ids]
        self.pending[ids, 2] = step.truncated[ids]
        self.pending[ids, 3] = self.peak[ids]
        self.pending[ids, 4] = np.abs(step.observation["cart_position"][ids])
        self.balanced[ids] |= step.truncated[ids]

    def records(self, ids, seeds, clipped, judged=None):
        """The `TrialRecord`s of the last trials of seeds `ids` (`seeds` and `clipped`
        of every seed), with judgement (b)'s steps, lasted, peak speed and final |x|
        per seed of `ids`, `judged` (D, 4), if any."""
        records = []
        for row, i in enumerate(ids):
            steps, failed, truncated, peak, final = self.pending[i]
            if judged is None:
                greedy = (-1, False, math.nan, math.nan)
            else:
                greedy = (int(judged[row, 0]), bool(judged[row, 1]), float(judged[row, 2]),
                          float(judged[row, 3]))
            records.append(TrialRecord(seeds[i], int(self.trial[i]), int(steps), bool(failed),
                                       bool(truncated), float(peak), float(final), *greedy,
                                       int(clipped[i])))
        return records

    def restart(self, ids):
        """Seeds `ids` start a learning trial."""
        self.phase[ids] = LEARN
        self.peak[ids] = 0.0
        self.trial_start[ids] = True
