"""Judgement (b) of SVIC's seeds: after a learning trial, greedy trials (ξ = 1, β = 0) on
their own simulator members, n = `SVICConfig.greedy_starts` of them side by side.

The judgement fields of `SVICConfig` and their checks (`check_judgement`):
  max_trials: learning trials per seed at most.
  stop_when_balanced: a seed stops at its first trial balanced by every judgement
    in use: (a) the learning trial lasts the time limit; (b) with greedy_trials
    too, its greedy judgement passes.
  greedy_trials: after each learning trial, greedy trials, until the first
    judgement that passes (later ones judge nothing new).
  greedy_starts: n, the greedy trials in a row, each from its own start, that
    must last the time limit for judgement (b) to pass (1: one). Whether a
    bang-bang policy holds is chaotic in its start, so the share of starts it
    holds from is a probability p, and n starts in a row pass with p^n: n > 1
    keeps learning until the greedy policy holds from n starts. The n trials run
    side by side, from the seed's next n greedy starts, so a judgement takes one
    trial's ticks; it passes or fails, and records, as n trials one after another
    until one fails would, and the next judgement starts after the deciding
    one's start. Needs greedy_trials.
"""

import numpy as np

from rl.svic.approximator import cmac_inputs
from rl.svic.rules import unfold_actions
from tasks.cartpole_logic import initial_angle
from tasks.checks import check_count


def check_judgement(config):
    """Checks `config`'s judgement fields (module docstring); returns max_trials and
    greedy_starts as ints."""
    checked = {"max_trials": check_count("max_trials", config.max_trials),
               "greedy_starts": check_count("greedy_starts", config.greedy_starts, 1, 1000)}
    if checked["greedy_starts"] > 1 and not config.greedy_trials:
        raise ValueError("greedy_starts > 1 counts greedy trials: it needs greedy_trials")
    return checked


class GreedyJudgement:
    """Judgement (b)'s greedy trials of B seeds: seed i's n = greedy_starts trials run
    side by side on members i·n … i·n + n − 1 of one simulator.

    Args:
      config: the `SVICConfig`; num_runs: B; simulator: the B·n members', frozen
        until a judgement starts (each seed's n members seeded from its greedy stream).

    Attributes (what a checkpoint keeps, in `STATE`, beside `simulator`):
      x, flipped: each member's CMAC inputs and whether the mirror folded them,
        (B·n, d) and (B·n,).
      peak: each member's trial's peak |ẋ|; ended: whether it ended (or was called
        off); outcome: its steps, whether it lasted and its final |x|, (B·n, 3).
      balanced: bool (B,), whether a seed's judgement has passed.
    """

    STATE = ("peak", "balanced", "x", "ended", "outcome", "flipped")

    def __init__(self, config, num_runs, simulator):
        size, n = num_runs, config.greedy_starts
        self.config = config
        self.simulator = simulator
        self.balanced = np.zeros(size, bool)
        self.peak = np.zeros(size * n)
        self.ended = np.zeros(size * n, bool)
        self.outcome = np.zeros((size * n, 3))
        self.x = np.zeros((size * n, config.num_dims))
        self.flipped = np.zeros(size * n, bool)
        simulator.freeze(np.arange(size * n))

    def members(self, ids):
        """The greedy members of seeds `ids`, int64 (len(ids), n)."""
        n = self.config.greedy_starts
        return ids[:, None] * n + np.arange(n)

    def start(self, ids):
        """Judgement (b) of seeds `ids`: n greedy trials side by side, member j of
        seed i from the (j + 1)th next start of its greedy stream (`advance` goes on
        from after the deciding trial's, as n trials in a row would)."""
        sim = self.simulator
        members = self.members(ids)
        for row in members:
            for previous, member in zip(row[:-1], row[1:]):
                random = sim.member_random(member)
                random.set_state(sim.member_random(previous).get_state())
                initial_angle(random)       # one start on
        members = members.reshape(-1)
        self.peak[members] = 0.0
        self.ended[members] = False
        first = sim.reset(members)
        self.x[members], self.flipped[members] = cmac_inputs(self.config, first.observation)

    def actions(self, judged, cmac):
        """The greedy actions argmax_i CMAC_i(x) of the members of seeds `judged` still
        running: returns (running, actions), bool and int64 (B·n,) (0 where frozen)."""
        running = np.zeros(self.ended.size, bool)
        members = self.members(judged)
        running[members] = ~self.ended[members]
        actions = np.zeros(running.size, np.int64)
        actions[members] = np.argmax(cmac.predict(self.x[members], runs=judged), axis=-1)
        return running, actions

    def advance(self, running, actions):
        """One greedy step of the members `running` (`actions` chosen on their folded
        inputs, `unfold_actions`). Returns the seeds whose
        judgement it decided, int64 (D,), and their (steps, lasted, peak speed,
        final |x|), (D, 4)."""
        step = self.simulator.step(unfold_actions(actions, self.flipped))
        x, flipped = cmac_inputs(self.config, step.observation)
        self.x[running], self.flipped[running] = x[running], flipped[running]
        speed = np.abs(step.observation["state"][:, 2])
        self.peak = np.where(running, np.maximum(self.peak, speed), self.peak)
        ended = running & step.last()
        if not ended.any():
            return np.zeros(0, np.int64), np.zeros((0, 4))
        return self._end(np.flatnonzero(ended), step)

    def _end(self, members, step):
        """Greedy members `members` ended. A seed's judgement is its trials in a row:
        the first that failed decides it (the later ones are called off) once every
        trial before it has lasted, else the last does. The decided seeds' results
        hold the deciding trial's steps and x and the peak speed up to it."""
        n = self.config.greedy_starts
        sim = self.simulator
        sim.freeze(members)
        self.ended[members] = True
        self.outcome[members] = np.stack(
            [step.steps[members], step.truncated[members],
             np.abs(step.observation["cart_position"][members])], axis=1)
        ids = np.unique(members // n)
        rows = self.members(ids)
        ended = self.ended[rows]
        failed = ended & (self.outcome[rows, 1] == 0)
        deciding = np.where(failed.any(axis=1), failed.argmax(axis=1), n - 1)
        up_to = np.arange(n) <= deciding[:, None]
        off = rows[~up_to & ~ended]
        sim.freeze(off)
        self.ended[off] = True
        decided = (ended | ~up_to).all(axis=1)
        if not decided.any():
            return np.zeros(0, np.int64), np.zeros((0, 4))
        ids, rows, up_to = ids[decided], rows[decided], up_to[decided]
        last = rows[np.arange(ids.size), deciding[decided]]
        # the greedy stream goes on after the deciding trial's start
        for row, member in zip(rows, last):
            if member != row[0]:
                sim.member_random(row[0]).set_state(sim.member_random(member).get_state())
        steps, lasted, final = self.outcome[last].T
        peak = np.where(up_to, self.peak[rows], 0.0).max(axis=1)
        self.balanced[ids] |= lasted == 1
        return ids, np.stack([steps, lasted, peak, final], axis=1)

    def live_member(self, run):
        """The member that shows seed `run`'s judgement: the first of its greedy trials
        still going (or, once they ended, its first)."""
        row = self.members(np.array([run]))[0]
        going = row[~self.ended[row]]
        return int(going[0]) if going.size else int(row[0])
