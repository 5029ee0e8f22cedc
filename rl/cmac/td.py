"""TD(0): learning the value function of a fixed policy η (Sutton 1988).

The chapter's rule, the LMS rule with a bootstrapped target:

    V_{t+1}(x(t)) = V_t(x(t)) + β_t ε_t,    ε_t = [r(t+1) + γ V_t(x(t+1))] − V_t(x(t)).

`td_error` is the error as a pure function; `td0_step` applies the rule to any
approximator with `predict(x)` and `update(x, target, learning_rate) -> error`
(a `TabularValues`, an `rl.cmac.CMAC`, an `rl.cmac.multiresolution` stack with its
rates); `learn_values` runs B runs of it on tabular environments with a
generative model `simulate(x, u) -> (x', r)`, such as the taxicab.
"""

import dataclasses

import numpy as np
from tqdm import tqdm

from tasks.checks import check_real_array, is_integer, is_real
from rl.cmac.lms import check_learning_rate, check_targets, sparse_lms


def td_error(v_tm1, r_t, discount_t, v_t):
    """ε_t = r(t+1) + γ V_t(x(t+1)) − V_t(x(t)), elementwise over any batch shape."""
    with np.errstate(over="ignore", invalid="ignore"):   # callers check the result
        return np.asarray(r_t) + np.asarray(discount_t) * np.asarray(v_t) - np.asarray(v_tm1)


class TabularValues:
    """V(x) as a table per run, (B, S): the approximator whose features are one-hot.

    Args:
      num_states: S.
      num_runs: B.
      initial_value: V_0(x) for every state.
    """

    def __init__(self, num_states: int, num_runs: int = 1, initial_value: float = 0.0):
        for name, value in (("num_states", num_states), ("num_runs", num_runs)):
            if not (is_integer(value) and value >= 1):
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        if not is_real(initial_value):
            raise TypeError(f"initial_value must be a real number, got {initial_value!r}")
        if not np.isfinite(initial_value):
            raise ValueError(f"initial_value must be finite, got {initial_value!r}")
        self.num_states = int(num_states)
        self.num_runs = int(num_runs)
        self.values = np.full((self.num_runs, self.num_states), float(initial_value))

    def _states(self, states):
        states = np.asarray(states)
        if states.dtype.kind not in "iu" or states.ndim < 1 or states.shape[0] != self.num_runs:
            raise ValueError(
                f"states must be integers of shape ({self.num_runs}, ...), got "
                f"dtype {states.dtype}, shape {states.shape}"
            )
        if states.size and (states.min() < 0 or states.max() >= self.num_states):
            raise ValueError(f"states must lie in [0, {self.num_states}), got {states}")
        return states

    def predict(self, states) -> np.ndarray:
        """V(x) for integer states (B, ...): float64 (B, ...)."""
        states = self._states(states)
        return np.take_along_axis(self.values, states.reshape(self.num_runs, -1), axis=1).reshape(
            states.shape)

    def update(self, states, target, learning_rate) -> np.ndarray:
        """V(x) += β (target − V(x)) for one state per run (B,); returns the error."""
        states = self._states(states)
        if states.shape != (self.num_runs,):
            raise ValueError(f"states must have shape ({self.num_runs},), got {states.shape}")
        with np.errstate(over="ignore", invalid="ignore"):   # sparse_lms refuses overflow
            error = check_targets(target, self.num_runs) - self.predict(states)
        sparse_lms(self.values, states[:, None], error,
                   check_learning_rate(learning_rate, self.num_runs), out=self.values)
        return error


def td0_step(approximator, x_tm1, r_t, discount, x_t, learning_rate) -> np.ndarray:
    """One TD(0) step per run on `approximator`; returns ε_t (B,).

    ε_t is `td_error` on the values before the step; the approximator moves
    toward V_t(x(t)) + ε_t = r(t+1) + γ V_t(x(t+1)).
    """
    value = approximator.predict(x_tm1)
    error = td_error(value, check_real_array("r_t", r_t),
                     check_real_array("discount", discount), approximator.predict(x_t))
    with np.errstate(over="ignore", invalid="ignore"):
        target = value + error
    if not (np.isfinite(error).all() and np.isfinite(target).all()):
        raise ValueError("the TD target r + γ V(x') or its error overflows the floats "
                         "(rewards too large); nothing was changed")
    approximator.update(x_tm1, target, learning_rate)
    return error


@dataclasses.dataclass(frozen=True)
class TD0Config:
    """TD(0) on a tabular environment; defaults are the chapter's taxicab (γ = 0.4, β = 0.1).

    Attributes:
      discount: γ in [0, 1).
      learning_rate: β_0 in (0, 1].
      decay: None for a constant β; else τ of β_t = β_0 τ / (τ + t), which
        satisfies Σβ_t = ∞, Σβ_t² < ∞, so the estimates converge.
      steps: T, transitions per run.
    """

    discount: float = 0.4
    learning_rate: float = 0.1
    decay: float | None = None
    steps: int = 20_000

    def __post_init__(self):
        for name in ("discount", "learning_rate") + (("decay",) if self.decay is not None else ()):
            if not is_real(getattr(self, name)):
                raise TypeError(f"{name} must be a real number, got {getattr(self, name)!r}")
        if not 0 <= self.discount < 1:
            raise ValueError(f"discount γ must lie in [0, 1), got {self.discount!r}")
        if not 0 < self.learning_rate <= 1:
            raise ValueError(f"learning_rate β_0 must lie in (0, 1], got {self.learning_rate!r}")
        if self.decay is not None and not 0 < self.decay < np.inf:
            raise ValueError(f"decay τ must be None or positive, got {self.decay!r}")
        if not (is_integer(self.steps) and self.steps >= 1):
            raise ValueError(f"steps must be an int >= 1, got {self.steps!r}")

    def rate(self, step: int) -> float:
        """β_t at step t (0-based)."""
        if self.decay is None:
            return self.learning_rate
        return self.learning_rate * self.decay / (self.decay + step)


def learn_values(envs, policy, approximator, config: TD0Config, encode=None,
                 progress: bool = False) -> np.ndarray:
    """TD(0) on B environments in lockstep, one per run, following `policy` η.

    Each run starts in its environment's initial state and follows
    x(t+1), r(t+1) = simulate(x(t), η(x(t))) for `config.steps` steps.

    Args:
      envs: B environments with `reset()`, `simulate(x, u)` and `num_states`
        (e.g. `tasks.load("howard", "taxicab", task_kwargs={"random": seed})`).
      policy: η, int (S,), an available action per state.
      approximator: B runs, with `predict` and `update` (see `td0_step`).
      config: a `TD0Config`.
      encode: maps states, int (B,), to the approximator's inputs; default none
        (a `TabularValues` takes states as they are).
      progress: show a progress bar.

    Returns:
      ε_t, float64 (T, B).
    """
    if not isinstance(config, TD0Config):
        raise TypeError(f"config must be a TD0Config, got {type(config).__name__}")
    envs = list(envs)
    if len(envs) != approximator.num_runs:
        raise ValueError(f"need one environment per run ({approximator.num_runs}), got {len(envs)}")
    num_states = envs[0].num_states
    policy = np.asarray(policy)
    if policy.shape != (num_states,) or policy.dtype.kind not in "iu":
        raise ValueError(f"policy must be {num_states} integer actions, got {policy!r}")
    for env in envs:
        for state in range(num_states):
            env.check_action(state, policy[state])
    encode = encode or (lambda states: states)
    state = np.array([int(env.reset().observation["state"]) for env in envs])
    errors = np.empty((config.steps, len(envs)))
    for t in tqdm(range(config.steps), disable=not progress, desc="TD(0)", unit="step"):
        samples = [env.simulate(int(x), int(policy[x])) for env, x in zip(envs, state)]
        next_state = np.array([x for x, _ in samples])
        reward = np.array([r for _, r in samples])
        errors[t] = td0_step(approximator, encode(state), reward, config.discount,
                             encode(next_state), config.rate(t))
        state = next_state
    return errors
