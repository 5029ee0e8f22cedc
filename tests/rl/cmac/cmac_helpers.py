"""Configurations and inputs the CMAC's tests share."""

import numpy as np

from rl.cmac import CMAC, CMACConfig

BOX = dict(lower=(-1.0, 0.0, 2.0), upper=(1.0, 5.0, 3.0))


def hashed(**fields):
    return CMACConfig(**{**BOX, "resolution": (4, 6, 3), "num_partitions": 8,
                         "num_storage": 64, **fields})


def dense(**fields):
    """A 2-D CMAC with room for every region: no collisions."""
    config = CMACConfig(**{"lower": (0.0, 0.0), "upper": (1.0, 1.0), "resolution": 8,
                           "num_partitions": 8, "num_storage": 8 * 9 * 9, **fields})
    assert config.collision_free
    return config


def uniform_inputs(config, shape, seed=0, margin=0.0):
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    span = upper - lower
    return rng.uniform(lower - margin * span, upper + margin * span, shape + (config.num_dims,))


def level_centres(config, levels):
    """Inputs in the middle of quantum cells q (…, d): u = (q + 1/2) / P regions."""
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    u = (np.asarray(levels) + 0.5) / config.num_partitions
    return lower + u / np.asarray(config.resolution) * (upper - lower)


CONFIGS = {
    "hashed": (hashed(), None),
    "hashed, M not a power of two": (hashed(num_storage=37), None),
    "hashed per run, with outputs": (hashed(hash_per_run=True), 3),
    "uniform offsets": (hashed(offsets="uniform"), 2),
    "collision-free": (dense(), None),
    "collision-free, outputs": (dense(), 3),
}

# The Q-learning step's CMAC (`CMAC.td_update`): three actions, hashed per run.
TD_CONFIG = CMACConfig(lower=(-0.2, -2.0, -3.0), upper=(0.2, 2.0, 3.0), resolution=(4, 4, 4),
                       num_partitions=4, num_storage=64, hash_per_run=True)


def td_batch(seed, runs=6):
    """(x, k, r, discount, x') of `runs` transitions, some x' outside the box."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.3, 1.3, (runs, 3)) * np.array([0.2, 2.0, 3.0])
    x_next = x + rng.normal(0, 0.3, (runs, 3)) * np.array([0.2, 2.0, 3.0])
    return (x, rng.integers(0, 3, runs), np.where(rng.random(runs) < 0.3, -1.0, 0.0),
            np.where(rng.random(runs) < 0.3, 0.0, 0.9), x_next)


def td_trained(runs=6):
    """A `TD_CONFIG` CMAC with random weights."""
    q = CMAC(TD_CONFIG, num_runs=runs, num_outputs=3)
    q.weights = np.random.default_rng(1).normal(0, 0.5, q.weights.shape)
    return q
