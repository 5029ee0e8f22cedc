"""Stochastic value iteration (SVI, Figure 1-1), batched over independent runs.

Each of B runs holds its own action values W(x, u), its own greedy probability ξ
and its own random stream, and all advance together:

    with probability ξ take u = argmax_u W(x, u) (ties at random), else a random u
    <x', r> = Simulate(x, u)
    W(x, u) += β [r + γ max_v W(x', v) - W(x, u)]
    x = x'

Section 4's options: n-step returns with Watkins' λ_t (0 after an exploratory
action, `trace` after a greedy one), and an exploration schedule that takes 1 - ξ
to zero; both rules live in `rl.tabular.rules`, shared with SVIC. A run's result
depends only on its seed and settings: not on the batch it is in, nor on how its
steps are split between calls.

The inner loop is one compiled kernel (numba, `svi_kernel`) over runs and steps:
each step of a run reads a row of a few actions, too little work for numpy's
per-call overhead to pay off.
"""

import dataclasses
import numbers
import typing

import numba
import numpy as np

from rl.tabular.rules import scheduled_greedy_probability, watkins_backup
from tasks import mdp
from tasks.checks import check_count, is_real

_BLOCK = 1024  # steps of random draws fetched from each run's stream at a time
_DRAWS = 4  # per step: explore?, greedy tie, random action, next state


@dataclasses.dataclass(frozen=True)
class SVIConfig:
    """Settings of SVI; the defaults are the chapter's taxicab experiment.

    Attributes:
      discount: γ.
      learning_rate: β, a constant in (0, 1], or None for β = 1/n(x, u), the
        number of updates of (x, u) so far.
      return_steps: n of the n-step return (1 is Figure 1-1).
      trace: λ after a greedy action in an n-step return (Watkins: 1).
      exploration_decay: None for a constant ξ; else τ of the schedule
        1 - ξ_t = (1 - ξ) τ / (τ + t), which takes exploration to zero.
    """

    discount: float = 0.4
    learning_rate: float | None = 0.1
    return_steps: int = 1
    trace: float = 1.0
    exploration_decay: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "discount", mdp.check_discount(self.discount))
        if self.learning_rate is not None and not (
                is_real(self.learning_rate) and 0 < self.learning_rate <= 1):
            raise ValueError(
                f"learning_rate β must be None (1/n) or in (0, 1], got {self.learning_rate!r}")
        check_count("return_steps", self.return_steps)
        if not (is_real(self.trace) and 0 <= self.trace <= 1):
            raise ValueError(f"trace λ must lie in [0, 1], got {self.trace!r}")
        if self.exploration_decay is not None and not (
                is_real(self.exploration_decay) and 0 < self.exploration_decay < np.inf):
            raise ValueError(
                f"exploration_decay τ must be None or positive, got {self.exploration_decay!r}")


def run_generators(seed, num_runs):
    """One independent Generator per run: `seed` is an int (spawned per run) or B ints."""
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool):
        children = np.random.SeedSequence(int(seed)).spawn(num_runs)
        return [np.random.default_rng(child) for child in children]
    if isinstance(seed, (str, bytes)) or not hasattr(seed, "__len__"):
        raise TypeError(f"seed must be an integer or a sequence of integers, got {seed!r}")
    seeds = list(seed)
    if len(seeds) != num_runs:
        raise ValueError(f"need one seed per run ({num_runs}), got {len(seeds)}")
    if not all(isinstance(s, numbers.Integral) and not isinstance(s, bool) for s in seeds):
        raise ValueError(f"seeds must be integers, got {seeds!r}")
    return [np.random.default_rng(int(s)) for s in seeds]


@dataclasses.dataclass(frozen=True)
class Experience:
    """What B runs did over T consecutive steps, each array (B, T, ...).

    `first_step` is the number of steps taken before the block; `policy[b, t]` is
    run b's greedy policy η after step `first_step + t + 1`.
    """

    first_step: int
    state: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_state: np.ndarray
    policy: np.ndarray


class SVI:
    """B runs of SVI on one finite MDP.

    Args:
      transitions, rewards, available: the MDP, used only as the generative model
        Simulate(x, u).
      greedy_probability: ξ, a scalar or one per run.
      seed: an int (runs get spawned streams) or one int per run.
      num_runs: B; taken from `greedy_probability` or `seed` when those are arrays.
      config: an `SVIConfig`.

    Attributes: `action_values` (B, S, U); `state` (B,); `policy` (B, S), the
    greedy policy η_t with ties to the lowest index; `steps`, iterations so far.
    """

    def __init__(self, transitions, rewards, available=None, *, greedy_probability=0.85,
                 seed=0, num_runs=None, config=SVIConfig()):
        if not isinstance(config, SVIConfig):
            raise TypeError(f"config must be an SVIConfig, got {type(config).__name__}")
        transitions, rewards, available = mdp.validate(transitions, rewards, available)
        # Bounds every return and every W(x, u), so the kernel cannot overflow.
        mdp.check_value_range(rewards, config.discount, available=available)
        if np.asarray(greedy_probability).dtype.kind not in "iuf":
            raise TypeError(f"greedy_probability ξ must be numbers, got {greedy_probability!r}")
        xi = np.asarray(greedy_probability, dtype=np.float64)
        if xi.ndim > 1 or not np.all(np.isfinite(xi) & (xi >= 0) & (xi <= 1)):
            raise ValueError(f"greedy_probability ξ must be a scalar or a 1-D array in [0, 1], "
                             f"got {greedy_probability!r}")
        if num_runs is None:
            num_runs = xi.size if xi.ndim == 1 else (
                len(seed) if hasattr(seed, "__len__") and not isinstance(seed, (str, bytes))
                else 1)
        num_runs = check_count("num_runs", num_runs)
        if xi.size not in (1, num_runs):
            raise ValueError(f"greedy_probability must be a scalar or have {num_runs} entries, "
                             f"got {xi.size}")
        self.config = config
        self._rewards = rewards
        self._available = available
        self._cumulative = mdp.cumulative_transitions(transitions)
        self._xi = np.broadcast_to(xi, (num_runs,)).copy()
        self._generators = run_generators(seed, num_runs)
        num_states, num_actions = available.shape
        self._w = np.zeros((num_runs, num_states, num_actions))
        self._counts = np.zeros(self._w.shape, dtype=np.int64)
        self._policy = np.broadcast_to(
            mdp.greedy_policy(np.zeros((num_states, num_actions)), available),
            (num_runs, num_states)).copy()
        first = np.array([g.random() for g in self._generators])
        self._state = np.minimum((first * num_states).astype(np.int64), num_states - 1)
        self._steps = 0
        self._draws = np.empty((num_runs, _BLOCK, _DRAWS))
        self._cursor = _BLOCK
        n = config.return_steps
        self._history = History(
            np.zeros((num_runs, n), dtype=np.int64), np.zeros((num_runs, n), dtype=np.int64),
            np.zeros((num_runs, n)), np.zeros((num_runs, n), dtype=np.int64),
            np.zeros((num_runs, n)))

    num_runs = property(lambda self: self._w.shape[0])
    steps = property(lambda self: self._steps)
    action_values = property(lambda self: self._w.copy())
    policy = property(lambda self: self._policy.copy())
    state = property(lambda self: self._state.copy())
    greedy_probability = property(lambda self: self._xi.copy())

    def run(self, steps, observers=()):
        """Takes `steps` iterations of every run.

        After each block of steps, calls `observer.observe(experience)` with an
        `Experience` of that block; without observers nothing is recorded.
        Returns self.
        """
        steps = check_count("steps", steps, minimum=0)
        try:
            observers = tuple(observers)
        except TypeError:
            raise TypeError(f"observers must be a sequence of objects with an observe(experience) "
                            f"method, got {observers!r}") from None
        for index, observer in enumerate(observers):
            if not callable(getattr(observer, "observe", None)):
                raise TypeError(f"observers[{index}] must have an observe(experience) method, "
                                f"got {observer!r}")
        while steps > 0:
            if self._cursor == _BLOCK:
                for generator, row in zip(self._generators, self._draws):
                    generator.random(out=row)
                self._cursor = 0
            count = min(steps, _BLOCK - self._cursor)
            block = self._advance(count, record=bool(observers))
            for observer in observers:
                observer.observe(block)
            steps -= count
        return self

    def _advance(self, count, record):
        shape = (self.num_runs, count if record else 0)
        index = np.min_scalar_type(-max(self._w.shape[1:]))
        block = Experience(
            first_step=self._steps,
            state=np.empty(shape, dtype=index), action=np.empty(shape, dtype=index),
            reward=np.empty(shape), next_state=np.empty(shape, dtype=index),
            policy=np.empty(shape + self._policy.shape[1:], dtype=index))
        config = self.config
        decay = config.exploration_decay
        settings = Settings(
            self._xi, -1.0 if decay is None else float(decay), config.discount,
            -1.0 if config.learning_rate is None else config.learning_rate, config.trace)
        svi_kernel(Values(self._w, self._counts, self._policy, self._state),
                   Model(self._cumulative, self._rewards, self._available), settings,
                   self._history,
                   Recording(block.state, block.action, block.reward, block.next_state,
                             block.policy),
                   self._draws, self._cursor, count, self._steps)
        self._cursor += count
        self._steps += count
        return block


class Values(typing.NamedTuple):
    """What each run learns, updated in place by `svi_kernel`: W(x, u) `action_values`
    (B, S, U), the updates of each (x, u) so far `counts` (B, S, U) (for β = 1/n),
    the greedy `policy` η (B, S) and the current `state` (B,)."""

    action_values: np.ndarray
    counts: np.ndarray
    policy: np.ndarray
    state: np.ndarray


class Model(typing.NamedTuple):
    """The generative model Simulate(x, u): the `cumulative` transition probabilities
    (S, U, S), `rewards` R(x, u, x') (S, U, S) and the `available` actions (S, U)."""

    cumulative: np.ndarray
    rewards: np.ndarray
    available: np.ndarray


class Settings(typing.NamedTuple):
    """The kernel's settings: ξ per run `greedy_probability` (B,), τ `decay` (< 0: none),
    γ `discount`, β `learning_rate` (< 0: 1/n(x, u)) and λ `trace`."""

    greedy_probability: np.ndarray
    decay: float
    discount: float
    learning_rate: float
    trace: float


class History(typing.NamedTuple):
    """Each run's last n transitions (x, u, r, x', λ), a ring buffer indexed by step
    mod n, each (B, n)."""

    state: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_state: np.ndarray
    trace: np.ndarray


class Recording(typing.NamedTuple):
    """Where `svi_kernel` writes each step of a block (an `Experience`'s arrays, each
    (B, T, ...)); T = 0 records nothing."""

    state: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_state: np.ndarray
    policy: np.ndarray


@numba.njit(cache=True)
def _masked_max(w, available):
    best = -np.inf
    for u in range(w.size):
        if available[u] and w[u] > best:
            best = w[u]
    return best


@numba.njit(cache=True)
def _first_argmax(w, available):
    best, index = -np.inf, -1
    for u in range(w.size):
        if available[u] and w[u] > best:
            best, index = w[u], u
    return index


@numba.njit(cache=True)
def _pick(mask_values, target, available, draw):
    """The ⌊draw · k⌋-th of the k available actions u with mask_values[u] == target
    (any available action when target is NaN)."""
    count = 0
    for u in range(available.size):
        if available[u] and (target != target or mask_values[u] == target):
            count += 1
    pick = min(int(draw * count), count - 1)
    for u in range(available.size):
        if available[u] and (target != target or mask_values[u] == target):
            if pick == 0:
                return u
            pick -= 1
    return -1


@numba.njit(cache=True)
def svi_kernel(values, model, settings, history, out, draws, cursor, count, first_step):
    """`count` steps of Figure 1-1 for every run, from step `first_step`, in place.

    Args:
      values: `Values`, updated; model: `Model`; settings: `Settings`;
      history: `History`, the runs' ring buffers, updated; out: `Recording`.
      draws: uniform [0, 1) (B, rows, 4) per step: explore?, greedy tie, random
        action, next state; cursor: the first row this block reads.

    Exploration follows `rl.tabular.rules.scheduled_greedy_probability` and the
    n-step return `rl.tabular.rules.watkins_backup` (as `n_step_return`, on the
    ring buffer).
    """
    w, counts, policy, state = values
    cumulative, rewards, available = model
    xi, tau, discount, learning_rate, trace = settings
    hist_state, hist_action, hist_reward, hist_next, hist_trace = history
    num_runs = w.shape[0]
    n = hist_state.shape[1]
    for b in range(num_runs):
        x = state[b]
        slot = first_step % n  # ring-buffer slot of step t, t mod n
        for i in range(count):
            t = first_step + i
            d = draws[b, cursor + i]
            w_x = w[b, x]
            best = _masked_max(w_x, available[x])
            greedy_probability = xi[b] if tau < 0 else scheduled_greedy_probability(xi[b], tau, t)
            if d[0] <= greedy_probability:
                u = _pick(w_x, best, available[x], d[1])
            else:
                u = _pick(w_x, np.nan, available[x], d[2])
            # Simulate(x, u): the first next state whose cumulative probability
            # exceeds the draw (as tasks.mdp.Simulator).
            y = 0
            while cumulative[x, u, y] <= d[3]:
                y += 1
            r = rewards[x, u, y]
            hist_state[b, slot], hist_action[b, slot] = x, u
            hist_reward[b, slot], hist_next[b, slot] = r, y
            # An exploratory pick of a greedy action does not deviate from η.
            hist_trace[b, slot] = trace if w_x[u] == best else 0.0
            if t + 1 >= n:
                # The n-step return of the oldest buffered transition:
                # B_n = V(x_n), B_j = watkins_backup(B_{j+1}), G = r_0 + γ B_1.
                oldest = slot + 1 if slot + 1 < n else 0
                backup = _masked_max(w[b, y], available[y])
                for j in range(n - 1, 0, -1):
                    k = oldest + j if oldest + j < n else oldest + j - n
                    x_j = hist_state[b, k]
                    backup = watkins_backup(_masked_max(w[b, x_j], available[x_j]),
                                            hist_trace[b, k], hist_reward[b, k], discount,
                                            backup)
                target = hist_reward[b, oldest] + discount * backup
                x0, u0 = hist_state[b, oldest], hist_action[b, oldest]
                if learning_rate < 0:
                    counts[b, x0, u0] += 1
                    beta = 1.0 / counts[b, x0, u0]
                else:
                    beta = learning_rate
                w[b, x0, u0] += beta * (target - w[b, x0, u0])
                policy[b, x0] = _first_argmax(w[b, x0], available[x0])
            if out.state.shape[1] > 0:
                out.state[b, i], out.action[b, i], out.reward[b, i] = x, u, r
                out.next_state[b, i] = y
                out.policy[b, i] = policy[b]
            x = y
            slot = slot + 1 if slot + 1 < n else 0
        state[b] = x
