"""Multiresolution CMAC (Moody 1989): a coarse-to-fine stack of CMACs whose outputs add.

Level 1 learns the target y_1 = y; level l learns what the coarser levels
leave, y_l = y − Σ_{j<l} f_j. So level l's LMS error at x is

    ε_l = y − Σ_{j≤l} f_j(x),

and the stack's prediction is Σ_l f_l(x). Two ways to train it (Shewchuk & Dean 1990):

- `Staged`: one level at a time, coarse first, each for a fixed number of steps
  with a learning rate falling to zero; afterwards nothing learns, so a target
  that drifts is not followed.
- `Parallel`: all levels at every step, each with a fixed rate, finer levels
  slower; it keeps adapting.

Both are schedules of per-level learning rates for `MultiresolutionCMAC.update`.
"""

import dataclasses

import numpy as np

from tasks.checks import is_integer, is_real
from rl.cmac import CMAC, CMACConfig
from rl.cmac.files import bundle_path, load_model
from rl.common.fields import known_fields
from rl.common.io import save_bundle
from rl.cmac.lms import check_learning_rate


@dataclasses.dataclass(frozen=True)
class MultiresolutionConfig:
    """The levels of a multiresolution CMAC, coarse to fine.

    Attributes:
      levels: `CMACConfig`s (or their dicts) over one box, each level's
        resolution at least its predecessor's in every dimension.
    """

    levels: tuple

    def __post_init__(self):
        if not isinstance(self.levels, (tuple, list)) or not self.levels:
            raise ValueError(
                f"levels must be a non-empty sequence of CMACConfigs, got {self.levels!r}")
        levels = tuple(CMACConfig.from_dict(level) if isinstance(level, dict) else level
                       for level in self.levels)
        for index, level in enumerate(levels):
            if not isinstance(level, CMACConfig):
                raise TypeError(f"levels[{index}] must be a CMACConfig, got {type(level).__name__}")
            if (level.lower, level.upper) != (levels[0].lower, levels[0].upper):
                raise ValueError(
                    f"every level must cover the same box; levels[{index}] covers "
                    f"{level.lower}..{level.upper}, levels[0] {levels[0].lower}..{levels[0].upper}"
                )
            if index and any(f < c for f, c in zip(level.resolution, levels[index - 1].resolution)):
                raise ValueError(
                    f"levels must go coarse to fine; levels[{index}].resolution {level.resolution} "
                    f"is coarser than levels[{index - 1}].resolution {levels[index - 1].resolution}"
                )
        object.__setattr__(self, "levels", levels)

    @classmethod
    def geometric(cls, lower, upper, coarsest, num_levels, factor=2, **level_fields):
        """Levels whose resolution grows by `factor` from `coarsest` (an int, or one per
        dimension).

        `level_fields` (num_partitions, num_storage, offsets, hash_seed,
        hash_per_run) apply to every level; level l hashes with hash_seed + l.
        """
        if not is_integer(num_levels) or num_levels < 1:
            raise ValueError(f"num_levels must be an int >= 1, got {num_levels!r}")
        if not is_integer(factor) or factor < 1:
            raise ValueError(f"factor must be an int >= 1, got {factor!r}")
        if is_integer(coarsest):
            coarsest = (coarsest,) * len(np.atleast_1d(lower))
        if not isinstance(coarsest, (tuple, list)) or not all(is_integer(r) for r in coarsest):
            raise TypeError(f"coarsest must be an int or a sequence of ints, got {coarsest!r}")
        seed = level_fields.pop("hash_seed", 0)
        return cls(tuple(
            CMACConfig(lower, upper, tuple(int(r) * factor**level for r in coarsest),
                       hash_seed=seed + level, **level_fields)
            for level in range(num_levels)
        ))

    def to_dict(self) -> dict:
        return {"levels": [level.to_dict() for level in self.levels]}

    @classmethod
    def from_dict(cls, data: dict) -> "MultiresolutionConfig":
        return cls(**known_fields(cls, data))


def _check_rate(name, value, upper_open=False):
    """Raises TypeError unless `value` is a real number, ValueError unless it lies in
    (0, 1], or in (0, 1) if `upper_open`."""
    if not is_real(value):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    if not (0 < value < 1 if upper_open else 0 < value <= 1):
        raise ValueError(f"{name} must lie in (0, 1{')' if upper_open else ']'}, got {value!r}")


def _check_step(step, num_levels):
    """Raises TypeError or ValueError unless step is an int >= 0 and num_levels an int >= 1."""
    if not is_integer(step):
        raise TypeError(f"step must be an int, got {step!r}")
    if step < 0:
        raise ValueError(f"step must be >= 0, got {step}")
    if not is_integer(num_levels):
        raise TypeError(f"num_levels must be an int, got {num_levels!r}")
    if num_levels < 1:
        raise ValueError(f"num_levels must be >= 1, got {num_levels}")


@dataclasses.dataclass(frozen=True)
class Staged:
    """Staged training: level l learns during steps [l·T, (l+1)·T) only.

    Within its stage the rate falls linearly to zero, β_τ = β_0 (1 − τ/T) for
    τ = 0, …, T−1; after the last stage every rate is zero.

    Attributes:
      steps_per_level: T.
      initial_learning_rate: β_0 in (0, 1].
    """

    steps_per_level: int = 2000
    initial_learning_rate: float = 0.5

    def __post_init__(self):
        if not is_integer(self.steps_per_level):
            raise TypeError(f"steps_per_level must be an int, got {self.steps_per_level!r}")
        if self.steps_per_level < 1:
            raise ValueError(f"steps_per_level must be >= 1, got {self.steps_per_level}")
        _check_rate("initial_learning_rate β_0", self.initial_learning_rate)

    def rates(self, step: int, num_levels: int) -> np.ndarray:
        """β for each level at `step` (an int >= 0), float64 (L,)."""
        _check_step(step, num_levels)
        rates = np.zeros(num_levels)
        level, into = divmod(int(step), self.steps_per_level)
        if level < num_levels:
            rates[level] = self.initial_learning_rate * (1 - into / self.steps_per_level)
        return rates


@dataclasses.dataclass(frozen=True)
class Parallel:
    """Parallel training: every level at every step with fixed β_l = β_0 · ratio^l.

    Attributes:
      initial_learning_rate: β_0 in (0, 1], the coarsest level's.
      ratio: in (0, 1), so that finer levels learn slower.
    """

    initial_learning_rate: float = 0.5
    ratio: float = 0.5

    def __post_init__(self):
        _check_rate("initial_learning_rate β_0", self.initial_learning_rate)
        _check_rate("ratio (finer levels learn slower)", self.ratio, upper_open=True)

    def rates(self, step: int, num_levels: int) -> np.ndarray:
        """β for each level, the same at every `step` (an int >= 0), float64 (L,)."""
        _check_step(step, num_levels)
        return self.initial_learning_rate * self.ratio ** np.arange(num_levels)


class MultiresolutionCMAC:
    """B runs of a multiresolution CMAC; batching and outputs as in `rl.cmac.CMAC`.

    Attributes:
      config: the `MultiresolutionConfig`.
      levels: one `CMAC` per level, coarse to fine, sharing num_runs and num_outputs.
    """

    def __init__(self, config: MultiresolutionConfig, num_runs: int = 1, num_outputs=None):
        if not isinstance(config, MultiresolutionConfig):
            raise TypeError(f"config must be a MultiresolutionConfig, got {type(config).__name__}")
        self.config = config
        self.levels = [CMAC(level, num_runs, num_outputs) for level in config.levels]
        self.num_runs = self.levels[0].num_runs
        self.num_outputs = self.levels[0].num_outputs

    def predict(self, x, runs=None) -> np.ndarray:
        """Σ_l f_l(x): float64 (B, ...), or (B, ..., K) with outputs (of runs `runs`
        only, x (R, ..., d), as `CMAC.predict`).

        Raises:
          ValueError: if the levels' sum overflows the floats.
        """
        total = sum(level.predict(x, runs) for level in self.levels)
        if not np.isfinite(total).all():
            raise ValueError("the levels' predictions sum beyond the float range")
        return total

    def update(self, x, target, learning_rates, output=None) -> np.ndarray:
        """LMS steps of every level toward its residual; returns ε = y − Σ_l f_l(x).

        Level l moves by β_l ε_l with ε_l = y − Σ_{j≤l} f_j(x), all computed
        before the step: level l's target is level l−1's error. With N samples
        per run, x (B, N, d), the result is exactly that of N successive calls
        with x[:, n] and target[:, n] (and the same rates): a level's state never
        depends on finer levels, so each level in turn can take all N samples.

        Args:
          x: one input per run, (B, d), or N per run, (B, N, d).
          target: y, (B,), or (B, N) with N inputs per run.
          learning_rates: β_l ≥ 0 for every sample, (L,) for all runs or (B, L);
            a level with β_l = 0 is left as is (see `Staged.rates`, `Parallel.rates`).
          output: with outputs, the output each sample updates, int (B,) or (B, N).

        Returns:
          ε, float64 (B,) or (B, N): each sample's error before its step.

        Raises:
          ValueError, TypeError: for bad shapes or values; nothing is changed then.
        """
        num_levels = len(self.levels)
        rates = np.asarray(learning_rates)
        if rates.shape not in ((num_levels,), (self.num_runs, num_levels)):
            raise ValueError(
                f"learning_rates must have shape ({num_levels},) or "
                f"({self.num_runs}, {num_levels}); "
                f"got {rates.shape}"
            )
        rates = np.broadcast_to(rates, (self.num_runs, num_levels))
        per_level = [check_learning_rate(rates[:, level], self.num_runs)
                     for level in range(num_levels)]
        # Level 0 checks x, target and output before changing anything; the
        # others then accept them, and its errors as their targets. A level that
        # refuses (its weights would overflow) has the coarser ones undone.
        error = target
        for index, (level, rate) in enumerate(zip(self.levels, per_level)):
            try:
                error = level.update(x, error, rate, output)
            except ValueError as refusal:
                if index == 0:
                    raise
                for done in reversed(self.levels[:index]):
                    done.undo_update()
                raise ValueError(f"level {index}: {refusal} (levels 0 to {index - 1} were "
                                 "restored)") from None
        return error

    def to_dict(self) -> dict:
        return {"kind": "MultiresolutionCMAC", "config": self.config.to_dict(),
                "num_runs": self.num_runs, "num_outputs": self.num_outputs}

    def save(self, path):
        """Writes the configuration and each level's weights as one bundle; returns the
        paths of its JSON and arrays file. Paths as in `rl.cmac.CMAC.save`."""
        arrays = {f"level_{index}": level.weights for index, level in enumerate(self.levels)}
        return save_bundle(bundle_path(path), self.to_dict(), arrays)

    @classmethod
    def load(cls, path) -> "MultiresolutionCMAC":
        """Reads a multiresolution CMAC written by `save`; any fault is a ValueError
        naming the file."""
        def build(config, num_runs, num_outputs, arrays):
            model = cls(config, num_runs, num_outputs)
            for index, level in enumerate(model.levels):
                level.weights = arrays[f"level_{index}"]
            return model
        return load_model(path, "MultiresolutionCMAC", MultiresolutionConfig.from_dict,
                          lambda config: {f"level_{index}": level
                                          for index, level in enumerate(config.levels)}, build)
