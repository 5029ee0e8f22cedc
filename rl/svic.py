"""SVIC (Figure 1-3): stochastic value iteration with one CMAC per action, batched over seeds.

    do forever
      with probability ξ take k = argmax_i CMAC_i(x), else k uniform over the actions
      <x', r> = Simulate(x, k)
      w_k += β [r + γ max_i CMAC_i(x') − CMAC_k(x)] φ_k(x)
      x = x'

Actions are the cart-pole's: 0 impulse left (+F), 1 impulse right (−F), 2 no
impulse; x = (θ, θ̇, ẋ) (and the cart position x with `include_cart_position`).
A failure (discount 0) bootstraps nothing; a trial cut at the time limit
(discount 1) bootstraps as usual. Inputs outside a CMAC's box are clipped to its
edge, so the outermost regions reach to infinity; `SVIC.clipped` counts them.

    learner = SVIC(SVICConfig(), seeds=range(16))
    for record in learner.train():          # one TrialRecord per trial and seed
        write_row(record.as_dict())
    learner.summary()                       # failures before balancing, per seed
    policy = learner.policy(0)              # greedy η of seed 0: observation -> action

The update rule is a pure function of arrays (`svic_td_error`, as rlax's
`q_learning`); `SVIC` holds the arrays and advances B learners in lockstep on
a `tasks.cartpole_batch.CartPoleBatch` (or, with `backend="environments"`, on
one `tasks.load("cartpole", ...)` environment per seed). Each seed has its own
simulator members and its own exploration stream (`seed_streams`), so its trials
are bit-identical on either backend and in any batch. Trials of finished
members are frozen and cost no physics time.

Balance is judged two ways, both recorded: (a) the chapter's, the learning
trial itself lasts the whole time limit (600 s); (b) greedy, after each
learning trial a trial with exploration and learning off, on separate
simulator members, lasts it (`SVICConfig.greedy_trials`).
"""

import dataclasses
import math
import typing

import dm_env
import numpy as np

import tasks
from rl.cmac import CMAC, CMACConfig, _known_fields
from rl.multiresolution import MultiresolutionCMAC, MultiresolutionConfig, Parallel, Staged
from rl.io import load_bundle, save_bundle
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS, BatchTimeStep, CartPoleBatch, MemberState
from tasks.checks import check_count, check_seeds, is_integer, is_real

NUM_ACTIONS = logic.NUM_ACTIONS
DECAY_UNITS = ("steps", "trials")
MULTIRESOLUTION = (None, "staged", "parallel")
BACKENDS = ("batch", "environments")
_BLOCK = 256            # exploration draws fetched from a seed's stream at a time
_LEARN, _GREEDY, _DONE = 0, 1, 2
_FIRST = np.int8(dm_env.StepType.FIRST.value)
_MID = np.int8(dm_env.StepType.MID.value)
_LAST = np.int8(dm_env.StepType.LAST.value)


# -- the rule, as pure functions ------------------------------------------------------


def svic_td_error(q_tm1_k, r_t, discount_t, q_t):
    """δ = r_t + discount_t · max_i q_t[..., i] − q_tm1_k, the bracket of Figure 1-3.

    Args:
      q_tm1_k: CMAC_k(x) of the action k taken, (...).
      r_t: the reward r, (...).
      discount_t: γ times the environment's discount, (...): 0 after a failure.
      q_t: CMAC_i(x') for every action i, (..., K).
    """
    return (np.asarray(r_t, dtype=float) + np.asarray(discount_t, dtype=float)
            * np.max(q_t, axis=-1) - np.asarray(q_tm1_k, dtype=float))


def n_step_return(rewards, discounts, greedy, values, bootstrap, count):
    """Section 4's n-step return with Watkins' cut, of each run's oldest transition.

    With the run's `count` transitions queued oldest first (x_j, k_j, r_j, x_{j+1}):
    B_count = bootstrap, B_j = r_j + discount_j · B_{j+1} if k_j was greedy at x_j
    and B_j = values_j if it was exploratory (the cut), and G = r_0 + discount_0 · B_1.

    Args:
      rewards, discounts: r_j and γ·discount_j, (B, n).
      greedy: whether k_j was a greedy action, bool (B, n) (k_0's is not used).
      values: max_i CMAC_i(x_j), (B, n).
      bootstrap: max_i CMAC_i(x') after the newest transition, (B,).
      count: the transitions queued, int (B,), each in [1, n].

    Returns:
      G, float64 (B,).
    """
    backup = np.asarray(bootstrap, dtype=float)
    for j in range(np.shape(rewards)[1] - 1, 0, -1):
        through = rewards[:, j] + discounts[:, j] * backup
        backup = np.where(j < count, np.where(greedy[:, j], through, values[:, j]), backup)
    return rewards[:, 0] + discounts[:, 0] * backup


def greedy_probability(xi, decay, t):
    """ξ_t: ξ itself without decay, else 1 − ξ_t = (1 − ξ) τ / (τ + t) (τ = `decay`)."""
    t = np.asarray(t, dtype=float)
    if decay is None:
        return np.full(t.shape, float(xi))
    return 1.0 - (1.0 - xi) * decay / (decay + t)


def select_actions(q, xi, draws):
    """Figure 1-3's choice for each run: returns (actions, greedy), int64 and bool (B,).

    With probability ξ (draws[:, 0] ≤ ξ) k = argmax_i q_i, ties broken by
    draws[:, 1]; else k = ⌊draws[:, 1] · K⌋. `greedy` is whether k is an argmax
    (an exploratory pick of a greedy action does not deviate from η).

    Args:
      q: CMAC_i(x), (B, K); xi: ξ, scalar or (B,); draws: uniform [0, 1), (B, 2).
    """
    q = np.asarray(q)
    num_actions = q.shape[1]
    tied = q == q.max(axis=1, keepdims=True)
    count = tied.sum(axis=1)
    pick = np.minimum((draws[:, 1] * count).astype(np.int64), count - 1)
    best = np.argmax(tied & (np.cumsum(tied, axis=1) == (pick + 1)[:, None]), axis=1)
    explore = np.minimum((draws[:, 1] * num_actions).astype(np.int64), num_actions - 1)
    actions = np.where(draws[:, 0] <= xi, best, explore)
    return actions, tied[np.arange(q.shape[0]), actions]


# -- configuration --------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SVICConfig:
    """SVIC's settings; the defaults are the chapter's inverted-pendulum experiment.

    Where the chapter is silent the defaults come from `rl.experiments.svic_study`
    (seeds 1000-1031, never Figure 1-4's; one setting varied at a time; judged by the
    failures before a greedy trial lasts 600 s, within 30 trials). From 4×4×4 regions
    with tiles3's asymmetric offsets (median 24 failures, 62% of seeds balanced) it
    moved to 3×3×3 (19, quartiles 11-21, 91%), then to uniform offsets (9, 5-15,
    100%). Around these, 4 partitions, β = 0.5, γ = 0.99 and the box ±(12°, 2 rad/s,
    3 m/s) stay: their variants came within a few failures (β 0.2: 10, γ 0.9: 9,
    γ 0.999: 10, bounds ×2: 15) or balanced fewer seeds (2 or 8 partitions: 84%,
    4×4×4: 38%, initial weights -1: 41%); the CMACs start at 0, optimistic as the
    rewards are -1 or 0. The options (decay, traces, replay, Dyna, multiresolution)
    are off, as Figure 1-3 has none; with a constant ξ = 0.85 no learning trial lasts
    600 s, which only ξ = 1 (88% of seeds) or decay with τ = 100 steps (75%) achieved.

    Attributes:
      greedy_probability: ξ (the chapter's 0.85: 15% exploration).
      learning_rate: β.
      discount: γ.
      num_storage: M, storage elements per CMAC (the chapter's 64).
      num_partitions: P, offset partitions per CMAC.
      resolution: regions per dimension of one partition, over (θ, θ̇, ẋ[, x]).
      lower, upper: the CMAC's box over (θ [rad], θ̇ [rad/s], ẋ [m/s]); inputs
        outside clip to its edge.
      cart_bounds: the box's (lower, upper) for x [m] with include_cart_position.
      hash_seed: seed of the CMACs' hash functions (shared by all seeds).
      offsets: how the partitions are displaced, "uniform" (the default) or
        "asymmetric" (tiles3's; `rl.cmac.CMACConfig.offsets`).
      initial_value: every storage element's initial weight, so each
        CMAC_i(x) starts there (0: optimistic, as the rewards are -1 or 0).
      collision_free: give every region its own storage element (M becomes
        the number of regions) instead of hashing onto num_storage.
      include_cart_position: the state is (θ, θ̇, ẋ, x) instead of the chapter's.
      task: the cart-pole task; time_limit: s per trial (the chapter's 600);
        track_limit: None (the chapter's unbounded track) or |x| that fails;
        force: F [N]; num_actions: 3 (+F, -F, none) or 2 (Barto et al.'s ±F),
        one CMAC each; integrator: the batch's "rk4" or "euler" (the 1983
        explicit Euler, `tasks.cartpole_batch`).
      max_trials: learning trials per seed at most.
      stop_when_balanced: a seed stops at its first trial balanced by every
        judgement in use (learning; greedy too with greedy_trials).
      greedy_trials: after each learning trial, a greedy trial (ξ = 1, β = 0),
        until the first that lasts the time limit.
      exploration_decay: None for constant ξ, else τ of 1 − ξ_t = (1 − ξ) τ/(τ + t).
      decay_unit: what t counts: "steps" (learning steps) or "trials".
      trace: λ of Watkins' Q(λ) (accumulating traces, cut after an exploratory
        action); 0 is Figure 1-3's one-step rule.
      return_steps: n of Section 4's n-step return with Watkins' cut (1 is
        Figure 1-3's rule): the update of (x_t, k_t) waits n steps and moves
        CMAC_k(x_t) toward G = r_t + γ B_{t+1}, B_j = r_j + γ B_{j+1} after a
        greedy action at x_j and B_j = max_i CMAC_i(x_j) after an exploratory
        one (the cut), B_{t+n} = max_i CMAC_i(x_{t+n}); a trial's end updates
        what it holds at once, a failure bootstrapping nothing. It is the
        forward view of the traces' backward one, so it needs trace = 0.
      multiresolution: None (vanilla CMACs), or "staged" or "parallel": each
        action's CMAC is a multiresolution stack of num_levels levels, the
        coarsest at `resolution`, each next one twice as fine, each of
        num_storage elements (`rl.multiresolution`); staged trains level l
        during learning steps [l·T, (l+1)·T), T = level_steps, at β falling to
        0; parallel trains every level at β·level_ratio^l. No traces then.
      replay_size: 0 (off), or the past transitions (x, k, r, γ·discount, x')
        each seed keeps for experience replay (Lin 1991): after each step,
        replay_updates updates on transitions drawn uniformly from them (the
        seed's own replay stream). Needs trace = 0.
      planning_updates: 0 (off), or Dyna's (Sutton 1990) planning updates after
        each step, on simulated transitions: a remembered state, a random
        action, x' from the seed's learned model (per action, a least-squares
        linear fit of x' − x on (x, 1) over its real transitions, `SVIC.model`)
        and r, discount from the balance task's failure rule at x'. Needs
        replay_size > 0 and the balance task; replay_updates may then be 0.
    """

    greedy_probability: float = 0.85
    learning_rate: float = 0.5
    discount: float = 0.99
    num_storage: int = 64
    num_partitions: int = 4
    resolution: tuple = (3, 3, 3)
    lower: tuple = (-math.radians(12.0), -2.0, -3.0)
    upper: tuple = (math.radians(12.0), 2.0, 3.0)
    cart_bounds: tuple = (-2.4, 2.4)
    hash_seed: int = 0
    offsets: str = "uniform"
    initial_value: float = 0.0
    collision_free: bool = False
    include_cart_position: bool = False
    task: str = "balance"
    time_limit: float = logic.TIME_LIMIT
    track_limit: float | None = None
    force: float = logic.FORCE
    num_actions: int = NUM_ACTIONS
    integrator: str = "rk4"
    max_trials: int = 100
    stop_when_balanced: bool = True
    greedy_trials: bool = True
    exploration_decay: float | None = None
    decay_unit: str = "steps"
    trace: float = 0.0
    return_steps: int = 1
    multiresolution: str | None = None
    num_levels: int = 3
    level_steps: int = 20_000
    level_ratio: float = 0.5
    replay_size: int = 0
    replay_updates: int = 1
    planning_updates: int = 0

    def __post_init__(self):
        for name, low, high in (("greedy_probability", 0, 1), ("learning_rate", 0, 1),
                                ("discount", 0, 1), ("trace", 0, 1)):
            value = getattr(self, name)
            if not is_real(value):
                raise TypeError(f"{name} must be a real number, got {value!r}")
            if not low <= value <= high:
                raise ValueError(f"{name} must lie in [{low}, {high}], got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("collision_free", "include_cart_position", "stop_when_balanced",
                     "greedy_trials"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        object.__setattr__(self, "max_trials", check_count("max_trials", self.max_trials))
        object.__setattr__(self, "return_steps",
                           check_count("return_steps", self.return_steps, 1, 1000))
        if self.return_steps > 1 and self.trace > 0:
            raise ValueError("n-step returns (return_steps > 1) and Q(λ) traces (trace > 0) "
                             "are the forward and backward views of one idea: choose one")
        if not is_real(self.initial_value):
            raise TypeError(f"initial_value must be a real number, got {self.initial_value!r}")
        if not abs(self.initial_value) <= 1e6:
            raise ValueError(f"initial_value must lie in [-1e6, 1e6], got {self.initial_value!r}")
        object.__setattr__(self, "initial_value", float(self.initial_value))
        if self.exploration_decay is not None:
            if not is_real(self.exploration_decay):
                raise TypeError(f"exploration_decay τ must be None or a real number, "
                                f"got {self.exploration_decay!r}")
            if not 0 < self.exploration_decay < math.inf:
                raise ValueError(f"exploration_decay τ must be positive and finite, "
                                 f"got {self.exploration_decay!r}")
            object.__setattr__(self, "exploration_decay", float(self.exploration_decay))
        if self.multiresolution not in MULTIRESOLUTION:
            raise ValueError(f"multiresolution must be one of {MULTIRESOLUTION}, "
                             f"got {self.multiresolution!r}")
        object.__setattr__(self, "num_levels", check_count("num_levels", self.num_levels))
        object.__setattr__(self, "level_steps", check_count("level_steps", self.level_steps))
        Parallel(1.0, self.level_ratio)     # validates level_ratio in (0, 1)
        if self.multiresolution is not None:
            if self.trace > 0 or self.collision_free or self.initial_value:
                raise ValueError("trace λ > 0, collision_free and initial_value need vanilla "
                                 "CMACs (multiresolution=None)")
            self.level_schedule()       # validates learning_rate and level_ratio
        object.__setattr__(self, "replay_size", check_count("replay_size", self.replay_size, 0))
        object.__setattr__(self, "replay_updates",
                           check_count("replay_updates", self.replay_updates, 0))
        object.__setattr__(self, "planning_updates",
                           check_count("planning_updates", self.planning_updates, 0))
        if self.planning_updates and not (self.replay_size and self.task == "balance"):
            raise ValueError("planning_updates (Dyna) needs replay_size > 0 (its memory of "
                             "states) and the balance task (its failure rule)")
        if self.replay_size and self.trace > 0:
            raise ValueError("replay (replay_size > 0) needs the one-step rule (trace = 0)")
        if self.decay_unit not in DECAY_UNITS:
            raise ValueError(f"decay_unit must be one of {DECAY_UNITS}, got {self.decay_unit!r}")
        for name in ("resolution", "lower", "upper", "cart_bounds"):
            value = getattr(self, name)
            if not isinstance(value, (tuple, list)):
                raise TypeError(f"{name} must be a tuple, got {value!r}")
            object.__setattr__(self, name, tuple(value))
        if len(self.cart_bounds) != 2:
            raise ValueError(f"cart_bounds must be (lower, upper), got {self.cart_bounds!r}")
        task = self.task_config()       # validates task, time_limit, track_limit, force
        for name in ("time_limit", "track_limit", "force", "num_actions"):
            object.__setattr__(self, name, getattr(task, name))
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        self.cmac_config()              # validates the CMAC's layout

    @property
    def num_dims(self):
        """d: 3, the chapter's (θ, θ̇, ẋ), or 4 with the cart position."""
        return 4 if self.include_cart_position else 3

    def task_config(self) -> logic.TaskConfig:
        return logic.TaskConfig(task=self.task, time_limit=self.time_limit,
                                track_limit=self.track_limit, force=self.force,
                                num_actions=self.num_actions)

    def task_kwargs(self) -> dict:
        """The task_kwargs of `tasks.load("cartpole", task, ...)` (without `random`)."""
        return {"time_limit": self.time_limit, "track_limit": self.track_limit,
                "force": self.force, "num_actions": self.num_actions}

    def cmac_config(self) -> CMACConfig:
        """The `CMACConfig` of every action's CMAC (hash shared by every seed)."""
        lower, upper = tuple(self.lower), tuple(self.upper)
        if self.include_cart_position:
            lower, upper = lower + self.cart_bounds[:1], upper + self.cart_bounds[1:]
        resolution = self.resolution
        if len(resolution) == 3 and self.include_cart_position:
            raise ValueError("resolution must hold 4 entries (θ, θ̇, ẋ, x) with "
                             f"include_cart_position, got {resolution!r}")
        if len(resolution) != self.num_dims or len(lower) != self.num_dims:
            raise ValueError(
                f"resolution, lower and upper must hold {self.num_dims} entries; got "
                f"{resolution!r}, {self.lower!r}, {self.upper!r}")
        fields = dict(lower=lower, upper=upper, resolution=resolution,
                      num_partitions=self.num_partitions, num_storage=self.num_storage,
                      offsets=self.offsets, hash_seed=self.hash_seed)
        config = CMACConfig(**fields)
        if self.collision_free:
            config = CMACConfig(**{**fields, "num_storage": config.num_regions})
        return config

    def multiresolution_config(self) -> MultiresolutionConfig:
        """The levels of each action's multiresolution CMAC (see `multiresolution`)."""
        base = self.cmac_config()
        levels = []
        for level in range(self.num_levels):
            fields = dict(lower=base.lower, upper=base.upper,
                          resolution=tuple(r * 2**level for r in base.resolution),
                          num_partitions=base.num_partitions, num_storage=self.num_storage,
                          offsets=self.offsets, hash_seed=self.hash_seed + level)
            levels.append(CMACConfig(**fields))
        return MultiresolutionConfig(tuple(levels))

    def level_schedule(self):
        """The `rl.multiresolution` schedule of per-level rates, Staged or Parallel."""
        if self.multiresolution == "staged":
            return Staged(self.level_steps, self.learning_rate)
        return Parallel(self.learning_rate, self.level_ratio)

    def approximator(self, num_runs):
        """Fresh CMACs, one per action: a `CMAC`, or a `MultiresolutionCMAC`."""
        if self.multiresolution is None:
            return CMAC(self.cmac_config(), num_runs=num_runs, num_outputs=self.num_actions,
                        initial_value=self.initial_value)
        return MultiresolutionCMAC(self.multiresolution_config(), num_runs=num_runs,
                                   num_outputs=self.num_actions)

    def to_dict(self) -> dict:
        data = dataclasses.asdict(self)
        for name in ("resolution", "lower", "upper", "cart_bounds"):
            data[name] = list(data[name])
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "SVICConfig":
        return cls(**_known_fields(cls, data))


# -- records --------------------------------------------------------------------------


class TrialRecord(typing.NamedTuple):
    """One learning trial of one seed, and the greedy trial after it.

    Attributes:
      seed: the seed; trial: 1, 2, ... ; steps: its 0.02 s steps.
      failed: it ended in failure; balanced: it lasted the time limit (judgement a).
      peak_speed: max |ẋ| over the trial [m/s]; final_position: |x| at its end [m].
      greedy_steps, greedy_balanced, greedy_peak_speed, greedy_final_position:
        the same of the greedy trial after it (judgement b); -1, False, NaN, NaN
        without one (greedy_trials off, or a greedy trial already balanced).
      clipped: the seed's learning states so far that lay outside the CMAC's box.
    """

    seed: int
    trial: int
    steps: int
    failed: bool
    balanced: bool
    peak_speed: float
    final_position: float
    greedy_steps: int
    greedy_balanced: bool
    greedy_peak_speed: float
    greedy_final_position: float
    clipped: int

    def as_dict(self) -> dict:
        """Plain Python values (NaN as None), one JSON row."""
        return {name: (None if isinstance(value, float) and math.isnan(value) else value)
                for name, value in self._asdict().items()}

    @classmethod
    def from_dict(cls, data):
        return cls(**{name: (math.nan if data[name] is None else data[name])
                      for name in cls._fields})


def summarize(records, seeds):
    """Per seed, what its trials came to: a list of dicts (seed order).

    failures: failed learning trials before the first balanced one (all of them
    if none balanced); balanced_trial: that trial's number, or None; the same
    for the greedy judgement (greedy_failures counts failed learning trials
    before the first balanced greedy trial); peak_speed and final_position of
    the first balanced trial of each judgement.
    """
    out = []
    for seed in seeds:
        own = [r for r in records if r.seed == seed]
        row = {"seed": seed, "trials": len(own)}
        for prefix, balanced, peak, final in (
                ("", "balanced", "peak_speed", "final_position"),
                ("greedy_", "greedy_balanced", "greedy_peak_speed", "greedy_final_position")):
            first = next((r for r in own if getattr(r, balanced)), None)
            before = own if first is None else own[:first.trial - 1]
            row[f"{prefix}failures"] = sum(r.failed for r in before)
            row[f"{prefix}balanced_trial"] = None if first is None else first.trial
            row[f"{prefix}peak_speed"] = None if first is None else getattr(first, peak)
            row[f"{prefix}final_position"] = None if first is None else getattr(first, final)
        out.append(row)
    return out


# -- seeds and simulators ---------------------------------------------------------------


def seed_streams(seed):
    """A seed's independent streams: (learning member's seed, greedy member's seed,
    exploration Generator, replay Generator), from `numpy.random.SeedSequence(seed)`'s
    children."""
    children = [np.random.SeedSequence(seed, spawn_key=(i,)) for i in range(4)]
    return (int(children[0].generate_state(1)[0]), int(children[1].generate_state(1)[0]),
            np.random.default_rng(children[2]), np.random.default_rng(children[3]))


class EnvironmentBatch:
    """dm_env environments behind `CartPoleBatch`'s interface (reset, step, freeze,
    unfreeze, frozen, member_state, batch_size): one `tasks.load("cartpole", ...)` per member."""

    def __init__(self, environments):
        self._envs = list(environments)
        self.batch_size = len(self._envs)
        self._frozen = np.zeros(self.batch_size, bool)
        self._needs_reset = np.ones(self.batch_size, bool)
        self._steps = np.zeros(self.batch_size, np.int64)
        # members never reset (frozen from the start) report FIRST, as CartPoleBatch's
        self._last = [(_FIRST, 0.0, 1.0, {name: spec.generate_value() for name, spec
                                          in env.observation_spec().items()}, False, False)
                      for env in self._envs]

    @property
    def frozen(self):
        return self._frozen.copy()

    def freeze(self, ids):
        self._frozen[np.asarray(ids, dtype=np.int64)] = True

    def unfreeze(self, ids):
        self._frozen[np.asarray(ids, dtype=np.int64)] = False

    def _entry(self, i, step):
        env = self._envs[i]
        failed = bool(step.last() and step.discount == 0.0 and logic.failed(
            env.task.config, env.physics.data.qpos, env.physics.diverged()))
        truncated = bool(step.last() and step.discount == 1.0)
        reward = 0.0 if step.first() else float(step.reward)
        discount = 1.0 if step.first() else float(step.discount)
        self._last[i] = (np.int8(step.step_type.value), reward, discount, step.observation,
                         failed, truncated)
        self._needs_reset[i] = step.last()

    def _gather(self, members):
        entries = [self._last[i] for i in members]
        return BatchTimeStep(
            np.array([e[0] for e in entries], np.int8), np.array([e[1] for e in entries]),
            np.array([e[2] for e in entries]),
            {"state": np.stack([e[3]["state"] for e in entries]),
             "cart_position": np.array([e[3]["cart_position"] for e in entries])},
            np.array([e[4] for e in entries]), np.array([e[5] for e in entries]),
            self._steps[members].copy())

    def reset(self, ids=None):
        members = range(self.batch_size) if ids is None else list(ids)
        for i in members:
            self._entry(i, self._envs[i].reset())
            self._steps[i] = 0
            self._frozen[i] = False
        return self._gather(list(members))

    def member_state(self, i):
        data = self._envs[i].physics.data
        return MemberState(data.qpos.copy(), data.qvel.copy(), float(data.ctrl[0]),
                           int(self._steps[i]))

    def step(self, actions):
        for i in range(self.batch_size):
            if self._frozen[i]:
                continue
            if self._needs_reset[i]:
                self._entry(i, self._envs[i].reset())
                self._steps[i] = 0
            else:
                self._entry(i, self._envs[i].step(int(actions[i])))
                self._steps[i] += 1
        return self._gather(range(self.batch_size))


# -- the learner ----------------------------------------------------------------------


def _take(generators, draws, cursor, mask):
    """The next row of draws (B, n) of each run in `mask`, from its block `draws`
    (B, _BLOCK, n) at `cursor` (B,), refilled from its generator when spent."""
    for b in np.flatnonzero(mask & (cursor >= _BLOCK)):
        generators[b].random(out=draws[b])
        cursor[b] = 0
    row = draws[np.arange(len(generators)), np.minimum(cursor, _BLOCK - 1)]
    cursor += mask
    return row


class SVIC:
    """B SVIC learners, one per seed, advancing in lockstep.

    Args:
      config: an `SVICConfig`.
      seeds: the seeds, distinct non-negative integers (B of them).
      backend: "batch" (a `CartPoleBatch` for learning trials and one for greedy
        trials) or "environments" (two `tasks.load` environments per seed);
        trials are bit-identical either way. Checkpoints need "batch".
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

    Methods: `step()` (one tick, returns the records it completed),
    `train(checkpoint, checkpoint_every)` (yields records to the end), `run()`,
    `summary()`, `policy(run)` (a `GreedyPolicy`), `save(path)` and
    `SVIC.load(path, config, seeds)`, `greedy_probabilities()` (ξ_t), `model()`
    (Dyna's learned model), `live_state(run)` (a seed's cart-pole now).
    """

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
        size = len(self.seeds)
        streams = [seed_streams(s) for s in self.seeds]
        self._generators = [s[2] for s in streams]
        self._replay_generators = [s[3] for s in streams]
        task_kwargs = config.task_kwargs()
        if backend == "batch":
            def simulator(members):
                return CartPoleBatch(config.task, size, random=members, nthread=nthread,
                                     integrator=config.integrator, **task_kwargs)
        elif config.integrator != "rk4":
            raise ValueError(f'backend="environments" integrates by RK4 only, got '
                             f'integrator={config.integrator!r}')
        else:
            def simulator(members):
                return EnvironmentBatch(
                    (load or tasks.load)("cartpole", config.task, {**task_kwargs, "random": m})
                    for m in members)
        self._sim = simulator([s[0] for s in streams])
        self._greedy_sim = simulator([s[1] for s in streams])
        self.cmac = config.approximator(size)
        self._traces = np.zeros(self.cmac.weights.shape) if config.trace > 0 else None
        self._draws = np.zeros((size, _BLOCK, 2))
        self._cursor = np.full(size, _BLOCK, np.int64)
        # per seed: phase, counters, the current trial's running measures
        self._phase = np.full(size, _LEARN, np.int64)
        self._trial = np.zeros(size, np.int64)          # learning trials finished
        self._learn_steps = np.zeros(size, np.int64)    # learning steps so far
        self._trial_start = np.zeros(size, bool)        # next step starts a trial
        self._peak = np.zeros(size)
        self._greedy_peak = np.zeros(size)
        self._pending = np.zeros((size, 5))   # steps, failed, truncated, peak, final
        self._balanced = np.zeros(size, bool)
        self._greedy_balanced = np.zeros(size, bool)
        self.clipped = np.zeros(size, np.int64)
        n, d = config.replay_size, config.num_dims
        self._replay_x, self._replay_next = np.zeros((size, n, d)), np.zeros((size, n, d))
        self._replay_action = np.zeros((size, n), np.int64)
        self._replay_reward, self._replay_discount = np.zeros((size, n)), np.zeros((size, n))
        self._replay_count = np.zeros(size, np.int64)
        self._replay_draws = np.zeros((size, _BLOCK, 2))
        self._model_gram = np.zeros((size, config.num_actions, d + 1, d + 1))
        self._model_cross = np.zeros((size, config.num_actions, d + 1, d))
        self._replay_cursor = np.full(size, _BLOCK, np.int64)
        # the n-step returns' queue of transitions awaiting their update, oldest first
        n = config.return_steps - 1
        self._queue_x = np.zeros((size, n + 1, d))
        self._queue_action = np.zeros((size, n + 1), np.int64)
        self._queue_reward = np.zeros((size, n + 1))
        self._queue_discount = np.zeros((size, n + 1))
        self._queue_greedy = np.zeros((size, n + 1), bool)
        self._queue_count = np.zeros(size, np.int64)
        self.records = []
        self.ticks = 0
        first = self._sim.reset()
        self._greedy_sim.freeze(np.arange(size))
        self._x = self._state(first.observation)
        self._q = self.cmac.predict(self._x)
        self._trial_start[:] = True
        self._greedy_x = np.zeros_like(self._x)

    @property
    def num_runs(self):
        return len(self.seeds)

    @property
    def done(self):
        """Whether every seed has finished."""
        return bool((self._phase == _DONE).all())

    def _state(self, observation):
        state = observation["state"]
        if self.config.include_cart_position:
            state = np.concatenate([state, observation["cart_position"][:, None]], axis=1)
        return np.ascontiguousarray(state)

    def _take_draws(self, mask):
        """The next two uniform draws of each seed in `mask` (B,); others untouched."""
        return _take(self._generators, self._draws, self._cursor, mask)

    def greedy_probabilities(self):
        """ξ_t of each seed now, float64 (B,)."""
        config = self.config
        t = self._learn_steps if config.decay_unit == "steps" else self._trial
        return greedy_probability(config.greedy_probability, config.exploration_decay, t)

    def step(self):
        """One lockstep tick: every learning seed takes one SVIC step, every seed in
        a greedy trial one greedy step. Returns the `TrialRecord`s it completed."""
        config = self.config
        learning = self._phase == _LEARN
        greedy = self._phase == _GREEDY
        actions = np.zeros(self.num_runs, np.int64)
        greedy_actions = np.zeros(self.num_runs, np.int64)
        was_greedy = np.zeros(self.num_runs, bool)
        if learning.any():
            draws = self._take_draws(learning)
            actions, was_greedy = select_actions(self._q, self.greedy_probabilities(), draws)
        if greedy.any():
            greedy_actions = np.argmax(self.cmac.predict(self._greedy_x), axis=1)
        records = []
        if learning.any():
            step = self._sim.step(actions)
            x_next = self._state(step.observation)
            kwargs = {}
            if self._traces is not None:
                decay = np.where(was_greedy & ~self._trial_start,
                                 config.discount * config.trace, 0.0)
                kwargs = {"traces": self._traces, "trace_decay": decay}
            discount = config.discount * step.discount
            if config.return_steps > 1:
                q_next, clipped = self._n_step(actions, was_greedy, step.reward, discount,
                                               x_next, learning, learning & step.last())
            else:
                q_next, clipped = self._td(self._x, actions, step.reward, discount, x_next,
                                           learning, **kwargs)
            if config.replay_size:
                self._remember(learning, actions, step.reward, discount, x_next)
                self._replay(learning)
                if config.planning_updates:
                    self._plan(learning)
                q_next = self.cmac.predict(x_next)
            self._q[learning] = q_next[learning]
            self._x[learning] = x_next[learning]
            self.clipped += clipped & learning
            self._learn_steps += learning
            self._trial_start &= ~learning
            speed = np.abs(step.observation["state"][:, 2])
            self._peak = np.where(learning, np.maximum(self._peak, speed), self._peak)
            learned = step
        if greedy.any():
            step = self._greedy_sim.step(greedy_actions)
            self._greedy_x[greedy] = self._state(step.observation)[greedy]
            speed = np.abs(step.observation["state"][:, 2])
            self._greedy_peak = np.where(greedy, np.maximum(self._greedy_peak, speed),
                                         self._greedy_peak)
            # (a seed whose trial ends starts its next one on the other simulator
            # only now, after both have stepped, so that it waits for the next tick)
            ended = greedy & step.last()
            if ended.any():
                records += self._end_greedy(np.flatnonzero(ended), step)
        if learning.any():
            ended = learning & learned.last()
            if ended.any():
                records += self._end_learning(np.flatnonzero(ended), learned)
        self.ticks += 1
        return records

    def _td(self, x, actions, reward, discount, x_next, active, **traces):
        """Figure 1-3's update of the seeds `active`: returns (q', x' clipped)."""
        if self.config.multiresolution is None:
            _, q_next, clipped = self.cmac.td_update(
                x, actions, reward, discount, x_next, self.config.learning_rate,
                active=active, **traces)
            return q_next, clipped
        # multiresolution: the same step, level by level (rl.multiresolution)
        target = svic_td_error(0.0, reward, discount, self.cmac.predict(x_next))
        self._move_toward(x, actions, target, active)
        return self.cmac.predict(x_next), self._clipped(x_next)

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

    def _n_step(self, actions, was_greedy, reward, discount, x_next, learning, ended):
        """Section 4's n-step returns with Watkins' cut (`SVICConfig.return_steps`):
        queues each learning seed's transition; a seed holding n updates its oldest
        toward the return, and a seed whose trial `ended` all it holds, oldest first.
        Returns (q', x' clipped) as `_td`."""
        ids = np.flatnonzero(learning)
        slot = self._queue_count[ids]
        self._queue_x[ids, slot] = self._x[ids]
        self._queue_action[ids, slot] = actions[ids]
        self._queue_reward[ids, slot] = reward[ids]
        self._queue_discount[ids, slot] = discount[ids]
        self._queue_greedy[ids, slot] = was_greedy[ids]
        self._queue_count[ids] += 1
        due = learning & ((self._queue_count == self.config.return_steps) | ended)
        while due.any():
            self._move_toward(self._queue_x[:, 0], self._queue_action[:, 0],
                              self._n_step_return(x_next), due)
            for queue in (self._queue_x, self._queue_action, self._queue_reward,
                          self._queue_discount, self._queue_greedy):
                queue[due] = np.roll(queue[due], -1, axis=1)
            self._queue_count -= due
            due = ended & (self._queue_count > 0)
        return self.cmac.predict(x_next), self._clipped(x_next)

    def _n_step_return(self, x_next):
        """`n_step_return` of each seed's queue, with the CMACs as they are now."""
        values = np.stack([self.cmac.predict(self._queue_x[:, j]).max(axis=1)
                           for j in range(self.config.return_steps)], axis=1)
        return n_step_return(self._queue_reward, self._queue_discount, self._queue_greedy,
                             values, self.cmac.predict(x_next).max(axis=1), self._queue_count)

    def _remember(self, learning, actions, reward, discount, x_next):
        """Stores each learning seed's transition in its ring buffer of replay_size."""
        ids = np.flatnonzero(learning)
        slot = self._replay_count[ids] % self.config.replay_size
        self._replay_x[ids, slot] = self._x[ids]
        self._replay_next[ids, slot] = x_next[ids]
        self._replay_action[ids, slot] = actions[ids]
        self._replay_reward[ids, slot] = reward[ids]
        self._replay_discount[ids, slot] = discount[ids]
        self._replay_count[ids] += 1
        if self.config.planning_updates:
            features = np.concatenate([self._x[ids], np.ones((ids.size, 1))], axis=1)
            k = actions[ids]
            self._model_gram[ids, k] += features[:, :, None] * features[:, None, :]
            self._model_cross[ids, k] += features[:, :, None] * (x_next[ids] - self._x[ids])[:, None, :]

    def _remembered(self, learning):
        """A slot of each seed's memory drawn uniformly (replay stream), and the
        draw for a random action."""
        draws = _take(self._replay_generators, self._replay_draws, self._replay_cursor,
                      learning)
        filled = np.minimum(self._replay_count, self.config.replay_size)
        slot = np.minimum((draws[:, 0] * filled).astype(np.int64), np.maximum(filled - 1, 0))
        return slot, draws[:, 1]

    def _replay(self, learning):
        """replay_updates updates of each learning seed on remembered transitions."""
        ids = np.arange(self.num_runs)
        for _ in range(self.config.replay_updates):
            slot, _ = self._remembered(learning)
            self._td(self._replay_x[ids, slot], self._replay_action[ids, slot],
                     self._replay_reward[ids, slot], self._replay_discount[ids, slot],
                     self._replay_next[ids, slot], learning)

    def model(self):
        """Each seed's learned model (Dyna): per action k, the least-squares fit
        x' − x ≈ [x, 1] · A_k over its real transitions so far, A (B, K, d+1, d)."""
        ridge = 1e-6 * np.eye(self.config.num_dims + 1)
        return np.linalg.solve(self._model_gram + ridge, self._model_cross)

    def _plan(self, learning):
        """planning_updates Dyna updates of each learning seed: a remembered state x,
        a uniformly random action k, x' from the learned model, and r, discount
        from the balance task's failure rule at x'."""
        config = self.config
        ids = np.arange(self.num_runs)
        model = self.model()
        task = config.task_config()
        for _ in range(config.planning_updates):
            slot, draw = self._remembered(learning)
            x = self._replay_x[ids, slot]
            k = np.minimum((draw * config.num_actions).astype(np.int64), config.num_actions - 1)
            features = np.concatenate([x, np.ones((self.num_runs, 1))], axis=1)
            x_next = x + np.einsum("bi,bij->bj", features, model[ids, k])
            x_next = np.where(np.isfinite(x_next), x_next, x)
            failed = ~(np.abs(x_next[:, 0]) < task.failure_angle)
            if config.include_cart_position and task.track_limit is not None:
                failed |= ~(np.abs(x_next[:, 3]) < task.track_limit)
            self._td(x, k, np.where(failed, logic.FAILURE_REWARD, 0.0),
                     np.where(failed, 0.0, config.discount), x_next, learning)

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
        greedy = ids[judged]
        if greedy.size:
            first = self._greedy_sim.reset(greedy)
            self._greedy_x[greedy] = self._state(first.observation)
            self._greedy_peak[greedy] = 0.0
            self._phase[greedy] = _GREEDY
        return self._finish(ids[~judged], None) if (~judged).any() else []

    def _end_greedy(self, ids, step):
        self._greedy_sim.freeze(ids)
        self._greedy_balanced[ids] |= step.truncated[ids]
        return self._finish(ids, step)

    def _finish(self, ids, greedy_step):
        """Emits the records of trials `ids`; starts their next trial or stops them."""
        records = []
        for i in ids:
            steps, failed, truncated, peak, final = self._pending[i]
            if greedy_step is None:
                greedy = (-1, False, math.nan, math.nan)
            else:
                greedy = (int(greedy_step.steps[i]), bool(greedy_step.truncated[i]),
                          float(self._greedy_peak[i]),
                          float(abs(greedy_step.observation["cart_position"][i])))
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
            self._x[going] = self._state(first.observation)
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
        sim = self._greedy_sim if phase == _GREEDY else self._sim
        trial = int(self._trial[run]) + int(phase == _LEARN)
        return LiveState(trial, bool(phase == _GREEDY), *sim.member_state(run))

    def policy(self, run=0):
        """The greedy policy η(x) = argmax_i CMAC_i(x) of seed `seeds[run]`, as a
        `GreedyPolicy` holding a copy of its weights."""
        run = check_count("run", run, 0)
        if run >= self.num_runs:
            raise ValueError(f"run must lie in [0, {self.num_runs}), got {run}")
        return GreedyPolicy(self.config, _weights(self.cmac)[..., run, :, :])

    # -- checkpoints ------------------------------------------------------------------

    _ARRAYS = ("weights", "draws", "cursor", "phase", "trial", "learn_steps", "trial_start",
               "peak", "greedy_peak", "pending", "balanced", "greedy_balanced", "clipped",
               "x", "q", "greedy_x", "replay_x", "replay_next", "replay_action",
               "replay_reward", "replay_discount", "replay_count", "replay_draws",
               "replay_cursor", "model_gram", "model_cross", "queue_x", "queue_action",
               "queue_reward", "queue_discount", "queue_greedy", "queue_count")

    def _arrays(self):
        arrays = {name: getattr(self, "_" + name) for name in self._ARRAYS
                  if name not in ("weights", "clipped")}
        arrays["weights"] = _weights(self.cmac)
        arrays["hashes"] = _hashes(self.cmac)
        arrays["clipped"] = self.clipped
        if self._traces is not None:
            arrays["traces"] = self._traces
        return arrays

    def save(self, path):
        """Writes everything the run needs to continue (weights, traces, exploration
        streams and draws, both simulators' states, counters, records) as one
        `rl.io.save_bundle`; returns the JSON path. No pickle."""
        if self.backend != "batch":
            raise ValueError('checkpoints need backend="batch"')
        arrays = {name: np.asarray(value) for name, value in self._arrays().items()}
        for prefix, sim in (("sim_", self._sim), ("greedy_sim_", self._greedy_sim)):
            arrays.update({prefix + name: value for name, value in sim.get_state().items()})
        metadata = {"kind": "SVIC", "config": self.config.to_dict(), "seeds": list(self.seeds),
                    "ticks": self.ticks,
                    "generators": [g.bit_generator.state for g in self._generators],
                    "replay_generators": [g.bit_generator.state
                                          for g in self._replay_generators],
                    "records": [r.as_dict() for r in self.records]}
        json_path, _ = save_bundle(path, metadata, arrays)
        return json_path

    @classmethod
    def load(cls, path, config=None, seeds=None, nthread=1):
        """Resumes a run that `save` wrote.

        Args:
          path: the checkpoint.
          config, seeds: if given, the checkpoint must be of this configuration
            and these seeds.
          nthread: the simulators' threads (results do not depend on it).

        Raises:
          ValueError: naming the file for an unreadable or corrupted checkpoint,
            and naming the field for one that does not fit (another config,
            seeds, shapes, dtypes or values).
        """
        metadata, arrays = load_bundle(path)
        if metadata.get("kind") != "SVIC":
            raise ValueError(f"{path}: field 'kind' must be 'SVIC', got {metadata.get('kind')!r}")
        for name in ("config", "seeds", "ticks", "generators", "replay_generators",
                     "records"):
            if name not in metadata:
                raise ValueError(f"{path}: field {name!r} is missing")
        try:
            saved = SVICConfig.from_dict(metadata["config"])
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path}: field 'config' is not an SVICConfig: {error}") from None
        if config is not None and saved != config:
            differ = [f.name for f in dataclasses.fields(SVICConfig)
                      if getattr(saved, f.name) != getattr(config, f.name)]
            raise ValueError(f"{path}: field 'config' differs from this run's in {differ}")
        if seeds is not None and list(metadata["seeds"]) != list(seeds):
            raise ValueError(f"{path}: field 'seeds' is {metadata['seeds']}, this run's {list(seeds)}")
        try:
            learner = cls(saved, metadata["seeds"], nthread=nthread)
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path}: field 'seeds': {error}") from None
        learner._restore(path, metadata, arrays)
        return learner

    def _restore(self, path, metadata, arrays):
        expected = {name: np.asarray(value) for name, value in self._arrays().items()}
        states = {"sim_": self._sim.get_state(), "greedy_sim_": self._greedy_sim.get_state()}
        names = set(expected) | {p + n for p, state in states.items() for n in state}
        if set(arrays) != names:
            wrong = sorted(set(arrays) ^ names)
            raise ValueError(f"{path}: array fields {wrong} are missing or unexpected")
        if not np.array_equal(arrays["hashes"], expected["hashes"]):
            raise ValueError(f"{path}: field 'hashes' differs from the CMACs' hash functions "
                             "that its config gives")
        for name, like in expected.items():
            value = arrays[name]
            if value.shape != like.shape or value.dtype != like.dtype:
                raise ValueError(f"{path}: field {name!r} must be {like.dtype} {like.shape}, "
                                 f"got {value.dtype} {value.shape}")
            if value.dtype.kind == "f" and not np.isfinite(value).all():
                raise ValueError(f"{path}: field {name!r} holds NaN or infinite values")
        if not np.isin(arrays["phase"], (_LEARN, _GREEDY, _DONE)).all():
            raise ValueError(f"{path}: field 'phase' holds unknown phases")
        for name in ("cursor", "replay_cursor"):
            if ((arrays[name] < 0) | (arrays[name] > _BLOCK)).any():
                raise ValueError(f"{path}: field {name!r} must lie in [0, {_BLOCK}]")
        actions = self.config.num_actions
        if ((arrays["replay_action"] < 0) | (arrays["replay_action"] >= actions)).any():
            raise ValueError(f"{path}: field 'replay_action' must lie in [0, {actions})")
        for name in ("generators", "replay_generators"):
            if not isinstance(metadata[name], list) or len(metadata[name]) != self.num_runs:
                raise ValueError(f"{path}: field {name!r} must hold {self.num_runs} states")
        try:
            records = [TrialRecord.from_dict(r) for r in metadata["records"]]
        except (TypeError, KeyError, AttributeError) as error:
            raise ValueError(f"{path}: field 'records' is malformed: {error}") from None
        ticks = metadata["ticks"]
        if not is_integer(ticks) or ticks < 0:
            raise ValueError(f"{path}: field 'ticks' must be an integer >= 0, got {ticks!r}")
        for prefix, sim in (("sim_", self._sim), ("greedy_sim_", self._greedy_sim)):
            try:
                sim.set_state({n: arrays[prefix + n] for n in states[prefix]})
            except ValueError as error:
                raise ValueError(f"{path}: field {prefix!r}...: {error}") from None
        for name, generators in (("generators", self._generators),
                                 ("replay_generators", self._replay_generators)):
            for i, (generator, state) in enumerate(zip(generators, metadata[name])):
                try:
                    generator.bit_generator.state = state
                except (TypeError, ValueError, KeyError) as error:
                    raise ValueError(f"{path}: field {name!r}[{i}]: {error}") from None
        _set_weights(self.cmac, arrays["weights"])
        if self._traces is not None:
            self._traces[...] = arrays["traces"]
        self.clipped = arrays["clipped"].copy()
        for name in self._ARRAYS:
            if name not in ("weights", "clipped"):
                setattr(self, "_" + name, arrays[name].copy())
        self.records = records
        self.ticks = int(ticks)


class LiveState(typing.NamedTuple):
    """A seed's cart-pole now: its learning trial (from 1), whether it is in the
    greedy trial after that one, and its simulator's `MemberState` fields."""

    trial: int
    greedy: bool
    qpos: np.ndarray
    qvel: np.ndarray
    force: float
    steps: int


class GreedyPolicy:
    """The greedy policy η(x) = argmax_i CMAC_i(x) of one trained seed (lowest action
    on ties), as a value: call it on a cart-pole dm_env observation (or time step)
    for the action, so any dm_control loop can run it.

        policy = learner.policy(0)
        timestep = env.reset()
        while not timestep.last():
            timestep = env.step(policy(timestep.observation))
    """

    def __init__(self, config, weights):
        if not isinstance(config, SVICConfig):
            raise TypeError(f"config must be an SVICConfig, got {type(config).__name__}")
        self.config = config
        self._cmac = config.approximator(1)
        _set_weights(self._cmac, np.asarray(weights)[..., None, :, :])

    def action_values(self, observation):
        """CMAC_i(x) for each action, float64 (num_actions,)."""
        if isinstance(observation, dm_env.TimeStep):
            observation = observation.observation
        state = np.asarray(observation["state"], dtype=float).reshape(3)
        if self.config.include_cart_position:
            state = np.append(state, float(observation["cart_position"]))
        return self._cmac.predict(state[None])[0]

    def __call__(self, observation):
        return int(np.argmax(self.action_values(observation)))


def _weights(approximator):
    """The storage of every action's CMAC: (B, K, M), or (L, B, K, M) by level."""
    if isinstance(approximator, CMAC):
        return approximator.weights
    return np.stack([level.weights for level in approximator.levels])


def _set_weights(approximator, weights):
    if isinstance(approximator, CMAC):
        approximator.weights = weights
        return
    if len(weights) != len(approximator.levels):
        raise ValueError(f"weights must hold {len(approximator.levels)} levels, got {len(weights)}")
    for level, value in zip(approximator.levels, weights):
        level.weights = value


def _hashes(approximator):
    """The address tables of every action's CMAC (every level's, concatenated): the
    hash functions a checkpoint's weights were stored under."""
    levels = [approximator] if isinstance(approximator, CMAC) else approximator.levels
    return np.concatenate([level._table.reshape(-1) for level in levels])
