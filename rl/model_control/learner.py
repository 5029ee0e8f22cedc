"""The explicit-model controller: B seeds, each fitting its own model, advancing in lockstep."""

import math

import numpy as np

from rl.model_control import rules
from rl.model_control.checkpoint import load_checkpoint, save_checkpoint
from rl.model_control.config import ModelControlConfig
from rl.svic.records import TrialRecord, summarize
from rl.svic.streams import Draws, seed_streams
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import CartPoleBatch
from tasks.checks import check_count, check_seeds

LEARN, DONE = 0, 1          # a seed's phase: in a trial, finished


class ModelControl:
    """B explicit-model controllers, one per seed, advancing in lockstep.

    Each step a seed pushes at random (its exploration stream) until every action
    has `warmup_transitions` real transitions, then acts on its fitted model
    (`ModelControlConfig.controller`); every real transition (x, k, x') enters its
    sums, and the fits, P and K are recomputed by the refit rule.

    Args:
      config: a `ModelControlConfig`.
      seeds: the seeds, distinct non-negative integers (B of them).
      nthread: the simulator's physics threads (results do not depend on it).

    Attributes:
      config, seeds: as given.
      records: every `rl.svic.TrialRecord` so far (the greedy fields −1, False,
        NaN, NaN: the learning trial is the only one; clipped 0: there is no box).
      gram, cross: float64 (B, K, d+1, d+1) and (B, K, d+1, d), each seed's sums
        Σ [x,1]ᵀ[x,1] and Σ [x,1]ᵀ(x' − x) per action; counts: int64 (B, K).
      models: W (B, K, d+1, d) of the last fit; value: P (B, d, d); gain: K (B, 1, d).
      fits: int64 (B,), refits so far; unsolved: int64 (B,), refits whose Riccati
        recursion diverged (P and K then stay as they were).
      phase: int64 (B,), each seed's phase (of PHASES: LEARN in a trial, DONE finished);
        trial: int64 (B,), its trials finished; steps: int64 (B,), its steps over all
        its trials; peak: (B,), the current trial's largest |ẋ| so far; x: (B, d), its
        state.
      simulator: the `tasks.cartpole_batch.CartPoleBatch` the B seeds run on (spawn
        key 0 of each seed's `rl.svic.seed_streams`); exploration: the
        `rl.svic.streams.Draws` of their warm-up's random actions (spawn key 2).
      ticks: lockstep ticks so far; done: whether every seed has finished.
    """

    PHASES = (LEARN, DONE)     # the values a seed's phase takes
    # the arrays a checkpoint keeps, each this attribute
    STATE = ("gram", "cross", "counts", "models", "value", "gain", "fits", "unsolved",
             "phase", "trial", "steps", "peak", "x")

    def __init__(self, config=ModelControlConfig(), seeds=(0,), *, nthread=1):
        if not isinstance(config, ModelControlConfig):
            raise TypeError(f"config must be a ModelControlConfig, got {type(config).__name__}")
        self.config = config
        self.seeds = check_seeds(seeds)
        size, d, k = len(self.seeds), config.num_dims, config.num_actions
        streams = [seed_streams(s) for s in self.seeds]
        self.simulator = CartPoleBatch("balance", size, random=[s[0] for s in streams],
                                       nthread=nthread, **config.task_kwargs())
        self.exploration = Draws([s[2] for s in streams], 1)
        self._task = config.task_config()
        self._weights = np.array(config.state_weights[:d])
        self._costs = config.cost_weights()
        self.gram = np.zeros((size, k, d + 1, d + 1))
        self.cross = np.zeros((size, k, d + 1, d))
        self.counts = np.zeros((size, k), np.int64)
        self.models = np.zeros((size, k, d + 1, d))
        self.value = np.zeros((size, d, d))
        self.gain = np.zeros((size, 1, d))
        self.fits = np.zeros(size, np.int64)
        self.unsolved = np.zeros(size, np.int64)
        self.phase = np.full(size, LEARN, np.int64)
        self.trial = np.zeros(size, np.int64)           # trials finished
        self.steps = np.zeros(size, np.int64)           # steps so far, every trial's
        self.peak = np.zeros(size)
        self.records = []
        self.ticks = 0
        self.x = self._state(self.simulator.reset().observation)

    @property
    def num_runs(self):
        return len(self.seeds)

    @property
    def done(self):
        """Whether every seed has finished."""
        return bool((self.phase == DONE).all())

    def _state(self, observation):
        """x = (θ, θ̇, ẋ[, x]) of each member, (B, d)."""
        state = observation["state"]
        if self.config.include_cart_position:
            state = np.concatenate([state, observation["cart_position"][:, None]], axis=1)
        return np.ascontiguousarray(state)

    def _failed(self, states):
        """The task's failure rule at model states (..., d)."""
        position = (states[..., 3] if self.config.include_cart_position
                    else np.zeros(states.shape[:-1]))
        return logic.failed(self._task, np.stack([position, states[..., 0]], axis=-1))

    def greedy_actions(self, x):
        """The controller's action at states x (B, d), each seed on its own model."""
        config = self.config
        if config.controller == "lqr":
            return rules.lqr_actions(self.gain, x, config.directions)
        costs = rules.lookahead_costs(self.models, x, self.value, self._weights,
                                      config.action_weight, config.directions, config.horizon,
                                      self._failed, config.failure_cost)
        return rules.lookahead_actions(costs, config.num_actions)

    def warm(self):
        """Whether each seed has its warm-up's transitions (and acts greedily), (B,)."""
        return self.counts.min(axis=1) >= self.config.warmup_transitions

    def step(self):
        """One lockstep tick: every seed still running takes one step. Returns the
        `TrialRecord`s it completed."""
        config = self.config
        active = self.phase == LEARN
        warm = self.warm()
        draws = self.exploration.take(active & ~warm)[:, 0]
        random = np.minimum((draws * config.num_actions).astype(np.int64),
                            config.num_actions - 1)
        actions = np.where(warm, self.greedy_actions(self.x), random) if warm.any() else random
        step = self.simulator.step(actions)
        x_next = self._state(step.observation)
        ids = np.flatnonzero(active)
        gram, cross = rules.transition_sums(self.x[ids], x_next[ids])
        self.gram[ids, actions[ids]] += gram
        self.cross[ids, actions[ids]] += cross
        self.counts[ids, actions[ids]] += 1
        self.x[ids] = x_next[ids]
        self.steps += active
        speed = np.abs(step.observation["state"][:, 2])
        self.peak = np.where(active, np.maximum(self.peak, speed), self.peak)
        ended = active & step.last()
        due = ended | ~warm
        if config.refit_interval:
            due |= self.steps % config.refit_interval == 0
        due &= active & self.warm()
        if due.any():
            self.refit(due)
        self.ticks += 1
        return self._end_trials(np.flatnonzero(ended), step) if ended.any() else []

    def refit(self, due):
        """Refits the model of the seeds `due` (B,) and solves its Riccati equation."""
        config = self.config
        models = rules.fit_affine(self.gram, self.cross, config.ridge)
        A, B, _ = rules.linear_model(models, config.directions)
        Q, R = self._costs
        value, solved = rules.solve_dare(A, B, Q, R)
        with np.errstate(over="ignore", invalid="ignore"):
            gain = rules.lqr_gain(A, B, value, R)
        self.models[due] = models[due]
        keep = due & solved & np.isfinite(gain).all(axis=(1, 2))
        self.value[keep] = value[keep]
        self.gain[keep] = gain[keep]
        self.fits += due
        self.unsolved += due & ~keep

    def _end_trials(self, ids, step):
        """Records trials `ids`; starts the next of each seed or stops it."""
        self.trial[ids] += 1
        records = [TrialRecord(self.seeds[i], int(self.trial[i]), int(step.steps[i]),
                               bool(step.failed[i]), bool(step.truncated[i]),
                               float(self.peak[i]),
                               float(abs(step.observation["cart_position"][i])),
                               -1, False, math.nan, math.nan, 0) for i in ids]
        self.records.extend(records)
        stop = (self.trial[ids] >= self.config.max_trials) | (
            step.truncated[ids] & self.config.stop_when_balanced)
        self.phase[ids[stop]] = DONE
        if stop.any():
            self.simulator.freeze(ids[stop])
        going = ids[~stop]
        if going.size:
            self.x[going] = self._state(self.simulator.reset(going).observation)
            self.peak[going] = 0.0
        return records

    def train(self, checkpoint=None, checkpoint_every=1000):
        """Runs every seed to its end, yielding each `TrialRecord` as it completes.

        Args:
          checkpoint: None, or a path to `save` to every `checkpoint_every` ticks
            and at the end, so a killed run resumes with `load`.
          checkpoint_every: ticks between checkpoints.
        """
        checkpoint_every = check_count("checkpoint_every", checkpoint_every)
        while not self.done:
            yield from self.step()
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
        """`rl.svic.summarize(records, seeds)`: failures before balancing, per seed."""
        return summarize(self.records, self.seeds)

    def save(self, path):
        """Writes everything the run needs to continue as one `rl.common.io` bundle (no pickle);
        returns the JSON path (`rl.model_control.checkpoint.save_checkpoint`)."""
        return save_checkpoint(self, path)

    @classmethod
    def load(cls, path, config=None, seeds=None, nthread=1):
        """Resumes a run that `save` wrote, optionally checking that it is of `config`
        and `seeds` (`rl.model_control.checkpoint.load_checkpoint`)."""
        return load_checkpoint(cls, path, config=config, seeds=seeds, nthread=nthread)
