"""The SVIC learner: B seeds, one per run, advancing in lockstep one step a tick (Figure 1-3)."""

import functools

import numpy as np

import tasks
from rl.svic.approximator import cmac_inputs
from rl.svic.checkpoint import load_checkpoint, save_checkpoint
from rl.svic.config import SVICConfig
from rl.svic.judgement import GreedyJudgement
from rl.svic.memory import Dyna, ReplayMemory, ReturnQueue
from rl.svic.policy import GreedyPolicy, cmac_weights
from rl.svic.records import LiveState, summarize
from rl.svic.rules import select_actions, td_target, unfold_actions
from rl.svic.streams import Draws, seed_streams
from rl.svic.trials import DONE, GREEDY, LEARN, Trials
from rl.svic.update import CMACUpdate
from tasks.cartpole_batch import CartPoleBatch
from tasks.checks import check_count, check_seeds
from tasks.environment_batch import EnvironmentBatch

BACKENDS = ("batch", "environments")


class SVIC:
    """B SVIC learners, one per seed, advancing in lockstep.

    Args:
      config: an `SVICConfig`.
      seeds: the seeds, distinct non-negative integers (B of them).
      backend: "batch" (a `CartPoleBatch` for learning trials and one of B × n
        members for judgement (b)'s n = greedy_starts greedy trials, side by side)
        or "environments" (`tasks.load` environments, 1 + n per seed); trials
        are bit-identical either way. Checkpoints need "batch".
      nthread: the batches' physics threads (0: one per CPU; see `CartPoleBatch`).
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

    The state a checkpoint keeps and restores (`rl.svic.checkpoint`), each part
    naming its arrays in `STATE`: `trials` (`rl.svic.trials.Trials`), `judgement`
    (`rl.svic.judgement.GreedyJudgement`, with its simulator), `simulator` (the
    learning trials'), `exploration` (each seed's `Draws`), `replay`, `dyna` and
    `queue` (`rl.svic.memory`), `traces` (e, (B, K, M), or None without traces),
    and the learner's own `STATE`: each seed's CMAC inputs `x` (B, d), CMAC_i(x)
    `q` (B, K), where the mirror folded x `flipped`, and its next action
    `next_action` and whether it is greedy `next_greedy` (SARSA's k', chosen at x').
    """

    STATE = ("x", "q", "next_action", "next_greedy", "flipped")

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
        self.simulator = simulator([s[0] for s in streams])
        # judgement (b)'s n greedy trials of seed i side by side: members i·n … i·n + n − 1
        self.judgement = GreedyJudgement(config, size,
                                         simulator([s[1] for s in streams for _ in range(n)]))
        self.cmac = config.approximator(size)
        self.traces = np.zeros(self.cmac.weights.shape) if config.trace > 0 else None
        self.exploration = Draws([s[2] for s in streams], 2)
        self.replay = ReplayMemory(config.replay_size, size, d, [s[3] for s in streams])
        self.dyna = Dyna(config, size)
        self.queue = ReturnQueue(config.return_steps, size, d, cut=config.target == "max")
        self.next_action = np.zeros(size, np.int64)
        self.next_greedy = np.zeros(size, bool)
        self.trials = Trials(size)
        self.update = CMACUpdate(config, self.cmac, self.trials)
        self.clipped = np.zeros(size, np.int64)
        self.records = []
        self.ticks = 0
        first = self.simulator.reset()
        self.x, self.flipped = cmac_inputs(config, first.observation)
        self.q = self.cmac.predict(self.x)

    @property
    def num_runs(self):
        return len(self.seeds)

    @property
    def done(self):
        """Whether every seed has finished."""
        return bool((self.trials.phase == DONE).all())

    def greedy_probabilities(self):
        """ξ_t of each seed now, float64 (B,)."""
        return self.trials.greedy_probabilities(self.config)

    def model(self):
        """Each seed's learned model (Dyna): per action k, the least-squares fit
        x' − x ≈ [x, 1] · A_k over its real transitions so far, A (B, K, d+1, d)."""
        return self.dyna.model()

    def step(self):
        """One lockstep tick: every learning seed takes one SVIC step, every seed in
        a greedy trial one greedy step. Returns the `TrialRecord`s it completed."""
        learning = self.trials.phase == LEARN
        greedy = self.trials.phase == GREEDY
        any_learning, any_greedy = bool(learning.any()), bool(greedy.any())
        if any_learning:
            actions, was_greedy = self._actions(learning)
        if any_greedy:      # (from the CMACs before this tick's updates)
            running, greedy_actions = self.judgement.actions(np.flatnonzero(greedy), self.cmac)
        records = []
        if any_learning:
            learned = self.simulator.step(unfold_actions(actions, self.flipped))
            self._learn(learned, actions, was_greedy, learning)
        if any_greedy:
            # (a seed whose judgement ends starts its next trial on the other simulator
            # only now, after both have stepped, so that it waits for the next tick)
            ids, judged = self.judgement.advance(running, greedy_actions)
            if ids.size:
                records += self._finish(ids, judged)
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
        self._choose(learning & self.trials.trial_start if sarsa else learning, self.q,
                     self.greedy_probabilities())
        return self.next_action, self.next_greedy

    def _choose(self, chosen, q, xi):
        """The next action of the seeds `chosen` from CMAC_i = q, under ξ = xi."""
        if chosen.any():
            actions, greedy = select_actions(q, xi, self.exploration.take(chosen))
            self.next_action = np.where(chosen, actions, self.next_action)
            self.next_greedy = np.where(chosen, greedy, self.next_greedy)

    def _learn(self, step, actions, was_greedy, learning):
        """The updates of the seeds `learning` after their step: Figure 1-3's (with
        traces), or the n-step return's, then replay's and Dyna's, each toward the
        config's target."""
        config = self.config
        x_next, flipped = cmac_inputs(config, step.observation)
        discount = config.discount * step.discount
        next_actions = q_next = None
        if config.target == "sarsa":
            # k' from the CMACs before the update, for the seeds whose trial goes on
            going = learning & ~step.last()
            q_next = self.cmac.predict(x_next)
            self._choose(going, q_next, self.trials.greedy_probabilities(config, ahead=True))
            next_actions = np.where(going, self.next_action, -1)
        if config.return_steps > 1:
            self.queue.push(np.flatnonzero(learning), self.x, actions, step.reward, discount,
                            was_greedy)
            xi = self.trials.greedy_probabilities(config, ahead=True)
            value = functools.partial(td_target, config.target, 0.0, 1.0,
                                      greedy_probability=xi, a_t=next_actions)
            self.queue.update(learning, learning & step.last(), x_next, self.cmac.predict,
                              self.update.move_toward, value)
            q_next, clipped = self.cmac.predict(x_next), self.update.clipped(x_next)
        else:
            traces = {}
            if self.traces is not None:
                # Watkins' cut after an exploratory action; SARSA(λ) follows every action
                kept = was_greedy if config.target == "max" else True
                decay = np.where(kept & ~self.trials.trial_start,
                                 config.discount * config.trace, 0.0)
                traces = {"traces": self.traces, "trace_decay": decay}
            q_next, clipped = self.update.td(self.x, actions, step.reward, discount, x_next,
                                             learning, next_actions, q_next, **traces)
        if config.replay_size:
            ids = np.flatnonzero(learning)
            self.replay.remember(ids, self.x, actions, step.reward, discount, x_next)
            if config.planning_updates:
                self.dyna.observe(ids, self.x, actions, x_next)
            self.replay.replay(config.replay_updates, learning, self.update.td)
            if config.planning_updates:
                self.dyna.plan(self.replay, learning, self.update.td)
            q_next = self.cmac.predict(x_next)
        self.q[learning] = q_next[learning]
        self.x[learning] = x_next[learning]
        self.flipped[learning] = flipped[learning]
        self.clipped += clipped & learning
        self.trials.stepped(learning, np.abs(step.observation["state"][:, 2]))

    def _end_learning(self, ids, step):
        """Learning trials `ids` ended: record them; go on to a greedy trial or the next."""
        self.trials.end(ids, step)
        self.simulator.freeze(ids)
        # greedy trials until the first that balances: later ones judge nothing new
        judged = self.config.greedy_trials & ~self.judgement.balanced[ids]
        if judged.any():
            self.judgement.start(ids[judged])
            self.trials.phase[ids[judged]] = GREEDY
        return self._finish(ids[~judged]) if (~judged).any() else []

    def _finish(self, ids, judged=None):
        """Emits the records of trials `ids` (with judgement (b)'s steps, lasted,
        peak speed and final |x| per seed, `judged`); starts their next trial or
        stops them."""
        records = self.trials.records(ids, self.seeds, self.clipped, judged)
        self.records.extend(records)
        config, trials = self.config, self.trials
        balanced = trials.balanced[ids] & (self.judgement.balanced[ids]
                                           | (not config.greedy_trials))
        stop = (trials.trial[ids] >= config.max_trials) | (balanced & config.stop_when_balanced)
        trials.phase[ids[stop]] = DONE
        going = ids[~stop]
        trials.restart(going)
        if going.size:
            first = self.simulator.reset(going)
            self.x[going], self.flipped[going] = cmac_inputs(config, first.observation)
            self.q[going] = self.cmac.predict(self.x)[going]
            if self.traces is not None:
                self.traces[going] = 0.0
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
        phase = self.trials.phase[run]
        trial = int(self.trials.trial[run]) + int(phase == LEARN)
        if phase != GREEDY:
            return LiveState(trial, False, *self.simulator.member_state(run))
        return LiveState(trial, True, *self.judgement.simulator.member_state(
            self.judgement.live_member(run)))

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
