"""Hand-written cart-pole controllers: policies on dm_env observations, as a
trained learner's greedy policy is, for rendering, watching and comparison.

    policy = controllers.BangBang()
    timestep = env.reset()
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
"""

import dm_env
import numpy as np

from tasks import cartpole_logic as logic
from tasks import checks

PUSH_POSITIVE, PUSH_NEGATIVE, NO_FORCE = 0, 1, 2   # the cart-pole's actions (+F, -F, 0)


def _observation(observation):
    if isinstance(observation, dm_env.TimeStep):
        observation = observation.observation
    try:
        state, x = observation["state"], observation["cart_position"]
    except (TypeError, KeyError, IndexError):
        raise TypeError("a cart-pole observation is a mapping with 'state' and "
                        f"'cart_position', got {observation!r}") from None
    state = np.asarray(state, dtype=float)
    if state.shape != (3,):
        raise ValueError(f"observation['state'] must be (θ, θ̇, ẋ), shape (3,), "
                         f"got shape {state.shape}")
    return state, float(np.asarray(x, dtype=float).reshape(()))


class BangBang:
    """Pushes toward the side the pole leans to, measured by the switching function
    s = θ + k_θ̇·θ̇ + k_ẋ·ẋ + k_x·x (rad): +F when s > deadband, -F when s < -deadband,
    no force in between. The cart terms tip the pole back toward x = 0, so the cart
    stays near the centre: from θ = 8.6°, x = 1.5 m or ẋ = 2 m/s it recovers and
    balances with |x| under 2 m (±20 N, 0.02 s)."""

    def __init__(self, angular_velocity_gain=0.3, velocity_gain=0.1, position_gain=0.05,
                 deadband=0.005):
        self.gains = np.array([1.0] + [
            checks.nonnegative_number(name, value) for name, value in (
                ("angular_velocity_gain", angular_velocity_gain),
                ("velocity_gain", velocity_gain), ("position_gain", position_gain))])
        self.deadband = checks.nonnegative_number("deadband", deadband)

    def switching(self, observation):
        """s, the signed distance of the state from the switching line (rad)."""
        (theta, theta_dot, x_dot), x = _observation(observation)
        return float(self.gains @ (theta, theta_dot, x_dot, x))

    def __call__(self, observation):
        s = self.switching(observation)
        if abs(s) <= self.deadband:
            return NO_FORCE
        return PUSH_POSITIVE if s > 0 else PUSH_NEGATIVE


class RandomActions:
    """Uniformly random actions from the seed's own stream, whatever it observes."""

    def __init__(self, seed=0):
        self.random = np.random.default_rng(checks.check_seed("seed", seed))

    def __call__(self, observation):
        _observation(observation)
        return int(self.random.integers(logic.NUM_ACTIONS))
