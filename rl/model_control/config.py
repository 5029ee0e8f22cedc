"""`ModelControlConfig`: the explicit-model controller's settings, the chapter's task by default."""

import dataclasses
import math

import numpy as np

from rl.common.fields import known_fields
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS
from tasks.checks import check_count, is_real

CONTROLLERS = ("lqr", "lookahead")
MAX_SEQUENCES = 4096            # K^n, the lookahead's sequences per state, at most
STATE_NAMES = ("θ", "θ̇", "ẋ", "x")


@dataclasses.dataclass(frozen=True)
class ModelControlConfig:
    """The settings; the task's defaults are the chapter's (±20 N, 3 actions, unbounded, 600 s).

    Attributes:
      controller: how the fitted model is used. "lqr": the action nearest the LQR
        force −K x of the linear model (A, B) the fits give (the sign of the force
        with two actions); "lookahead": exhaustive search over `horizon` actions on
        the per-action fits, stage cost xᵀQx + R u² plus failure_cost for each step
        the model predicts a failure, terminal cost the LQR value xᵀPx.
      horizon: n, the lookahead's steps (K^n <= 4096); 1 is the one-step choice
        argmin_k R u_k² + x'_kᵀ P x'_k. Unused by "lqr".
      ridge: λ > 0 of the fits, (Σ [x,1]ᵀ[x,1] + λI)⁻¹ Σ [x,1]ᵀ(x' − x).
      state_weights: Q's diagonal over (θ, θ̇, ẋ, x) (x's entry only with
        include_cart_position), positive; the default is Bryson's rule, 1/(the
        largest acceptable value)², for 12°, 2 rad/s, 2 m/s and 2.4 m (not tuned).
      action_weight: R, the weight of u² with u the force over F (±1, 0): Bryson's 1.
      failure_cost: the lookahead's cost of a predicted failure.
      warmup_transitions: N, random pushes (the seed's exploration stream) until
        every action has N real transitions; greedy from then on.
      refit_interval: 0 to refit the model, P and K after each trial only (and
        when the warm-up ends); n > 0 to refit after every n-th step of the seed
        as well (its steps counted over all its trials, so that the seeds of a
        batch refit on the same ticks).
      include_cart_position: the model's state is (θ, θ̇, ẋ, x), else (θ, θ̇, ẋ).
      time_limit, track_limit, force, num_actions, integrator: the task, as
        `tasks.cartpole_batch.CartPoleBatch` takes them (balance task).
      max_trials: trials per seed at most.
      stop_when_balanced: a seed stops at its first trial that lasts time_limit.
    """

    controller: str = "lqr"
    horizon: int = 1
    ridge: float = 1e-3
    state_weights: tuple = (1 / math.radians(12.0) ** 2, 0.25, 0.25, 1 / 2.4 ** 2)
    action_weight: float = 1.0
    failure_cost: float = 1000.0
    warmup_transitions: int = 10
    refit_interval: int = 0
    include_cart_position: bool = True
    time_limit: float = logic.TIME_LIMIT
    track_limit: float | None = None
    force: float = logic.FORCE
    num_actions: int = logic.NUM_ACTIONS
    integrator: str = "rk4"
    max_trials: int = 100
    stop_when_balanced: bool = True

    def __post_init__(self):
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {self.controller!r}")
        for name, allow_zero in (("ridge", False), ("action_weight", False),
                                 ("failure_cost", True)):
            value = getattr(self, name)
            if not is_real(value):
                raise TypeError(f"{name} must be a real number, got {value!r}")
            if not (0 <= value < math.inf and (allow_zero or value > 0)):
                bound = ">= 0" if allow_zero else "> 0"
                raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
            object.__setattr__(self, name, float(value))
        weights = self.state_weights
        if not isinstance(weights, (tuple, list)) or len(weights) != 4:
            raise ValueError(f"state_weights must be 4 numbers over {STATE_NAMES}, "
                             f"got {weights!r}")
        if not all(is_real(w) and 0 < w < math.inf for w in weights):
            raise ValueError(f"state_weights must be positive and finite, got {weights!r}")
        object.__setattr__(self, "state_weights", tuple(float(w) for w in weights))
        for name, minimum in (("horizon", 1), ("warmup_transitions", 1),
                              ("refit_interval", 0), ("max_trials", 1)):
            object.__setattr__(self, name, check_count(name, getattr(self, name), minimum))
        for name in ("include_cart_position", "stop_when_balanced"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        task = self.task_config()       # validates time_limit, track_limit, force, num_actions
        for name in ("time_limit", "track_limit", "force", "num_actions"):
            object.__setattr__(self, name, getattr(task, name))
        if self.controller == "lookahead" and self.num_actions ** self.horizon > MAX_SEQUENCES:
            raise ValueError(f"horizon must keep num_actions^horizon <= {MAX_SEQUENCES}, got "
                             f"{self.num_actions}^{self.horizon}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")

    @property
    def num_dims(self):
        """d: 4, (θ, θ̇, ẋ, x), or 3 without the cart position."""
        return 4 if self.include_cart_position else 3

    @property
    def directions(self):
        """u of each action, the force over F: (+1, −1) or (+1, −1, 0)."""
        return np.array(logic.ACTION_DIRECTIONS[:self.num_actions])

    def cost_weights(self):
        """(Q (d, d), R (1, 1)) of the LQR."""
        return (np.diag(self.state_weights[:self.num_dims]),
                np.array([[self.action_weight]]))

    def task_config(self) -> logic.TaskConfig:
        return logic.TaskConfig(time_limit=self.time_limit, track_limit=self.track_limit,
                                force=self.force, num_actions=self.num_actions)

    def task_kwargs(self) -> dict:
        """`CartPoleBatch` options of the task (without `random`)."""
        return {"time_limit": self.time_limit, "track_limit": self.track_limit,
                "force": self.force, "num_actions": self.num_actions,
                "integrator": self.integrator}

    def to_dict(self) -> dict:
        data = dataclasses.asdict(self)
        data["state_weights"] = list(data["state_weights"])
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "ModelControlConfig":
        return cls(**known_fields(cls, data))
