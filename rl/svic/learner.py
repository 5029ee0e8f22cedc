"""The SVIC learner: B seeds, one per run, advancing in lockstep one step a tick (Figure 1-3)."""

import functools
import math

import numpy as np

import tasks
from rl.svic.checkpoint import load_checkpoint, save_checkpoint
from rl.svic.config import SVICConfig
from rl.svic.memory import Dyna, ReplayMemory, ReturnQueue
from rl.svic.policy import GreedyPolicy, cmac_inputs, cmac_weights
from rl.svic.records import LiveState, TrialRecord, summarize
from rl.svic.rules import greedy_probability, select_actions, td_target, trace_step, unfold_actions
from rl.svic.streams import Draws, seed_streams
from tasks.cartpole_batch import CartPoleBatch
from tasks.cartpole_logic import initial_angle
from tasks.checks import check_count, check_seeds
from tasks.environment_batch import EnvironmentBatch

BACKENDS = ("batch", "environments")
_LEARN, _GREEDY, _DONE = 0, 1, 2        # a seed's phase: learning trial, greedy trial, finished


class SVIC:
    """B SVIC learners, one per seed, advancing in lockstep.

    Args:
      config: an `SVICConfig`.
      seeds: the seeds, distinct non-negative integers (B of them).
      backend: "batch" (a `CartPoleBatch` for learning trials and one of B × n
        members for judgement (b)'s n = greedy_starts greedy trials, side by side)
        or "environments" (`tasks.load` environments, 1 + n per seed); trials
        are bit-identical either way. Checkpoints need "batch".
      nthread: the batches' physics threads (0: one per CPU; see
        `CartPoleBatch` for the measured default, 1).
      load: with backend="environments", what builds each member's environment,
        called as `tasks.load("cartpole", task, task_kwargs)` (the default) is:
        a wrapper that records the states, say.

    Attributes:
      config, seeds, backend: as given.
      records: every `TrialRecord` so far, in the order they completed.
      cmac: the CMACs, a `rl.cmac.CMAC` (or `MultiresolutionCMAC`) with B runs
        and 3 outputs, one per action.
      clipped: int64 (B,), learning states so far outside the CMAC's box.
      ticks: lockstep ticks so far; done: whether every seed has finished.

    The class is past 300 lines as it holds the lockstep of both simulators, judgement
    (b)'s trials side by side among them, with the one-step update every option and
    target shares (`_td`); the options' own arrays live in `rl.svic.memory`, the rules
    in `rl.svic.rules`.
    """

    _PHASES = (_LEARN, _GREEDY, _DONE)     # those a checkpoint may hold

    def __init__(self, config=SVICConfig(), seeds=(0,), *, backend="batch", nthread=1,
                 load=None):
        if not isinstance(config, SVICConfig):
            raise TypeError(f"config must be an SVICConfig, got {type(config).__name__}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if load is not None and (backend != "environments" or not callable(load)):
            raise ValueError(f'load must be a callable, with backend="environments", got {load!r}')
        self.config = config
        self.seeds = check_seeds(seeds)
        self.backend = backend
        size, d, n = len(self.seeds), config.num_dims, config.greedy_starts
        streams = [seed_streams(s) for s in self.seeds]
        simulator = _simulators(config, backend, nthread, load)
        self._sim = simulator([s[0] for s in streams])
        # judgement (b)'s n greedy trials of seed i run side by side: members i·n … i·n + n − 1
        self._greedy_sim = simulator([s[1] for s in streams for _ in range(n)])
        self.cmac = config.approximator(size)
        self._traces = np.zeros(self.cmac.weights.shape) if config.trace > 0 else None
        self._exploration = Draws([s[2] for s in streams], 2)
        self._replay = ReplayMemory(config.replay_size, size, d, [s[3] for s in streams])
        self._dyna = Dyna(config, size)
        self._queue = ReturnQueue(config.return_steps, size, d, cut=config.target == "max")
        # each seed's next action (and whether it is greedy); SARSA's k', chosen at x'
        self._next_action = np.zeros(size, np.int64)
        self._next_greedy = np.zeros(size, bool)
        # per seed: phase, counters, the current trial's running measures
        self._phase = np.full(size, _LEARN, np.int64)
        self._trial = np.zeros(size, np.int64)          # learning trials finished
        self._learn_steps = np.zeros(size, np.int64)    # learning steps so far
        self._trial_start = np.ones(size, bool)         # next step starts a trial
        self._peak = np.zeros(size)
        self._pending = np.zeros((size, 5))   # steps, failed, truncated, peak, final
        self._balanced = np.zeros(size, bool)
        self._greedy_balanced = np.zeros(size, bool)
        # per greedy member: its trial's peak speed, whether it ended (or was called
        # off), and its steps, whether it lasted and its final |x|
        self._greedy_peak = np.zeros(size * n)
        self._greedy_ended = np.zeros(size * n, bool)
        self._greedy_outcome = np.zeros((size * n, 3))
        self.clipped = np.zeros(size, np.int64)
        self.records = []
        self.ticks = 0
        first = self._sim.reset()
        self._greedy_sim.freeze(np.arange(size * n))
        self._x, self._flipped = self._state(first.observation)
        self._q = self.cmac.predict(self._x)
        self._greedy_x = np.zeros((size * n, d))
        self._greedy_flipped = np.zeros(size * n, bool)

    @property
    def num_runs(self):
        return len(self.seeds)

    @property
    def done(self):
        """Whether every seed has finished."""
        return bool((self._phase == _DONE).all())

    def _state(self, observation):
        """The CMACs' inputs x, folded with mirror, and where the fold flipped them."""
        return cmac_inputs(self.config, observation)

    def greedy_probabilities(self):
        """ξ_t of each seed now, float64 (B,)."""
        config = self.config
        t = self._learn_steps if config.decay_unit == "steps" else self._trial
        return greedy_probability(config.greedy_probability, config.exploration_decay, t)

    def model(self):
        """Each seed's learned model (Dyna): per action k, the least-squares fit
        x' − x ≈ [x, 1] · A_k over its real transitions so far, A (B, K, d+1, d)."""
        return self._dyna.model()

    def step(self):
        """One lockstep tick: every learning seed takes one SVIC step, every seed in
        a greedy trial one greedy step. Returns the `TrialRecord`s it completed."""
        learning = self._phase == _LEARN
        greedy = self._phase == _GREEDY
        any_learning, any_greedy = bool(learning.any()), bool(greedy.any())
        if any_learning:
            actions, was_greedy = self._actions(learning)
        if any_greedy:
            running = np.repeat(greedy, self.config.greedy_starts) & ~self._greedy_ended
            judged = np.flatnonzero(greedy)
            members = self._members(judged)
            greedy_actions = np.zeros(running.size, np.int64)     # (frozen members': none)
            greedy_actions[members] = np.argmax(
                self.cmac.predict(self._greedy_x[members], runs=judged), axis=-1)
        records = []
        if any_learning:
            learned = self._sim.step(unfold_actions(actions, self._flipped))
            self._learn(learned, actions, was_greedy, learning)
        if any_greedy:
            step = self._greedy_sim.step(unfold_actions(greedy_actions, self._greedy_flipped))
            x, flipped = self._state(step.observation)
            self._greedy_x[running], self._greedy_flipped[running] = x[running], flipped[running]
            speed = np.abs(step.observation["state"][:, 2])
            self._greedy_peak = np.where(running, np.maximum(self._greedy_peak, speed),
                                         self._greedy_peak)
            # (a seed whose judgement ends starts its next trial on the other simulator
            # only now, after both have stepped, so that it waits for the next tick)
            ended = running & step.last()
            if ended.any():
                records += self._end_greedy(np.flatnonzero(ended), step)
        if any_learning:
            ended = learning & learned.last()
            if ended.any():
                records += self._end_learning(np.flatnonzero(ended), learned)
        self.ticks += 1
        return records

    def _actions(self, learning):
        """Figure 1-3's k at x for the seeds `learning`, and whether it is greedy.

        Each seed draws one row of its exploration stream per action, at x; SARSA's
        k' was drawn as x' was reached, before the update that bootstraps from it
        (`_learn`), so for SARSA only a trial's first action is drawn here."""
        sarsa = self.config.target == "sarsa"
        self._choose(learning & self._trial_start if sarsa else learning, self._q,
                     self.greedy_probabilities())
        return self._next_action, self._next_greedy

    def _choose(self, chosen, q, xi):
        """The next action of the seeds `chosen` from CMAC_i = q, under ξ = xi."""
        if chosen.any():
            actions, greedy = select_actions(q, xi, self._exploration.take(chosen))
            self._next_action = np.where(chosen, actions, self._next_action)
            self._next_greedy = np.where(chosen, greedy, self._next_greedy)

    def _next_greedy_probabilities(self):
        """ξ of each seed's next choice, at x' (the on-policy targets' π)."""
        config = self.config
        t = self._learn_steps + 1 if config.decay_unit == "steps" else self._trial
        return greedy_probability(config.greedy_probability, config.exploration_decay, t)

    def _learn(self, step, actions, was_greedy, learning):
        """The updates of the seeds `learning` after their step: Figure 1-3's (with
        traces), or the n-step return's, then replay's and Dyna's, each toward the
        config's target."""
        config = self.config
        x_next, flipped = self._state(step.observation)
        discount = config.discount * step.discount
        next_actions = q_next = None
        if config.target == "sarsa":
            # k' from the CMACs before the update, for the seeds whose trial goes on
            going = learning & ~step.last()
            q_next = self.cmac.predict(x_next)
            self._choose(going, q_next, self._next_greedy_probabilities())
            next_actions = np.where(going, self._next_action, -1)
        if config.return_steps > 1:
            self._queue.push(np.flatnonzero(learning), self._x, actions, step.reward, discount,
                             was_greedy)
            value = functools.partial(td_target, config.target, 0.0, 1.0,
                                      greedy_probability=self._next_greedy_probabilities(),
                                      a_t=next_actions)
            self._queue.update(learning, learning & step.last(), x_next, self.cmac.predict,
                               self._move_toward, value)
            q_next, clipped = self.cmac.predict(x_next), self._clipped(x_next)
        else:
            traces = {}
            if self._traces is not None:
                # Watkins' cut after an exploratory action; SARSA(λ) follows every action
                kept = was_greedy if config.target == "max" else True
                decay = np.where(kept & ~self._trial_start, config.discount * config.trace, 0.0)
                traces = {"traces": self._traces, "trace_decay": decay}
            q_next, clipped = self._td(self._x, actions, step.reward, discount, x_next,
                                       learning, next_actions, q_next, **traces)
        if config.replay_size:
            ids = np.flatnonzero(learning)
            self._replay.remember(ids, self._x, actions, step.reward, discount, x_next)
            if config.planning_updates:
                self._dyna.observe(ids, self._x, actions, x_next)
            self._replay.replay(config.replay_updates, learning, self._td)
            if config.planning_updates:
                self._dyna.plan(self._replay, learning, self._td)
            q_next = self.cmac.predict(x_next)
        self._q[learning] = q_next[learning]
        self._x[learning] = x_next[learning]
        self._flipped[learning] = flipped[learning]
        self.clipped += clipped & learning
        self._learn_steps += learning
        self._trial_start &= ~learning
        speed = np.abs(step.observation["state"][:, 2])
        self._peak = np.where(learning, np.maximum(self._peak, speed), self._peak)

    def _td(self, x, actions, reward, discount, x_next, active, next_actions=None, q_next=None,
            **traces):
        """Figure 1-3's update of the seeds `active`, toward the config's target:
        returns (q', x' clipped). `next_actions`: SARSA's k' (-1 where none);
        `q_next`: CMAC_i(x') before the update where it is known."""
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
                           self._next_greedy_probabilities(), next_actions)
        if traces:
            self._trace_step(x, actions, target, active, **traces)
        else:
            self._move_toward(x, actions, target, active)
        return self.cmac.predict(x_next), self._clipped(x_next)

    def _trace_step(self, x, actions, target, active, traces, trace_decay):
        """Q(λ)'s or SARSA(λ)'s step of the seeds `active` toward `target`: the traces'
        `trace_step` (accumulating as `CMAC.td_update`'s, or replacing), then
        w += β [target − CMAC_k(x)] e."""
        runs = np.flatnonzero(active)
        k = actions[runs]
        addresses = self.cmac.addresses(x)[runs]            # φ_i(x), (B', K, P)
        taken = addresses[np.arange(runs.size), k]          # φ_k(x)
        weights = self.cmac.weights
        error = (target[runs]
                 - weights[runs[:, None], k[:, None], taken].sum(axis=1) * (1.0 / taken.shape[1]))
        stepped = traces[runs]
        trace_step(stepped, trace_decay[runs], addresses, k, self.config.replacing_traces)
        traces[runs] = stepped
        weights[runs] += (self.config.learning_rate * error)[:, None, None] * stepped

    def _move_toward(self, x, actions, target, active):
        """w_k += β [target − CMAC_k(x)] φ_k(x) for the seeds `active` (by level,
        at the schedule's rates, for multiresolution CMACs)."""
        if self.config.multiresolution is None:
            self.cmac.update(x, target, self.config.learning_rate * active, output=actions)
            return
        schedule = self.config.level_schedule()
        rates = np.stack([schedule.rates(int(t), len(self.cmac.levels))
                          for t in self._learn_steps])
        self.cmac.update(x, target, rates * active[:, None], output=actions)

    def _clipped(self, x):
        """Whether each seed's x lies outside the CMAC's box, bool (B,)."""
        cmac = self.cmac if self.config.multiresolution is None else self.cmac.levels[0]
        return cmac.count_clipped(x[:, None]) > 0

    def _end_learning(self, ids, step):
        """Learning trials `ids` ended: record them; go on to a greedy trial or the next."""
        self._trial[ids] += 1
        self._pending[ids, 0] = step.steps[ids]
        self._pending[ids, 1] = step.failed[ids]
        self._pending[ids, 2] = step.truncated[ids]
        self._pending[ids, 3] = self._peak[ids]
        self._pending[ids, 4] = np.abs(step.observation["cart_position"][ids])
        self._balanced[ids] |= step.truncated[ids]
        self._sim.freeze(ids)
        # greedy trials until the first that balances: later ones judge nothing new
        judged = self.config.greedy_trials & ~self._greedy_balanced[ids]
        if judged.any():
            self._start_greedy(ids[judged])
        return self._finish(ids[~judged]) if (~judged).any() else []

    def _members(self, ids):
        """The greedy members of seeds `ids`, int64 (len(ids), n)."""
        n = self.config.greedy_starts
        return ids[:, None] * n + np.arange(n)

    def _start_greedy(self, ids):
        """Judgement (b) of seeds `ids`: n greedy trials side by side, member j of
        seed i from the (j + 1)th next start of its greedy stream (`_end_greedy`
        goes on from after the deciding trial's, as n trials in a row would)."""
        sim = self._greedy_sim
        members = self._members(ids)
        for row in members:
            for previous, member in zip(row[:-1], row[1:]):
                random = sim.member_random(member)
                random.set_state(sim.member_random(previous).get_state())
                initial_angle(random)       # one start on
        members = members.reshape(-1)
        self._greedy_peak[members] = 0.0
        self._greedy_ended[members] = False
        first = sim.reset(members)
        self._greedy_x[members], self._greedy_flipped[members] = self._state(first.observation)
        self._phase[ids] = _GREEDY

    def _end_greedy(self, members, step):
        """Greedy members `members` ended. A seed's judgement is its trials in a row:
        the first that failed decides it (the later ones are called off) once every
        trial before it has lasted, else the last does. The decided seeds' records
        hold the deciding trial's steps and x and the peak speed up to it."""
        n = self.config.greedy_starts
        self._greedy_sim.freeze(members)
        self._greedy_ended[members] = True
        self._greedy_outcome[members] = np.stack(
            [step.steps[members], step.truncated[members],
             np.abs(step.observation["cart_position"][members])], axis=1)
        ids = np.unique(members // n)
        rows = self._members(ids)
        ended = self._greedy_ended[rows]
        failed = ended & (self._greedy_outcome[rows, 1] == 0)
        deciding = np.where(failed.any(axis=1), failed.argmax(axis=1), n - 1)
        up_to = np.arange(n) <= deciding[:, None]
        off = rows[~up_to & ~ended]
        self._greedy_sim.freeze(off)
        self._greedy_ended[off] = True
        decided = (ended | ~up_to).all(axis=1)
        if not decided.any():
            return []
        ids, rows, up_to = ids[decided], rows[decided], up_to[decided]
        last = rows[np.arange(ids.size), deciding[decided]]
        # the greedy stream goes on after the deciding trial's start
        for row, member in zip(rows, last):
            if member != row[0]:
                self._greedy_sim.member_random(row[0]).set_state(
                    self._greedy_sim.member_random(member).get_state())
        steps, lasted, final = self._greedy_outcome[last].T
        peak = np.where(up_to, self._greedy_peak[rows], 0.0).max(axis=1)
        self._greedy_balanced[ids] |= lasted == 1
        return self._finish(ids, np.stack([steps, lasted, peak, final], axis=1))

    def _finish(self, ids, judged=None):
        """Emits the records of trials `ids` (with judgement (b)'s steps, lasted,
        peak speed and final |x| per seed, `judged`); starts their next trial or
        stops them."""
        records = []
        for row, i in enumerate(ids):
            steps, failed, truncated, peak, final = self._pending[i]
            if judged is None:
                greedy = (-1, False, math.nan, math.nan)
            else:
                greedy = (int(judged[row, 0]), bool(judged[row, 1]), float(judged[row, 2]),
                          float(judged[row, 3]))
            record = TrialRecord(self.seeds[i], int(self._trial[i]), int(steps), bool(failed),
                                 bool(truncated), float(peak), float(final), *greedy,
                                 int(self.clipped[i]))
            records.append(record)
        self.records.extend(records)
        balanced = self._balanced[ids] & (self._greedy_balanced[ids]
                                          | (not self.config.greedy_trials))
        stop = (self._trial[ids] >= self.config.max_trials) | (
            balanced & self.config.stop_when_balanced)
        self._phase[ids[stop]] = _DONE
        going = ids[~stop]
        self._phase[going] = _LEARN
        if going.size:
            first = self._sim.reset(going)
            self._x[going], self._flipped[going] = self._state(first.observation)
            self._q[going] = self.cmac.predict(self._x)[going]
            self._peak[going] = 0.0
            self._trial_start[going] = True
            if self._traces is not None:
                self._traces[going] = 0.0
        return records

    def train(self, checkpoint=None, checkpoint_every=1000, on_tick=None):
        """Runs every seed to its end, yielding each `TrialRecord` as it completes.

        Args:
          checkpoint: None, or a path to `save` to every `checkpoint_every` ticks
            and at the end (records included), so a killed run resumes with `load`.
          checkpoint_every: ticks between checkpoints.
          on_tick: None, or called with the learner after every tick (to watch
            a seed with `live_state`); it must not change the learner.
        """
        checkpoint_every = check_count("checkpoint_every", checkpoint_every)
        if on_tick is not None and not callable(on_tick):
            raise TypeError(f"on_tick must be None or callable, got {on_tick!r}")
        while not self.done:
            yield from self.step()
            if on_tick is not None:
                on_tick(self)
            if checkpoint is not None and self.ticks % checkpoint_every == 0:
                self.save(checkpoint)
        if checkpoint is not None:
            self.save(checkpoint)

    def run(self, **train_kwargs):
        """`train` to the end; returns `summary()`."""
        for _ in self.train(**train_kwargs):
            pass
        return self.summary()

    def summary(self):
        """`summarize(records, seeds)`: failures before balancing and more, per seed."""
        return summarize(self.records, self.seeds)

    def live_state(self, run):
        """What seed `seeds[run]` does now, to watch it learn: `LiveState`."""
        phase = self._phase[run]
        trial = int(self._trial[run]) + int(phase == _LEARN)
        if phase != _GREEDY:
            return LiveState(trial, False, *self._sim.member_state(run))
        # the first of its greedy trials still going (or, once they ended, its first)
        row = self._members(np.array([run]))[0]
        going = row[~self._greedy_ended[row]]
        return LiveState(trial, True, *self._greedy_sim.member_state(
            int(going[0]) if going.size else int(row[0])))

    def policy(self, run=0):
        """The greedy policy η(x) = argmax_i CMAC_i(x) of seed `seeds[run]`, as a
        `GreedyPolicy` holding a copy of its weights."""
        run = check_count("run", run, 0)
        if run >= self.num_runs:
            raise ValueError(f"run must lie in [0, {self.num_runs}), got {run}")
        return GreedyPolicy(self.config, cmac_weights(self.cmac)[..., run, :, :])

    def save(self, path):
        """Writes everything the run needs to continue as one `rl.common.io` bundle (no pickle);
        returns the JSON path (`rl.svic.checkpoint.save_checkpoint`)."""
        return save_checkpoint(self, path)

    @classmethod
    def load(cls, path, config=None, seeds=None, nthread=1):
        """Resumes a run that `save` wrote, optionally checking that it is of `config`
        and `seeds` (`rl.svic.checkpoint.load_checkpoint`, which says what it refuses)."""
        return load_checkpoint(cls, path, config=config, seeds=seeds, nthread=nthread)


def _simulators(config, backend, nthread, load):
    """What builds a simulator of one member per seed given, for `backend`."""
    task_kwargs = config.task_kwargs()
    if backend == "batch":
        def simulator(members):
            return CartPoleBatch(config.task, len(members), random=members, nthread=nthread,
                                 integrator=config.integrator, **task_kwargs)
    elif config.integrator != "rk4":
        raise ValueError(f'backend="environments" integrates by RK4 only, got '
                         f'integrator={config.integrator!r}')
    else:
        def simulator(members):
            return EnvironmentBatch(
                (load or tasks.load)("cartpole", config.task, {**task_kwargs, "random": m})
                for m in members)
    return simulator
