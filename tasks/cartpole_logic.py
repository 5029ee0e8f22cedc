"""The cart-pole tasks' logic as pure functions of arrays: one source of truth.

The dm_control tasks (`tasks.cartpole`) call these for one environment, the
batched simulator (`tasks.cartpole_batch`) for B of them. Every function takes
the MuJoCo state with any leading batch shape `...`:

    qpos (..., 2) = (x, θ)     cart position [m], pole angle [rad], 0 upright,
                               positive toward +x
    qvel (..., 2) = (ẋ, θ̇)     cart velocity [m/s], pole angular velocity [rad/s]

The chapter's constants are the defaults: bang-bang forces of ±20 N held for
0.02 s, trials that start with |θ| ≤ 0.1° and fail at |θ| ≥ 12°.

Rewards (the chapter gives the goal experiment's only in words; these are ours):

    balance             0 each step, FAILURE_REWARD = -1 on failure
    balance_continuous  -|θ| / θ_fail each step (θ_fail the failure angle, 12°),
                        -1 on failure
    goal                GOAL_STEP_REWARD = -0.001 each step (20 s of steps cost
                        as much as one failure), GOAL_REWARD = +10 on reaching the
                        goal configuration |x - 1 m| < 0.1 m, |θ| < 3°,
                        |ẋ| < 0.2 m/s, which ends the episode; -1 on failure

An episode ends with discount 0 on failure (|θ| ≥ θ_fail, |x| ≥ the track limit
where there is one, or divergent physics) or on reaching the goal.
"""

import collections
import dataclasses
import math

import numpy as np

from tasks import checks

TASKS = ("balance", "balance_continuous", "goal")

CONTROL_TIMESTEP = 0.02     # s between decisions
FORCE = 20.0                # N, the magnitude of the bang-bang force
TIME_LIMIT = 600.0          # s, the chapter's "over ten minutes"
FAILURE_ANGLE_DEGREES = 12.0
INITIAL_ANGLE_DEGREES = 0.1  # θ starts uniform in ±0.1°
BARTO_TRACK_LIMIT = 2.4     # m, Barto et al.'s track half-length
BARTO_FORCE = 10.0          # N, their push, +F or -F and never none (two actions)
BARTO_BALANCE_STEPS = 100_000   # steps (2000 s): the reference program's "balanced"
BARTO_TIME_LIMIT = BARTO_BALANCE_STEPS * CONTROL_TIMESTEP
CHAPTER_BALANCE_STEPS = 30_000  # steps (600 s): the chapter's "over ten minutes"

FAILURE_REWARD = -1.0
GOAL_REWARD = 10.0
GOAL_STEP_REWARD = -0.001
GOAL_POSITION = 1.0         # m
GOAL_POSITION_TOLERANCE = 0.1    # m
GOAL_ANGLE_DEGREES = 3.0
GOAL_VELOCITY_TOLERANCE = 0.2    # m/s

NUM_ACTIONS = 3
# Action u -> force F on the cart as a multiple of the force magnitude: the
# chapter's "impulse left" (+F), "impulse right" (-F) and "no impulse" (0);
# with two actions (Barto et al.'s) only the first two.
ACTION_DIRECTIONS = np.array([1.0, -1.0, 0.0])
ACTION_DIRECTIONS.flags.writeable = False


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """One cart-pole task: its reward and its options, the chapter's by default.

    Attributes:
      task: the reward, one of TASKS.
      time_limit: episode length in seconds before truncation (discount 1).
      failure_angle_degrees: θ_fail, the |θ| at which a trial fails.
      track_limit: |x| in metres at which a trial fails, or None for an
        unbounded track (the chapter's); Barto et al.'s is BARTO_TRACK_LIMIT.
      force: F, the bang-bang force magnitude in newtons.
      num_actions: 3 (the chapter's +F, -F, no force) or 2 (Barto et al.'s
        +F, -F).
    """

    task: str = "balance"
    time_limit: float = TIME_LIMIT
    failure_angle_degrees: float = FAILURE_ANGLE_DEGREES
    track_limit: float | None = None
    force: float = FORCE
    num_actions: int = NUM_ACTIONS

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {self.task!r}")
        angle = checks.positive_number("failure_angle_degrees", self.failure_angle_degrees)
        if angle > 180:
            raise ValueError(f"failure_angle_degrees must be in (0, 180], got {angle!r}")
        track_limit = self.track_limit
        if track_limit is not None:
            track_limit = checks.positive_number("track_limit", track_limit)
        time_limit = checks.positive_number("time_limit", self.time_limit, allow_inf=True)
        force = checks.positive_number("force", self.force)
        if not checks.is_integer(self.num_actions):
            raise TypeError(f"num_actions must be the integer 2 or 3, got {self.num_actions!r}")
        if self.num_actions not in (2, 3):
            raise ValueError(f"num_actions must be 2 or 3, got {self.num_actions!r}")
        object.__setattr__(self, "num_actions", int(self.num_actions))
        # frozen: numbers are normalized to float through object.__setattr__
        for name, value in (("time_limit", time_limit), ("failure_angle_degrees", angle),
                            ("track_limit", track_limit), ("force", force)):
            object.__setattr__(self, name, value)
        if self.task == "goal":
            if angle <= GOAL_ANGLE_DEGREES:
                raise ValueError(
                    f"failure_angle_degrees must exceed the goal's {GOAL_ANGLE_DEGREES}° "
                    f"for the goal task, got {angle!r}")
            reach = GOAL_POSITION + GOAL_POSITION_TOLERANCE
            if track_limit is not None and track_limit <= reach:
                raise ValueError(
                    f"track_limit must exceed {reach} m for the goal task, "
                    f"got {track_limit!r}")

    @property
    def failure_angle(self):
        """θ_fail in radians."""
        return math.radians(self.failure_angle_degrees)


def random_state(random):
    """A `numpy.random.RandomState` from None, an integer seed or a RandomState."""
    random = checks.check_seed("random", random, (np.random.RandomState,), limit=2**32)
    return random if isinstance(random, np.random.RandomState) else np.random.RandomState(random)


def initial_angle(random):
    """θ at the start of a trial: uniform in ±0.1°, drawn from RandomState `random`."""
    bound = math.radians(INITIAL_ANGLE_DEGREES)
    return random.uniform(-bound, bound)


def forces(actions, force, shape=(), num_actions=NUM_ACTIONS):
    """The force F on each cart for actions u of `shape`: 0 -> +F, 1 -> -F, 2 -> 0.

    Actions are integers, or floats with integral values, in [0, num_actions).

    Raises:
      ValueError: for actions of another shape, type or value; nothing is applied.
    """
    if (not shape and isinstance(actions, (int, np.integer)) and not isinstance(actions, bool)
            and 0 <= actions < num_actions):     # one environment's action, checked at once
        return force * ACTION_DIRECTIONS[actions]
    actions = np.asarray(actions)
    if actions.shape != shape:
        raise ValueError(f"actions must have shape {shape}, got shape {actions.shape}")
    if actions.dtype.kind == "f":
        if not (np.isfinite(actions).all() and (actions == np.round(actions)).all()):
            raise ValueError(
                f"actions must be integers in [0, {num_actions}), got {actions!r}")
    elif actions.dtype.kind not in "iu":
        raise ValueError(
            f"actions must be integers in [0, {num_actions}), got dtype {actions.dtype}")
    if ((actions < 0) | (actions >= num_actions)).any():
        raise ValueError(f"actions must be integers in [0, {num_actions}), got {actions!r}")
    return force * ACTION_DIRECTIONS[actions.astype(np.intp)]


def observation(qpos, qvel):
    """The observation: `state` (..., 3) = (θ, θ̇, ẋ), the chapter's state vector,
    and `cart_position` (...) = x, both new float64 arrays."""
    qpos = np.asarray(qpos, dtype=np.float64)
    qvel = np.asarray(qvel, dtype=np.float64)
    state = np.concatenate([qpos[..., 1:2], qvel[..., ::-1]], axis=-1)     # θ; θ̇, ẋ
    return collections.OrderedDict(state=state, cart_position=qpos[..., 0].copy())


def failed(config, qpos, diverged=False):
    """Whether each trial failed: |θ| ≥ θ_fail, |x| ≥ the track limit, a state that
    is not finite, or divergence."""
    qpos = np.asarray(qpos)
    failure = ~(np.abs(qpos[..., 1]) < config.failure_angle)
    if config.track_limit is not None:
        failure |= ~(np.abs(qpos[..., 0]) < config.track_limit)
    return failure | diverged


def failure_margin(config, qpos):
    """How far each trial is from failing, in [0, 1]: 1 - max(|θ|/θ_fail, |x|/track
    limit) (the angle term alone on an unbounded track); 1 upright at x = 0, 0 at
    failure (wherever `failed` is true). For balance_continuous, without a track
    limit, it is the reward + 1 before failure."""
    qpos = np.asarray(qpos, dtype=np.float64)
    closeness = np.abs(qpos[..., 1]) / config.failure_angle
    if config.track_limit is not None:
        closeness = np.maximum(closeness, np.abs(qpos[..., 0]) / config.track_limit)
    return np.clip(np.nan_to_num(1.0 - closeness, nan=0.0), 0.0, 1.0)


def reached_goal(qpos, qvel):
    """Whether each cart-pole is in the goal configuration (see the module docstring)."""
    qpos, qvel = np.asarray(qpos), np.asarray(qvel)
    return ((np.abs(qpos[..., 0] - GOAL_POSITION) < GOAL_POSITION_TOLERANCE)
            & (np.abs(qpos[..., 1]) < math.radians(GOAL_ANGLE_DEGREES))
            & (np.abs(qvel[..., 0]) < GOAL_VELOCITY_TOLERANCE))


def outcome(config, qpos, qvel, diverged=False):
    """Reward r and whether the episode ended (discount 0), after a step to qpos, qvel.

    Returns:
      (reward, ended): float64 and bool arrays of the batch shape.
    """
    failure = failed(config, qpos, diverged)
    if config.task == "balance":
        ended = failure
        reward = np.where(failure, FAILURE_REWARD, 0.0)
    elif config.task == "balance_continuous":
        ended = failure
        reward = np.where(failure, FAILURE_REWARD,
                          -np.abs(np.asarray(qpos)[..., 1]) / config.failure_angle)
    else:
        goal = reached_goal(qpos, qvel) & ~failure
        ended = failure | goal
        reward = np.where(failure, FAILURE_REWARD,
                          np.where(goal, GOAL_REWARD, GOAL_STEP_REWARD))
    return reward, ended
