"""ASE/ACE (Barto, Sutton & Anderson 1983) on Barto's cart-pole task, batched over seeds.

An associative search element (ASE) chooses the push and an adaptive critic
element (ACE) learns a prediction of failure, both over 162 disjoint boxes of
(x, ẋ, θ, θ̇). With b the box of the state, as in Sutton & Anderson's reference
program (pole.c), each step:

    y = 1 (push +F) with probability 1 / (1 + exp(−w_b)), else 0 (push −F)
    e_b += (1 − λw)(y − ½);   x̄_b += (1 − λv);   p_{t−1} = v_b
    <x', r> = Simulate(x, y);  p_t = v_{b'} (0 after a failure, r = −1 then)
    r̂ = r + γ p_t − p_{t−1}                          the internal reinforcement
    w += α r̂ e;   v += β r̂ x̄
    e *= λw, x̄ *= λv (both to 0 after a failure)

The logistic choice is pole.c's noise (the paper adds Gaussian noise to w_b and
thresholds); α = 1000, β = 0.5, γ = 0.95, λw = 0.9, λv = 0.8 are its constants,
the defaults. The rule is pure functions of arrays (`box_index`,
`push_probability`, `ase_ace_update`); `ASEACE` holds the arrays of B seeds and
steps them in lockstep on a `tasks.cartpole_batch.CartPoleBatch` with Barto's
task (±2.4 m, ±10 N, two actions). Seed s takes its simulator seed and its
action stream from `rl.svic.seed_streams(s)`, the streams SVIC's seed s uses
for its learning trials and its exploration, so that a seed's trials are
bit-identical in any batch and start from SVIC's initial angles. Differences
from pole.c: trials start with θ uniform in ±0.1° (the lab's tasks) instead of
at rest, the arithmetic is float64 instead of float32, and the physics is the
model's (MuJoCo RK4 with friction) unless `integrator="euler"`.

    learner = ASEACE(ASEACEConfig(), seeds=range(64))
    records = learner.run()           # one TrialRecord per trial and seed
    learner.summary()                 # failures before a trial of 100,000 steps
"""

import dataclasses
import math
import typing

import numba
import numpy as np

from rl.svic import seed_streams
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS, CartPoleBatch
from tasks.checks import check_count, check_seeds, is_real

# pole.c's thresholds: a state's box along each axis counts the thresholds at or
# below it (x = 0.8 is in the upper box, θ = 0 in the first box right of upright)
X_THRESHOLDS = (-0.8, 0.8)                                        # m
X_DOT_THRESHOLDS = (-0.5, 0.5)                                    # m/s
THETA_THRESHOLDS = tuple(math.radians(d) for d in (-6.0, -1.0, 0.0, 1.0, 6.0))   # rad
THETA_DOT_THRESHOLDS = (-math.radians(50.0), math.radians(50.0))  # rad/s
NUM_BOXES = 3 * 3 * 6 * 3
_AXES = tuple((np.asarray(thresholds), stride) for thresholds, stride in (
    (X_THRESHOLDS, 1), (X_DOT_THRESHOLDS, 3), (THETA_THRESHOLDS, 9), (THETA_DOT_THRESHOLDS, 54)))
_PUSH, _PULL = 0, 1          # the task's actions for y = 1 (+F) and y = 0 (−F)
_BLOCK = 256                 # action draws fetched from a seed's stream at a time


# -- the rule, as pure functions ------------------------------------------------------


def box_index(x, x_dot, theta, theta_dot):
    """The box of each state, int64 of the inputs' broadcast shape, in [0, 162):
    i_x + 3 i_ẋ + 9 i_θ + 54 i_θ̇ (pole.c's numbering), each i the number of the
    axis's thresholds at or below the value. States past the track or the
    failure angle fall into the outermost boxes (the task ends them)."""
    index = 0
    for value, (thresholds, stride) in zip((x, x_dot, theta, theta_dot), _AXES):
        index = index + stride * thresholds.searchsorted(value, side="right")
    return np.asarray(index, dtype=np.int64)


def observation_boxes(observation):
    """`box_index` of cart-pole observations: `state` (..., 3) = (θ, θ̇, ẋ) and
    `cart_position` (...) = x."""
    state = np.asarray(observation["state"])
    return box_index(observation["cart_position"], state[..., 2], state[..., 0],
                     state[..., 1])


def push_probability(w):
    """P(y = 1) = 1 / (1 + exp(−w)), w clipped to ±50 (pole.c's prob_push_right)."""
    return 1.0 / (1.0 + np.exp(-np.clip(w, -50.0, 50.0)))


class Weights(typing.NamedTuple):
    """The learned arrays of B runs, each (B, 162): action weights w, critic
    weights v, action eligibilities e, critic eligibilities x̄."""

    action: np.ndarray
    critic: np.ndarray
    action_traces: np.ndarray
    critic_traces: np.ndarray


def ase_ace_update(weights, box, y, r_t, discount_t, box_t, failed, *, alpha, beta,
                   action_trace_decay, critic_trace_decay):
    """One step of the rule above for B runs; returns (new `Weights`, r̂ (B,)).

    Args:
      weights: `Weights` before the step (not modified).
      box: b of the state the push was chosen in, int (B,); y: the push, 0 or 1 (B,).
      r_t: the reward (−1 on failure, else 0), (B,).
      discount_t: γ, or 0 after a failure (then p_t = 0), (B,).
      box_t: b' of the state reached (any box where discount_t is 0), int (B,).
      failed: whether the step failed (traces reset to 0), bool (B,).
      alpha, beta: α and β; action_trace_decay, critic_trace_decay: λw and λv.
    """
    new = Weights(*(np.array(array, dtype=float) for array in weights))
    size = len(box)
    rhat = np.zeros(size)
    _update_kernel(*new, np.asarray(box, np.int64), np.asarray(y, dtype=float),
                   np.asarray(r_t, dtype=float), np.asarray(discount_t, dtype=float),
                   np.asarray(box_t, np.int64), np.asarray(failed, bool), np.ones(size, bool),
                   float(alpha), float(beta), float(action_trace_decay),
                   float(critic_trace_decay), rhat)
    return new, rhat


@numba.njit(cache=True)
def _update_kernel(w, v, e, xbar, box, y, r_t, discount_t, box_t, failed, active, alpha, beta,
                   action_trace_decay, critic_trace_decay, rhat):
    """`ase_ace_update` in place, on the runs `active` only: the same float64
    operations in the same order as the rule's array form, so the same bits."""
    for b in range(w.shape[0]):
        if not active[b]:
            continue
        e[b, box[b]] += (1.0 - action_trace_decay) * (y[b] - 0.5)
        xbar[b, box[b]] += 1.0 - critic_trace_decay
        p_tm1 = v[b, box[b]]
        p_t = v[b, box_t[b]] if discount_t[b] > 0 else 0.0
        rhat[b] = r_t[b] + discount_t[b] * p_t - p_tm1
        action_step, critic_step = alpha * rhat[b], beta * rhat[b]
        keep = 0.0 if failed[b] else 1.0
        action_keep, critic_keep = action_trace_decay * keep, critic_trace_decay * keep
        for j in range(w.shape[1]):
            w[b, j] = w[b, j] + action_step * e[b, j]
            v[b, j] = v[b, j] + critic_step * xbar[b, j]
            e[b, j] = e[b, j] * action_keep
            xbar[b, j] = xbar[b, j] * critic_keep


# -- configuration and records --------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ASEACEConfig:
    """ASE/ACE's settings; the defaults are Sutton & Anderson's reference program.

    Attributes:
      action_learning_rate: α, the ASE's rate.
      critic_learning_rate: β, the ACE's rate.
      discount: γ of the ACE's prediction.
      action_trace_decay: λw, the decay of the ASE's eligibilities e.
      critic_trace_decay: λv, the decay of the ACE's eligibilities x̄.
      max_trials: trials per seed at most (pole.c stops after 100 failures).
      balance_steps: steps a trial must last to count as balanced, which ends
        the seed (pole.c's 100,000, 2000 s).
      integrator: the simulator's "rk4" (MuJoCo's) or "euler" (the 1983 explicit
        Euler of the published equations).
    """

    action_learning_rate: float = 1000.0
    critic_learning_rate: float = 0.5
    discount: float = 0.95
    action_trace_decay: float = 0.9
    critic_trace_decay: float = 0.8
    max_trials: int = 100
    balance_steps: int = logic.BARTO_BALANCE_STEPS
    integrator: str = "rk4"

    def __post_init__(self):
        for name, low, high in (("action_learning_rate", 0, math.inf),
                                ("critic_learning_rate", 0, math.inf), ("discount", 0, 1),
                                ("action_trace_decay", 0, 1), ("critic_trace_decay", 0, 1)):
            value = getattr(self, name)
            if not is_real(value):
                raise TypeError(f"{name} must be a real number, got {value!r}")
            if not low <= value <= high or math.isinf(value):
                raise ValueError(f"{name} must lie in [{low}, {high}] and be finite, "
                                 f"got {value!r}")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "max_trials", check_count("max_trials", self.max_trials))
        object.__setattr__(self, "balance_steps",
                           check_count("balance_steps", self.balance_steps))
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")

    def task_kwargs(self) -> dict:
        """`CartPoleBatch` options of Barto's task (`tasks.load("cartpole", "barto")`)
        with trials `balance_steps` long."""
        return {"time_limit": self.balance_steps * logic.CONTROL_TIMESTEP,
                "track_limit": logic.BARTO_TRACK_LIMIT, "force": logic.BARTO_FORCE,
                "num_actions": 2, "integrator": self.integrator}

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class TrialRecord(typing.NamedTuple):
    """One trial of one seed: its number (1, 2, ...), its steps, whether it failed
    and whether it lasted `balance_steps` (balanced)."""

    seed: int
    trial: int
    steps: int
    failed: bool
    balanced: bool

    def as_dict(self) -> dict:
        return self._asdict()


def failures_before(records, seed, steps):
    """Failed trials of `seed` before its first trial of at least `steps` steps, and
    that trial's number (None if none was so long: then all its failures)."""
    own = [r for r in records if r.seed == seed]
    first = next((r for r in own if r.steps >= steps), None)
    before = own if first is None else own[:first.trial - 1]
    return sum(r.failed for r in before), None if first is None else first.trial


# -- the learner ----------------------------------------------------------------------


class ASEACE:
    """B ASE/ACE learners, one per seed, in lockstep on Barto's task.

    Args:
      config: an `ASEACEConfig`.
      seeds: distinct integers >= 0, one learner each.
      nthread: the simulator's physics threads (results do not depend on it).

    Attributes:
      config, seeds: as given.
      weights: the `Weights` (B, 162) now.
      records: every `TrialRecord` so far.
      ticks: lockstep steps so far.
      done: whether every seed has balanced or used up its trials.
    """

    def __init__(self, config=ASEACEConfig(), seeds=(0,), *, nthread=1):
        if not isinstance(config, ASEACEConfig):
            raise TypeError(f"config must be an ASEACEConfig, got {type(config).__name__}")
        self.config = config
        self.seeds = check_seeds(seeds)
        size = len(self.seeds)
        streams = [seed_streams(s) for s in self.seeds]
        self._generators = [s[2] for s in streams]
        self._sim = CartPoleBatch("balance", size, random=[s[0] for s in streams],
                                  nthread=nthread, **config.task_kwargs())
        zeros = np.zeros((size, NUM_BOXES))
        self.weights = Weights(zeros, zeros.copy(), zeros.copy(), zeros.copy())
        self._draws = np.zeros((size, _BLOCK))
        self._runs = np.arange(size)
        self._rhat = np.zeros(size)
        self._cursor = np.full(size, _BLOCK, np.int64)
        self._trial = np.zeros(size, np.int64)
        self._done = np.zeros(size, bool)
        self._box = observation_boxes(self._sim.reset().observation)
        self.records = []
        self.ticks = 0

    @property
    def num_runs(self):
        return len(self.seeds)

    @property
    def done(self):
        return bool(self._done.all())

    def _take_draws(self, active):
        """The next uniform draw of each seed in `active`, from its own stream."""
        for b in np.flatnonzero(active & (self._cursor >= _BLOCK)):
            self._draws[b] = self._generators[b].random(_BLOCK)
            self._cursor[b] = 0
        row = self._draws[self._runs, np.minimum(self._cursor, _BLOCK - 1)]
        self._cursor += active
        return row

    def step(self):
        """One lockstep step of every seed still learning; returns the
        `TrialRecord`s it completed."""
        config = self.config
        active = ~self._done
        draws = self._take_draws(active)
        y = draws < push_probability(self.weights.action[self._runs, self._box])
        step = self._sim.step(np.where(y, _PUSH, _PULL))
        box_next = observation_boxes(step.observation)
        _update_kernel(*self.weights, self._box, y.astype(float), step.reward,
                       config.discount * step.discount, box_next, step.failed, active,
                       config.action_learning_rate, config.critic_learning_rate,
                       config.action_trace_decay, config.critic_trace_decay, self._rhat)
        self._box = np.where(active, box_next, self._box)
        self.ticks += 1
        ended = np.flatnonzero(active & step.last())
        return self._end_trials(ended, step) if ended.size else []

    def _end_trials(self, ids, step):
        """Records trials `ids`; starts the next of each seed or stops it."""
        self._trial[ids] += 1
        records = [TrialRecord(self.seeds[i], int(self._trial[i]), int(step.steps[i]),
                               bool(step.failed[i]), bool(step.truncated[i])) for i in ids]
        self.records.extend(records)
        stop = step.truncated[ids] | (self._trial[ids] >= self.config.max_trials)
        self._done[ids[stop]] = True
        if stop.any():
            self._sim.freeze(ids[stop])
        going = ids[~stop]
        if going.size:
            self._box[going] = observation_boxes(self._sim.reset(going).observation)
        return records

    def train(self):
        """Runs every seed to its end, yielding each `TrialRecord` as it completes."""
        while not self.done:
            yield from self.step()

    def run(self):
        """`train` to the end; returns `records`."""
        for _ in self.train():
            pass
        return self.records

    def summary(self):
        """Per seed: failures before its first trial of `balance_steps` (all of them
        if none), that trial's number or None, and the same for the chapter's
        600 s (30,000 steps)."""
        out = []
        for seed in self.seeds:
            failures, trial = failures_before(self.records, seed, self.config.balance_steps)
            chapter, chapter_trial = failures_before(self.records, seed,
                                                     logic.CHAPTER_BALANCE_STEPS)
            out.append({"seed": seed, "failures": failures, "balanced_trial": trial,
                        "chapter_failures": chapter, "chapter_balanced_trial": chapter_trial})
        return out
