"""SVIC's greedy policy η(x) = argmax_i CMAC_i(x) as a value (`GreedyPolicy`), and the
storage of a learner's CMACs read and written as one array (`cmac_weights`)."""

import dm_env
import numpy as np

from rl.cmac import CMAC
from rl.svic.approximator import cmac_inputs
from rl.svic.config import SVICConfig
from rl.svic.rules import MIRRORED_ACTIONS, unfold_actions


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
        set_cmac_weights(self._cmac, np.asarray(weights)[..., None, :, :])

    def action_values(self, observation):
        """CMAC_i(x) for each action i, float64 (num_actions,) (with mirror, of the
        folded input, CMAC_{m(i)}(m(x)) where θ < 0)."""
        values, flipped = self._folded_values(observation)
        return values[MIRRORED_ACTIONS[:values.size]] if flipped else values

    def __call__(self, observation):
        values, flipped = self._folded_values(observation)
        return int(unfold_actions(np.argmax(values), flipped))

    def _folded_values(self, observation):
        if isinstance(observation, dm_env.TimeStep):
            observation = observation.observation
        batch = {"state": np.asarray(observation["state"], dtype=float).reshape(1, 3)}
        if self.config.include_cart_position:
            batch["cart_position"] = np.asarray(observation["cart_position"], float).reshape(1)
        x, flipped = cmac_inputs(self.config, batch)
        return self._cmac.predict(x)[0], bool(flipped[0])


def cmac_weights(approximator):
    """The storage of every action's CMAC (`SVIC.cmac`): (B, K, M), or (L, B, K, M) by
    level for a `MultiresolutionCMAC`."""
    if isinstance(approximator, CMAC):
        return approximator.weights
    return np.stack([level.weights for level in approximator.levels])


def set_cmac_weights(approximator, weights):
    """Writes `weights`, shaped as `cmac_weights` reads them, into `approximator`."""
    if isinstance(approximator, CMAC):
        approximator.weights = weights
        return
    if len(weights) != len(approximator.levels):
        raise ValueError(f"weights must hold {len(approximator.levels)} levels, got {len(weights)}")
    for level, value in zip(approximator.levels, weights):
        level.weights = value


def cmac_hashes(approximator):
    """The address tables of every action's CMAC (every level's, concatenated): the
    hash functions a checkpoint's weights were stored under."""
    levels = [approximator] if isinstance(approximator, CMAC) else approximator.levels
    return np.concatenate([level.address_table.table.reshape(-1) for level in levels])
