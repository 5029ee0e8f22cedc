"""SVIC's settings, `SVICConfig`: the defaults are the chapter's inverted-pendulum experiment,
and where the chapter is silent, `rl.experiments.svic_study`'s."""

import dataclasses
import math

import numpy as np

from rl.common.fields import known_fields
from rl.svic import approximator as cmacs
from rl.svic import presets
from rl.svic.judgement import check_judgement
from rl.svic.memory import check_memory
from rl.svic.rules import check_exploration, check_target
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS
from tasks.checks import is_real

NUM_ACTIONS = logic.NUM_ACTIONS
_UNIT = ("greedy_probability", "learning_rate", "discount", "trace")     # reals in [0, 1]
_BOOLS = ("collision_free", "include_cart_position", "stop_when_balanced", "greedy_trials",
          "replacing_traces", "mirror")
_TUPLES = ("resolution", "lower", "upper", "cart_bounds", "angle_edges")


@dataclasses.dataclass(frozen=True)
class SVICConfig:
    """SVIC's settings; the defaults are the chapter's inverted-pendulum experiment.

    Where the chapter is silent (the CMAC's layout and box, β, γ) the defaults come
    from `rl.experiments.svic_study`, one setting varied at a time, judged by the
    failures before a greedy trial lasts 600 s. The CMACs start at 0, optimistic
    as the rewards are -1 or 0. The options (decay, traces, replay, Dyna,
    multiresolution, on-policy targets) are off, as Figure 1-3 has none.

    The fields by concern, each group documented beside the code it configures:
      task: the cart-pole task; time_limit: s per trial (the chapter's 600);
        track_limit: None (the chapter's unbounded track) or |x| that fails;
        force: F [N]; num_actions: 3 (+F, -F, none) or 2 (Barto et al.'s ±F),
        one CMAC each; integrator: the batch's "rk4" or "euler" (the 1983
        explicit Euler, `tasks.cartpole_batch`).
      approximator, the CMACs and their inputs: `rl.svic.approximator`.
      exploration, ξ_t: `rl.svic.rules.check_exploration`.
      update, target and traces (β, γ, λ, n): `rl.svic.rules.check_target`.
      memory, replay and Dyna: `rl.svic.memory.check_memory`.
      judgement, when a seed has balanced and stops: `rl.svic.judgement`.
    """

    # ξ (exploration), β and γ (the update): Figure 1-3's numbers
    greedy_probability: float = 0.85
    learning_rate: float = 0.5
    discount: float = 0.99
    # approximator (rl.svic.approximator)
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
    # task
    task: str = "balance"
    time_limit: float = logic.TIME_LIMIT
    track_limit: float | None = None
    force: float = logic.FORCE
    num_actions: int = NUM_ACTIONS
    integrator: str = "rk4"
    # judgement (rl.svic.judgement)
    max_trials: int = 100
    stop_when_balanced: bool = True
    greedy_trials: bool = True
    greedy_starts: int = 1
    # exploration (rl.svic.rules.check_exploration)
    exploration_decay: float | None = None
    decay_unit: str = "steps"
    # target and traces (rl.svic.rules.check_target)
    trace: float = 0.0
    replacing_traces: bool = False
    return_steps: int = 1
    target: str = "max"
    # approximator: multiresolution CMACs (rl.svic.approximator)
    multiresolution: str | None = None
    num_levels: int = 3
    level_steps: int = 20_000
    level_ratio: float = 0.5
    # memory (rl.svic.memory.check_memory)
    replay_size: int = 0
    replay_updates: int = 1
    planning_updates: int = 0

    def __post_init__(self):
        for name in _UNIT:
            value = getattr(self, name)
            if not is_real(value):
                raise TypeError(f"{name} must be a real number, got {value!r}")
            if not 0 <= value <= 1:
                raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in _BOOLS:
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        for name in _TUPLES:
            value = getattr(self, name)
            if not isinstance(value, (tuple, list)):
                raise TypeError(f"{name} must be a tuple, got {value!r}")
            object.__setattr__(self, name, tuple(value))
        # each concern's checks, in this order: a later one reads the fields checked before
        for check in (check_judgement, check_target, check_exploration, check_memory,
                      cmacs.check_approximator, _check_task):
            for name, value in check(self).items():
                object.__setattr__(self, name, value)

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

    def cmac_config(self):
        """The `CMACConfig` of every action's CMAC (`rl.svic.approximator.cmac_config`)."""
        return cmacs.cmac_config(self)

    def multiresolution_config(self):
        """The levels of each action's multiresolution CMAC (`rl.svic.approximator`)."""
        return cmacs.multiresolution_config(self)

    def level_schedule(self):
        """The `rl.cmac.multiresolution` schedule of per-level rates, Staged or Parallel."""
        return cmacs.level_schedule(self)

    def approximator(self, num_runs):
        """Fresh CMACs, one per action: a `CMAC`, or a `MultiresolutionCMAC`."""
        return cmacs.build(self, num_runs)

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


def _check_task(config):
    """Checks the task fields (through `tasks.cartpole_logic.TaskConfig`) and the
    integrator; returns the task's fields as it normalizes them."""
    task = config.task_config()
    if config.integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {config.integrator!r}")
    return {name: getattr(task, name)
            for name in ("time_limit", "track_limit", "force", "num_actions")}
