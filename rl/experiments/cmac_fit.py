"""A CMAC fitting a fixed target from noisy samples, one configuration on many seeds: the
job `rl.runners.sweep` runs for the CMAC demonstrations' settings (storage M, partitions P,
resolution, β, offsets).

Each seed draws its own samples x ~ U[0, 1)^d and noise v from
`numpy.random.default_rng(seed)` and learns by LMS on y'(x) = y(x) + v; every seed
shares the CMAC's hash functions (`hash_seed`), so a seed's result does not depend
on the batch it runs in. The error is the RMSE against y on a grid.

    results = run_seeds(CMACFitConfig(num_storage=64), seeds=range(8))
    results[0]["rmse"]
"""

import dataclasses

import numpy as np

from rl.cmac import CMAC, CMACConfig, check_size
from tasks.checks import check_count, is_real

GRID_POINTS = {1: 101, 2: 41}


def target_1d(x):
    """y(x) = sin 2πx + ½ sin 6πx."""
    return np.sin(2 * np.pi * x[..., 0]) + 0.5 * np.sin(6 * np.pi * x[..., 0])


def target_2d(x):
    """y(x) = sin 2πx₁ · cos 2πx₂."""
    return np.sin(2 * np.pi * x[..., 0]) * np.cos(2 * np.pi * x[..., 1])


TARGETS = {1: target_1d, 2: target_2d}


def unit_box(dims, resolution, **fields):
    """A `CMACConfig` over the unit box [0, 1]^dims; `fields` its other settings."""
    return CMACConfig((0.0,) * dims, (1.0,) * dims, resolution, **fields)


def grid(dims, runs, points=None):
    """Test inputs for `runs` runs, (runs, points^dims, dims): a grid of `points` per axis
    (`GRID_POINTS[dims]` by default) over the unit box."""
    points = GRID_POINTS[dims] if points is None else points
    axes = np.meshgrid(*[np.linspace(0, 1, points)] * dims, indexing="ij")
    return np.repeat(np.stack(axes, -1).reshape(1, -1, dims), runs, axis=0)


def rmse(model, target, test):
    """The RMSE of each run's `model.predict` against `target` on `test` (runs, N, d)."""
    return np.sqrt(np.mean((model.predict(test) - target(test)) ** 2, axis=1))


@dataclasses.dataclass(frozen=True)
class CMACFitConfig:
    """One fit; the defaults are the demonstrations' 1-D storage sweep at M = 64.

    Attributes:
      dims: 1 or 2, the target's (`target_1d`, `target_2d`).
      resolution: regions per dimension of one partition; num_partitions: P;
      num_storage: M; offsets: "asymmetric" or "uniform"; hash_seed: the hash
        functions' seed (`rl.cmac.CMACConfig`).
      learning_rate: β; noise: the standard deviation of v; samples: LMS steps.
    """

    dims: int = 1
    resolution: int = 32
    num_partitions: int = 8
    num_storage: int = 64
    offsets: str = "asymmetric"
    hash_seed: int = 0
    learning_rate: float = 0.1
    noise: float = 0.1
    samples: int = 20_000

    def __post_init__(self):
        if self.dims not in TARGETS:
            raise ValueError(f"dims must be one of {sorted(TARGETS)}, got {self.dims!r}")
        check_count("samples", self.samples)
        if not (is_real(self.learning_rate) and 0 < self.learning_rate <= 1):
            raise ValueError(f"learning_rate β must lie in (0, 1], got {self.learning_rate!r}")
        if not (is_real(self.noise) and 0 <= self.noise < np.inf):
            raise ValueError(f"noise must be a finite number >= 0, got {self.noise!r}")
        check_size(self.cmac_config, 1)

    @property
    def cmac_config(self):
        return unit_box(self.dims, self.resolution, num_partitions=self.num_partitions,
                        num_storage=self.num_storage, offsets=self.offsets,
                        hash_seed=self.hash_seed)


def run_seeds(config, seeds):
    """`config` on `seeds` (one CMAC weight set each, one batch): a dict per seed with
    its test RMSE and the share of regions that share a storage element."""
    if not isinstance(config, CMACFitConfig):
        raise TypeError(f"config must be a CMACFitConfig, got {type(config).__name__}")
    seeds = [check_count("seed", s, minimum=0) for s in seeds]
    target, dims = TARGETS[config.dims], config.dims
    streams = [np.random.default_rng(seed) for seed in seeds]
    x = np.stack([g.random((config.samples, dims)) for g in streams])
    noise = np.stack([g.standard_normal(config.samples) for g in streams])
    y = target(x) + config.noise * noise
    cmac = CMAC(config.cmac_config, len(seeds))
    for t in range(config.samples):
        cmac.update(x[:, t], y[:, t], config.learning_rate)
    error = rmse(cmac, target, grid(dims, len(seeds)))
    collided = cmac.collisions() / config.cmac_config.num_regions
    return [{"seed": seed, "rmse": float(error[i]), "colliding_fraction": float(collided[i])}
            for i, seed in enumerate(seeds)]
