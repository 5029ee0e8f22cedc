"""SVIC's settings, `SVICConfig`: the defaults are the chapter's inverted-pendulum experiment,
and where the chapter is silent, `rl.experiments.svic_study`'s."""

import dataclasses
import math

import numpy as np

from rl.cmac import CMAC, CMACConfig
from rl.common.fields import known_fields
from rl.cmac.multiresolution import MultiresolutionCMAC, MultiresolutionConfig, Parallel, Staged
from rl.svic import presets
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS
from tasks.checks import check_count, is_real

NUM_ACTIONS = logic.NUM_ACTIONS
DECAY_UNITS = ("steps", "trials")
MULTIRESOLUTION = (None, "staged", "parallel")
TARGETS = ("max", "sarsa", "expected_sarsa")
SYMMETRIC_TASKS = ("balance", "balance_continuous")     # the goal at x = +1 m is not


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
    rewards are -1 or 0. The options (decay, traces, replay, Dyna, multiresolution,
    on-policy targets) are off, as Figure 1-3 has none; with a constant ξ = 0.85 no
    learning trial lasts 600 s, which only ξ = 1 (88% of seeds) or decay with τ = 100
    steps (75%) achieved.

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
      angle_edges: () for resolution[0] regions of θ evenly spread over the box,
        or their resolution[0] − 1 inner boundaries [rad], increasing, inside
        (lower[0], upper[0]): θ is mapped piecewise-linearly so that the CMAC's
        uniform regions fall between them (`rl.svic.rules.warp_angle`; the
        other partitions are displaced in the mapped θ). Barto et al.'s boxes
        split θ at 0, ±1° and ±6° of ±12°, finest near upright. Needs no Dyna
        (its model and failure rule read θ itself).
      hash_seed: seed of the CMACs' hash functions (shared by all seeds).
      offsets: how the partitions are displaced, "uniform" (the default) or
        "asymmetric" (tiles3's; `rl.cmac.CMACConfig.offsets`).
      initial_value: every storage element's initial weight, so each
        CMAC_i(x) starts there (0: optimistic, as the rewards are -1 or 0).
      collision_free: give every region its own storage element (M becomes
        the number of regions) instead of hashing onto num_storage.
      include_cart_position: the state is (θ, θ̇, ẋ, x) instead of the chapter's.
      mirror: fold the cart-pole's mirror symmetry into the CMACs' input
        (`rl.svic.rules.fold`): a state with θ < 0 is learned and acted on as
        −(θ, θ̇, ẋ, x) with +F ↔ −F, so the policy acts alike from either side.
        A greedy policy learned without it may hold from the starts that lean one
        way only (on the ±2.4 m track, the success of the track preset's kept
        policies from unseen starts follows the sign of θ). Needs a symmetric
        task (balance or balance_continuous) and no Dyna (its model is of
        unfolded transitions).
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
      greedy_starts: n, the greedy trials in a row, each from its own start,
        that must last the time limit for judgement (b) to pass (1: one). A
        greedy policy that holds from one start may fail from the next (on the
        ±2.4 m track, from half of them), so n > 1 keeps learning until the
        greedy policy holds from n starts. Whether a bang-bang policy holds is
        chaotic in the start: moving 20 starts by 1e-7 rad changed the outcome
        of 7 for a kept track policy that held from 62% of its unseen starts.
        Its share of starts is then a probability p, and n starts in a row pass
        it with p^n. The n trials run side by side in one batch, from the seed's
        next n greedy starts, so a judgement takes one trial's ticks; it passes or
        fails, and records, as n trials one after another until one fails would,
        and the next judgement starts after that one's start. Needs greedy_trials.
      exploration_decay: None for constant ξ, else τ of 1 − ξ_t = (1 − ξ) τ/(τ + t).
      decay_unit: what t counts: "steps" (learning steps) or "trials".
      trace: λ of Watkins' Q(λ) (accumulating traces, cut after an exploratory
        action; SARSA(λ) with target "sarsa"); 0 is Figure 1-3's one-step rule.
      replacing_traces: the traces of Q(λ) or SARSA(λ) replace instead of
        accumulating (Singh and Sutton 1996): after k at x, e_i[φ_i(x)] = 0 for
        every action i and e_k[φ_k(x)] = 1 (`rl.svic.rules.trace_step`), so a
        state visited over and over cannot build a trace past 1 and overshoot
        with a large β. Needs trace > 0.
      return_steps: n of Section 4's n-step return with Watkins' cut (1 is
        Figure 1-3's rule): the update of (x_t, k_t) waits n steps and moves
        CMAC_k(x_t) toward G = r_t + γ B_{t+1}, B_j = r_j + γ B_{j+1} after a
        greedy action at x_j and B_j = max_i CMAC_i(x_j) after an exploratory
        one (the cut), B_{t+n} = max_i CMAC_i(x_{t+n}); a trial's end updates
        what it holds at once, a failure bootstrapping nothing. It is the
        forward view of the traces' backward one, so it needs trace = 0.
      target: what CMAC_k(x) moves toward, δ = target − CMAC_k(x), with
        d = γ·discount (0 after a failure) and π the ξ_t-greedy policy:
          "max" (Figure 1-3, off-policy): r + d · max_i CMAC_i(x');
          "sarsa": r + d · CMAC_k'(x'), k' the action the policy then takes at
            x' (chosen, from the seed's exploration stream, before the update;
            where no k' follows, at a trial cut by the time limit, the
            expectation below stands in);
          "expected_sarsa": r + d · Σ_i π(i|x') CMAC_i(x'), with
            π(i|x') = ξ_{t+1} [i greedy]/|argmax ties| + (1 − ξ_{t+1})/K, the
            distribution of Figure 1-3's choice at x'.
        With traces, "sarsa" is SARSA(λ): the traces decay by γλ after every
        action, never cut, as the target follows the behaviour policy;
        "expected_sarsa" refuses traces (its target follows no one action).
        With return_steps, the on-policy targets take the n-step return without
        cuts, B_{t+n} = CMAC_k(x_{t+n}) of the action taken there (SARSA) or its
        expectation under π. Replay and Dyna need a target of (x, k, r, x')
        alone: "max" or "expected_sarsa" (π under the same ξ_{t+1}); "sarsa", whose
        k' is unknown for a remembered or simulated transition, refuses them.
        Multiresolution CMACs take every target (without traces, as always).
        Measured by the chapter's judgement (a learning trial lasts 600 s) at a
        constant ξ = 0.85 within 60 trials, tuning seeds 2000-2015: at the
        defaults no target balanced a seed; at β 0.01, γ 0.999, initial_value
        -0.5, 2 asymmetric partitions of 3×3×1 over ±(12°, 3 rad/s, 3 m/s),
        collision-free, "max" balanced 1 of 16, "sarsa" 5, "expected_sarsa" 1,
        Q(λ = 0.8) 5 and SARSA(λ = 0.8) at least 12 (median 32 failures).
      multiresolution: None (vanilla CMACs), or "staged" or "parallel": each
        action's CMAC is a multiresolution stack of num_levels levels, the
        coarsest at `resolution`, each next one twice as fine, each of
        num_storage elements (`rl.cmac.multiresolution`); staged trains level l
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

    The class is past 300 lines for its fields' documentation above, one entry per
    field with its symbol and source; its checks (`__post_init__`) and the builders of
    the task and the CMAC are short, and belong with the fields they read.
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
    angle_edges: tuple = ()
    hash_seed: int = 0
    offsets: str = "uniform"
    initial_value: float = 0.0
    collision_free: bool = False
    include_cart_position: bool = False
    mirror: bool = False
    task: str = "balance"
    time_limit: float = logic.TIME_LIMIT
    track_limit: float | None = None
    force: float = logic.FORCE
    num_actions: int = NUM_ACTIONS
    integrator: str = "rk4"
    max_trials: int = 100
    stop_when_balanced: bool = True
    greedy_trials: bool = True
    greedy_starts: int = 1
    exploration_decay: float | None = None
    decay_unit: str = "steps"
    trace: float = 0.0
    replacing_traces: bool = False
    return_steps: int = 1
    target: str = "max"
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
                     "greedy_trials", "replacing_traces", "mirror"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        object.__setattr__(self, "max_trials", check_count("max_trials", self.max_trials))
        object.__setattr__(self, "greedy_starts",
                           check_count("greedy_starts", self.greedy_starts, 1, 1000))
        if self.greedy_starts > 1 and not self.greedy_trials:
            raise ValueError("greedy_starts > 1 counts greedy trials: it needs greedy_trials")
        object.__setattr__(self, "return_steps",
                           check_count("return_steps", self.return_steps, 1, 1000))
        if self.replacing_traces and not self.trace > 0:
            raise ValueError("replacing_traces needs traces (trace λ > 0)")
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
        if self.mirror and (self.task not in SYMMETRIC_TASKS or self.planning_updates):
            raise ValueError(f"mirror needs a task unchanged by the mirror, one of "
                             f"{SYMMETRIC_TASKS} (got {self.task!r}), and no Dyna "
                             "(planning_updates 0)")
        if self.replay_size and self.trace > 0:
            raise ValueError("replay (replay_size > 0) needs the one-step rule (trace = 0)")
        if self.target not in TARGETS:
            raise ValueError(f"target must be one of {TARGETS}, got {self.target!r}")
        if self.target == "expected_sarsa" and self.trace > 0:
            raise ValueError("expected SARSA's target averages over the next action, so no "
                             "trace follows it: use target='sarsa' for SARSA(λ), or trace = 0")
        if self.target == "sarsa" and self.replay_size:
            raise ValueError("SARSA's target needs the next action taken, unknown for "
                             "remembered or simulated transitions: replay and Dyna need "
                             "target='max' or 'expected_sarsa'")
        if self.decay_unit not in DECAY_UNITS:
            raise ValueError(f"decay_unit must be one of {DECAY_UNITS}, got {self.decay_unit!r}")
        for name in ("resolution", "lower", "upper", "cart_bounds", "angle_edges"):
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
        self._check_angle_edges()

    def _check_angle_edges(self):
        edges = self.angle_edges
        if not edges:
            return
        if not all(is_real(e) for e in edges):
            raise TypeError(f"angle_edges must be real numbers, got {edges!r}")
        edges = tuple(float(e) for e in edges)
        regions = self.resolution[0]
        if len(edges) != regions - 1:
            raise ValueError(f"angle_edges must hold resolution[0] - 1 = {regions} - 1 inner "
                             f"boundaries of θ's regions, got {len(edges)}")
        bounds = (self.lower[0], *edges, self.upper[0])
        if not all(a < b for a, b in zip(bounds, bounds[1:])):
            raise ValueError(f"angle_edges must increase strictly inside (lower[0], upper[0]) "
                             f"= ({self.lower[0]!r}, {self.upper[0]!r}), got {edges!r}")
        if self.planning_updates:
            raise ValueError("angle_edges needs no Dyna (planning_updates 0): its model and "
                             "failure rule read θ itself, not its mapped regions")
        object.__setattr__(self, "angle_edges", edges)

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
        """The `rl.cmac.multiresolution` schedule of per-level rates, Staged or Parallel."""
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
        """The fields as JSON values, but `target`, `replacing_traces`, `greedy_starts`,
        `mirror` and `angle_edges` at their defaults (Figure 1-3's "max", accumulating
        traces, one greedy trial, no fold, even regions): the JSON of a config of Figure
        1-3's rule (and its checkpoints' metadata) names only the fields that rule uses."""
        data = dataclasses.asdict(self)
        for name in ("resolution", "lower", "upper", "cart_bounds", "angle_edges"):
            data[name] = list(data[name])
        for name, default in (("target", "max"), ("replacing_traces", False),
                              ("greedy_starts", 1), ("mirror", False), ("angle_edges", [])):
            if data[name] == default:
                del data[name]
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "SVICConfig":
        return cls(**known_fields(cls, data))

    @classmethod
    def preset(cls, name: str, **changes) -> "SVICConfig":
        """The tuned settings `name` of `rl.svic.presets` (a task and judgement's,
        with their provenance there), then `changes`: SVICConfig fields on top."""
        unknown = set(presets.preset(name).settings) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"preset {name!r} sets unknown SVICConfig fields {sorted(unknown)}")
        return cls(**{**presets.preset(name).settings, **changes})
