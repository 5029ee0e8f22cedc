"""Vanilla CMAC (Albus 1975): offset partitions of a box, hashed onto storage elements.

The idea, after Sutton's tile coder `tiles3`:

1. Scale. Input x in the box [lower, upper] (clipped to it) becomes
   u_i = (x_i − lower_i) / (upper_i − lower_i) · resolution_i, so a region of a
   partition is one unit wide; u is then quantized to 1/P of a unit,
   q_i = ⌊P · u_i⌋, for P partitions.
2. Offset. Partition t (0 ≤ t < P) is displaced by k_{t,i}/P of a region along
   dimension i: the region of x in partition t has coordinates
   c_{t,i} = ⌊(q_i + k_{t,i}) / P⌋ ∈ [0, resolution_i]. Asymmetric offsets
   (the default) use tiles3's k_{t,i} = t·(2i+1) mod P; uniform offsets use
   k_{t,i} = t, displacing every partition along the diagonal (Albus's choice).
3. Hash. Each partition has its own hash function onto the M storage elements,
   h_t(c) = a_{t,0} + Σ_i a_{t,i} c_i  (mod 2^64)   address = ⌊(h_t >> 32) · M / 2^32⌋,
   a multiply-add-shift hash (Dietzfelbinger 1996) with random 64-bit keys a.
   When M can hold every region, P·Π_i(resolution_i + 1), regions are instead
   numbered one per element (tiles3's index table before it fills): no
   collisions, and the hash seed has no effect.

φ_k(x) are the P elements so addressed. The output is their average, and the
LMS update adds β·ε to each of them (see `CMAC.update`).

Because h_t is a sum over dimensions and c_{t,i} depends on x only through q_i,
the terms a_{t,i}·c_{t,i}(q_i) are tabulated once per (q_i, t); addressing an
input is then one table look-up and one add per dimension. Addressing,
prediction and the LMS step are compiled loops (numba) over runs and inputs:
the same step in numpy array operations reached about half their rate at
B = 1024 (scripts/benchmarks/cmac.py) and was dominated by per-call overhead
at the small batches SVIC uses.

Batching: a `CMAC` holds B runs (independent weight sets, one per seed) and
optionally K outputs per run (one CMAC per action, each with its own storage
and hash functions); inputs carry the run axis first.

    config = CMACConfig(lower=(-1, -1), upper=(1, 1), resolution=8, num_storage=64)
    cmac = CMAC(config, num_runs=16)
    error = cmac.update(x, y, learning_rate=0.1)    # x (16, 2), y (16,) -> ε (16,)
    errors = cmac.update(xs, ys, 0.1)               # xs (16, N, 2), ys (16, N): N steps a run
    values = cmac.predict(grid)                     # grid (16, N, 2) -> (16, N)

    q = CMAC(config, num_runs=16, num_outputs=3)   # one CMAC per action
    w = q.predict(x)                                # (16, 3)
    q.update(x, target, 0.1, output=w.argmax(axis=1))
"""

import contextlib
import dataclasses
import math
import pathlib

import numba
import numpy as np

from tasks.checks import check_real_array, is_integer, is_real
from rl.io import load_bundle, save_bundle
from rl.lms import check_learning_rate, check_targets

OFFSETS = ("asymmetric", "uniform")
_MAX_TABLE_BYTES = 1 << 28
_MAX_WEIGHT_BYTES = 1 << 32
_MAX_STORAGE = 1 << 31
_FLOAT_MAX = float(np.finfo(np.float64).max)


@dataclasses.dataclass(frozen=True)
class CMACConfig:
    """A vanilla CMAC's layout. Scalars given for `resolution` apply to every dimension.

    Attributes:
      lower, upper: the input box, one bound per dimension (inputs outside clip to it).
      resolution: regions per dimension of one partition across the box.
      num_partitions: P, the offset partitions (tilings); a power of two at least
        4·d suits the asymmetric offsets.
      num_storage: M, storage elements per run and output (the chapter's SVIC: 64).
      offsets: "asymmetric" (tiles3) or "uniform" (diagonal).
      hash_seed: seed of the hash functions' keys.
      hash_per_run: draw each run's hash functions independently (collision
        patterns then differ between runs, as between independent experiments)
        instead of sharing one set across the batch.
    """

    lower: tuple
    upper: tuple
    resolution: tuple
    num_partitions: int = 8
    num_storage: int = 64
    offsets: str = "asymmetric"
    hash_seed: int = 0
    hash_per_run: bool = False

    def __post_init__(self):
        lower = _float_tuple("lower", self.lower)
        upper = _float_tuple("upper", self.upper)
        if len(lower) != len(upper):
            raise ValueError(
                "lower and upper must have one bound per dimension; "
                f"got {len(lower)} and {len(upper)}"
            )
        bad = [i for i, (lo, hi) in enumerate(zip(lower, upper)) if not lo < hi]
        if bad:
            raise ValueError(f"need lower < upper in every dimension; not so in dimensions {bad}")
        resolution = self.resolution
        if is_integer(resolution):
            resolution = (resolution,) * len(lower)
        if not isinstance(resolution, (tuple, list)) or not all(is_integer(r) for r in resolution):
            raise TypeError(f"resolution must be an int or a sequence of ints, got {resolution!r}")
        resolution = tuple(int(r) for r in resolution)
        if len(resolution) != len(lower) or min(resolution) < 1:
            raise ValueError(
                f"resolution must hold {len(lower)} integers >= 1 (one per dimension), "
                f"got {resolution}"
            )
        for name in ("num_partitions", "num_storage", "hash_seed"):
            if not is_integer(getattr(self, name)):
                raise TypeError(f"{name} must be an int, got {getattr(self, name)!r}")
        if self.num_partitions < 1:
            raise ValueError(f"num_partitions must be >= 1, got {self.num_partitions}")
        if not 1 <= self.num_storage <= _MAX_STORAGE:
            raise ValueError(f"num_storage must be in [1, 2**31], got {self.num_storage}")
        if self.hash_seed < 0:
            raise ValueError(f"hash_seed must be >= 0, got {self.hash_seed}")
        if self.offsets not in OFFSETS:
            raise ValueError(f"offsets must be one of {OFFSETS}, got {self.offsets!r}")
        if not isinstance(self.hash_per_run, (bool, np.bool_)):
            raise TypeError(f"hash_per_run must be a bool, got {self.hash_per_run!r}")
        spans = [hi - lo for lo, hi in zip(lower, upper)]
        bad = [i for i, (span, r) in enumerate(zip(spans, resolution))
               if not (math.isfinite(span) and math.isfinite(self.num_partitions * r / span))]
        if bad:
            raise ValueError(
                "upper − lower must be finite, and not so small that num_partitions · "
                f"resolution / (upper − lower) overflows; not so in dimensions {bad} "
                f"(lower {lower}, upper {upper})"
            )
        for name, value in (("lower", lower), ("upper", upper), ("resolution", resolution),
                            ("num_partitions", int(self.num_partitions)),
                            ("num_storage", int(self.num_storage)),
                            ("hash_seed", int(self.hash_seed)),
                            ("hash_per_run", bool(self.hash_per_run))):
            object.__setattr__(self, name, value)

    @property
    def num_dims(self) -> int:
        """d, the input dimension."""
        return len(self.lower)

    @property
    def num_regions(self) -> int:
        """Regions over all partitions, P·Π_i(resolution_i + 1)."""
        return self.num_partitions * math.prod(r + 1 for r in self.resolution)

    @property
    def collision_free(self) -> bool:
        """Whether every region has a storage element of its own (M ≥ `num_regions`)."""
        return self.num_storage >= self.num_regions

    def partition_offsets(self) -> np.ndarray:
        """k_{t,i}, shape (P, d): partition t is displaced by k_{t,i}/P of a region along i."""
        t = np.arange(self.num_partitions)[:, None]
        if self.offsets == "uniform":
            return np.broadcast_to(t, (self.num_partitions, self.num_dims)).copy()
        return t * (2 * np.arange(self.num_dims) + 1) % self.num_partitions

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "lower": list(self.lower),
                "upper": list(self.upper), "resolution": list(self.resolution)}

    @classmethod
    def from_dict(cls, data: dict) -> "CMACConfig":
        return cls(**_known_fields(cls, data))


def _float_tuple(name, values):
    array = check_real_array(name, values)
    if array.ndim != 1 or array.size == 0 or not np.isfinite(array).all():
        raise ValueError(f"{name} must be a non-empty sequence of finite numbers, got {values!r}")
    return tuple(float(v) for v in array)


def _known_fields(cls, data):
    if not isinstance(data, dict):
        raise TypeError(f"{cls.__name__} data must be a dict, got {type(data).__name__}")
    names = {field.name for field in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} fields {unknown}; fields are {sorted(names)}")
    return data


def hash_keys(config: CMACConfig, run: int, output: int) -> np.ndarray:
    """The keys a_{t,i} of one run's and output's hash functions, uint64 (P, d+1).

    Drawn from `numpy.random.SeedSequence((hash_seed, run, output))`, whose
    output is fixed across processes, platforms and numpy versions; so run r's
    hash functions do not depend on how many runs the batch holds.
    """
    seed = np.random.SeedSequence((config.hash_seed, run, output))
    size = config.num_partitions * (config.num_dims + 1)
    return seed.generate_state(size, dtype=np.uint64).reshape(config.num_partitions, -1)


def _coordinates(config, dim):
    """c_{t,i}(q) for every quantized level q of dimension `dim`: int64 (P, Q_i)."""
    levels = np.arange(config.num_partitions * config.resolution[dim] + 1)
    return (levels + config.partition_offsets()[:, dim, None]) // config.num_partitions


_COLLISION_FREE, _SHIFT, _FASTRANGE = 0, 1, 2


class CMAC:
    """B runs, each of one or K vanilla CMACs of one configuration.

    Args:
      config: a `CMACConfig`.
      num_runs: B, independent weight sets (one per seed).
      num_outputs: None for one output per run and no output axis; K for K
        CMACs per run (one per action), each with its own storage and hash
        functions, evaluated together by `predict` and updated one per run.
      initial_value: the storage's initial contents (so every output starts there).

    Attributes:
      config, num_runs, num_outputs: as given.
      weights: the storage, (B, M), or (B, K, M) with outputs; assignable.
    """

    def __init__(self, config: CMACConfig, num_runs: int = 1, num_outputs=None,
                 initial_value: float = 0.0):
        if not isinstance(config, CMACConfig):
            raise TypeError(f"config must be a CMACConfig, got {type(config).__name__}")
        if not is_integer(num_runs) or num_runs < 1:
            raise ValueError(f"num_runs must be an int >= 1, got {num_runs!r}")
        if num_outputs is not None and (not is_integer(num_outputs) or num_outputs < 1):
            raise ValueError(f"num_outputs must be None or an int >= 1, got {num_outputs!r}")
        if not is_real(initial_value):
            raise TypeError(f"initial_value must be a real number, got {initial_value!r}")
        # |w| <= max float / P: the sum of any P elements, and so every prediction, is finite.
        self._limit = _FLOAT_MAX / config.num_partitions
        if not abs(initial_value) <= self._limit:
            raise ValueError(f"initial_value must be finite with |value| <= {self._limit:.4g} "
                             f"(max float / num_partitions), got {initial_value!r}")
        self.config = config
        self.num_runs = int(num_runs)
        self.num_outputs = None if num_outputs is None else int(num_outputs)
        k = self.num_outputs or 1
        hashes = check_size(config, self.num_runs, self.num_outputs)
        self._table, self._columns = _address_table(config, hashes, k)
        self._lower = np.asarray(config.lower)
        self._scale = (config.num_partitions * np.asarray(config.resolution, dtype=float)
                       / (np.asarray(config.upper) - self._lower))
        self._top = config.num_partitions * np.asarray(config.resolution, dtype=float)
        m = config.num_storage.bit_length() - 1
        if config.collision_free:
            self._mode = _COLLISION_FREE
        elif config.num_storage == 1 << m and 1 <= m <= 32:
            self._mode = _SHIFT
        else:
            self._mode = _FASTRANGE
        self._shift = np.uint64(64 - m if self._mode == _SHIFT else 32)
        # What the kernels need to address an input, in their argument order.
        self._addressing = (self._lower, self._scale, self._top, self._table, self._columns,
                            self._mode, self._shift, np.uint64(config.num_storage))
        self._weights = np.full((self.num_runs, k, config.num_storage), float(initial_value))
        self._flat = self._weights.reshape(-1)
        # (B, K): where each run's and output's storage starts in `_flat`.
        self._base = (np.arange(self.num_runs)[:, None] * k + np.arange(k)) * config.num_storage
        self._runs = np.arange(self.num_runs)
        self._no_output = np.zeros(self.num_runs, dtype=np.int64)
        # Each update saves the elements it overwrites here, to restore them if it fails.
        self._saved = np.empty(0)
        self._last = None

    @property
    def weights(self) -> np.ndarray:
        return self._weights if self.num_outputs else self._weights[:, 0]

    @weights.setter
    def weights(self, value):
        value = check_real_array("weights", value)
        if value.shape != self.weights.shape:
            raise ValueError(f"weights must have shape {self.weights.shape}, got {value.shape}")
        if not (np.abs(value) <= self._limit).all():
            raise ValueError(f"weights must be finite with |w| <= {self._limit:.4g} (max float "
                             "/ num_partitions, so that predictions are finite)")
        self.weights[...] = value

    @property
    def _num_hashes(self):
        return self._columns.shape[1]

    # -- addressing -------------------------------------------------------

    def _check(self, x):
        x = np.asarray(x)
        if x.dtype.kind not in "iuf":
            raise TypeError(f"x must be a real array, got dtype {x.dtype}")
        if x.ndim < 2 or x.shape[0] != self.num_runs or x.shape[-1] != self.config.num_dims:
            raise ValueError(
                f"x must have shape (B={self.num_runs}, ..., d={self.config.num_dims}); "
                f"got {x.shape}"
            )
        if not np.isfinite(x).all():
            raise ValueError("x holds NaN or infinite values")
        return x

    def _rows(self, x):
        """Checked x (B, ..., d) → rows (N, d) float64 and each row's run (N,)."""
        rows = np.ascontiguousarray(x.reshape(-1, self.config.num_dims), dtype=float)
        return rows, np.repeat(self._runs, rows.shape[0] // self.num_runs)

    def addresses(self, x) -> np.ndarray:
        """φ_k(x): the element each partition addresses, int64 (B, ..., P) or (B, ..., K, P).

        Args:
          x: inputs (B, ..., d); values outside the box clip to it.

        Raises:
          ValueError: for a wrong shape, or NaN or infinite values.
          TypeError: for a non-numeric array.
        """
        x = self._check(x)
        rows, runs = self._rows(x)
        out = np.empty((rows.shape[0], self._weights.shape[1], self.config.num_partitions),
                       dtype=np.int64)
        _address_kernel(rows, runs, *self._addressing, out)
        out = out.reshape(x.shape[:-1] + out.shape[1:])
        return out if self.num_outputs else out[..., 0, :]

    def predict(self, x) -> np.ndarray:
        """The output for each input: the average of the P elements it addresses.

        Args:
          x: inputs (B, ..., d); values outside the box clip to it.

        Returns:
          float64 (B, ...), or (B, ..., K) with outputs.
        """
        x = self._check(x)
        rows, runs = self._rows(x)
        out = np.empty((rows.shape[0], self._weights.shape[1]))
        _predict_kernel(rows, runs, *self._addressing, self._flat, self._base, out)
        out = out.reshape(x.shape[:-1] + out.shape[1:])
        return out if self.num_outputs else out[..., 0]

    def update(self, x, target, learning_rate, output=None) -> np.ndarray:
        """LMS steps toward `target` at `x`, one per sample; returns ε = target − prediction.

        Each of the P elements a sample addresses moves by β·ε (an element
        addressed by two of its partitions moves twice, as two sequential
        updates would). If no two of x's partitions share an element, the
        prediction at x moves by exactly β·ε, so β = 1 fits the sample in one
        step. This is tiles3's rule with step size α/P, α = β, and the chapter's
        w ← w + β ε φ(x). The step is `rl.lms.sparse_lms` on `addresses(x)`,
        fused in one compiled pass over the runs.

        With N samples per run, x (B, N, d), each run takes them in order, each
        sample's ε computed just before its own step: exactly N successive calls
        with x[:, n] and target[:, n] (samples that address one element
        accumulate there as those calls would), without their per-call overhead.

        Args:
          x: one input per run, (B, d), or N per run, (B, N, d).
          target: (B,), or (B, N) with N inputs per run.
          learning_rate: β ≥ 0 for every sample, a scalar or one per run (B,);
            0 leaves a run as is.
          output: with outputs, the output each sample updates, int (B,) or (B, N).

        Returns:
          ε, float64 (B,) or (B, N): each sample's error before its step.

        Raises:
          ValueError, TypeError: for bad shapes or values; nothing is changed then.
        """
        x = self._check(x)
        if x.ndim > 3:
            raise ValueError(
                f"x must have shape (B={self.num_runs}, d={self.config.num_dims}) or "
                f"(B, N, d); got {x.shape}"
            )
        samples = x.shape[:-1]
        target = check_targets(target, samples)
        rate = check_learning_rate(learning_rate, self.num_runs)
        output = self._output(output, samples)
        error = np.empty(samples)
        rows = np.ascontiguousarray(x, dtype=float).reshape(-1, x.shape[-1])
        output = output.reshape(-1)
        size = rows.shape[0] * self.config.num_partitions
        if self._saved.size < size:
            self._saved = np.empty(size)
        self._last = None
        failed = _lms_kernel(rows, *self._addressing, output, self._flat, self._base,
                             np.ascontiguousarray(target).reshape(-1), rate, error.reshape(-1),
                             self._saved, self._limit)
        if failed >= 0:
            run, sample = divmod(failed, rows.shape[0] // self.num_runs)
            raise ValueError(
                f"update refused: sample {sample} of run {run} (target "
                f"{target.reshape(-1)[failed]:.4g}, learning_rate {rate[run]:.4g}) would take "
                f"its error or weights beyond the float range (|w| <= {self._limit:.4g}); "
                "nothing was changed")
        self._last = (rows, output)
        return error

    def _undo_update(self):
        """Restores the weights as they were before the last successful `update`."""
        rows, output = self._last
        _restore_kernel(rows, *self._addressing, output, self._flat, self._base, self._saved,
                        rows.shape[0], self.num_runs)
        self._last = None

    def _output(self, output, shape):
        """The output each sample updates, int64 of `shape` (zeros without outputs)."""
        if self.num_outputs is None:
            if output is not None:
                raise ValueError("this CMAC has no outputs; leave output=None")
            return self._no_output if len(shape) == 1 else np.zeros(shape, dtype=np.int64)
        if output is None:
            raise ValueError(f"this CMAC has {self.num_outputs} outputs; pass output, int {shape}")
        output = np.asarray(output)
        if output.dtype.kind not in "iu":
            raise TypeError(f"output must be integers, got dtype {output.dtype}")
        if output.shape != shape:
            raise ValueError(f"output must have shape {shape}, got {output.shape}")
        if output.min() < 0 or output.max() >= self.num_outputs:
            raise ValueError(f"output must lie in [0, {self.num_outputs}), got {output}")
        return output.astype(np.int64)

    # -- SVIC's step, fused ----------------------------------------------------

    def count_clipped(self, x) -> np.ndarray:
        """How many inputs of each run lie outside the box [lower, upper] (and so
        are clipped to its edge), int64 (B,).

        Args:
          x: inputs (B, ..., d).
        """
        x = self._check(x)
        rows, runs = self._rows(x)
        outside = ((rows < self._lower) | (rows > np.asarray(self.config.upper))).any(axis=1)
        return np.bincount(runs[outside], minlength=self.num_runs).astype(np.int64)

    def td_update(self, x, output, reward, discount, x_next, learning_rate, active=None,
                  traces=None, trace_decay=None):
        """One Q-learning step of each run with outputs (one CMAC per action), fused.

        For each active run b, in one compiled pass (x and x' checked once):

          1. q' = CMAC_i(x'_b) for every output i;
          2. δ = r_b + discount_b · max_i q'_i − CMAC_k(x_b), k = output[b], and
             w_k += β_b δ φ_k(x_b) (as `update` with that target);
          3. q' = CMAC_i(x'_b) again, after the step, for the next decision.

        discount_b is γ times the environment's discount, so a failure (0)
        bootstraps nothing. Inputs outside the box clip to its edge.

        With `traces` (Watkins' Q(λ), accumulating traces), step 2 is instead
        e_b ← trace_decay_b · e_b, e_{b,k}[φ_k(x_b)] += 1, w_b += β_b δ e_b over
        all of run b's storage; trace_decay_b = γλ after a greedy action and 0
        after an exploratory one (Watkins' cut) or at a trial's start.

        Args:
          x: x_t, (B, d); x_next: x_{t+1}, (B, d).
          output: k, the action taken, int (B,).
          reward: r, (B,); discount: γ·discount_t, (B,), each in [0, 1].
          learning_rate: β ≥ 0, a scalar or (B,).
          active: bool (B,), the runs that step (None: all); the others are
            left as they are, with error 0 and q' not computed (0).
          traces: None, or float64 (B, K, M) eligibility traces, C-contiguous,
            changed in place.
          trace_decay: with traces, (B,) factors in [0, 1].

        Returns:
          (error, q_next, clipped): δ (B,); q' after the step, (B, K); and
          whether x'_b lies outside the box, bool (B,).

        Raises:
          ValueError, TypeError: for bad shapes or values; nothing is changed then.
        """
        if self.num_outputs is None:
            raise ValueError("td_update needs a CMAC with outputs (one per action)")
        x, x_next = self._check(x), self._check(x_next)
        shape = (self.num_runs, self.config.num_dims)
        if x.shape != shape or x_next.shape != shape:
            raise ValueError(f"x and x_next must have shape {shape}; got {x.shape} and "
                             f"{x_next.shape}")
        runs = (self.num_runs,)
        output = self._output(output, runs)
        reward = check_targets(reward, runs, "reward")
        discount = _unit_array("discount", discount, self.num_runs)
        rate = check_learning_rate(learning_rate, self.num_runs)
        active = (np.ones(runs, bool) if active is None
                  else _bool_array("active", active, self.num_runs))
        if traces is None:
            if trace_decay is not None:
                raise ValueError("trace_decay needs traces")
            traces, decay = np.empty(0), np.empty(0)
        else:
            if (not isinstance(traces, np.ndarray) or traces.shape != self._weights.shape
                    or traces.dtype != np.float64 or not traces.flags.c_contiguous):
                raise ValueError(f"traces must be a C-contiguous float64 array of shape "
                                 f"{self._weights.shape}")
            decay = _unit_array("trace_decay", trace_decay, self.num_runs)
            traces = traces.reshape(-1)
        error = np.zeros(self.num_runs)
        q_next = np.zeros((self.num_runs, self.num_outputs))
        clipped = np.zeros(self.num_runs, bool)
        _td_kernel(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(x_next, dtype=float),
                   *self._addressing, np.asarray(self.config.upper), self._flat, self._base,
                   output, reward, discount, rate, active, traces, decay, error, q_next, clipped)
        return error, q_next, clipped

    # -- collisions and persistence ------------------------------------------

    def collisions(self) -> np.ndarray:
        """Regions that share their storage element with another region, per run.

        Each region (t, c) is addressed through an input in it, the middle of
        the quantum q_i = max(c_i·P − k_{t,i}, 0).

        Returns:
          int64 (B,), or (B, K) with outputs; 0 everywhere when `collision_free`.
        """
        config = self.config
        k = self._weights.shape[1]
        counts = np.zeros((self._num_hashes, k), dtype=np.int64)
        if not config.collision_free:
            grids = np.meshgrid(*[np.arange(r + 1) for r in config.resolution], indexing="ij")
            coords = np.stack([g.ravel() for g in grids], axis=-1)  # (G, d)
            levels = np.maximum(coords * config.num_partitions
                                - config.partition_offsets()[:, None, :], 0)  # (P, G, d)
            inputs = (self._lower + (levels.reshape(-1, config.num_dims) + 0.5) / self._scale)
            partition = np.repeat(np.arange(config.num_partitions), coords.shape[0])
            elements = np.empty((inputs.shape[0], k, config.num_partitions), dtype=np.int64)
            for r in range(self._num_hashes):
                runs = np.full(inputs.shape[0], r)
                _address_kernel(inputs, runs, *self._addressing, elements)
                for j in range(k):
                    per_element = np.bincount(elements[np.arange(inputs.shape[0]), j, partition],
                                              minlength=config.num_storage)
                    counts[r, j] = per_element[per_element > 1].sum()
        counts = np.broadcast_to(counts, (self.num_runs, k)).copy()
        return counts if self.num_outputs else counts[:, 0]

    def to_dict(self) -> dict:
        return {"kind": "CMAC", "config": self.config.to_dict(),
                "num_runs": self.num_runs, "num_outputs": self.num_outputs}

    def save(self, path):
        """Writes the configuration and weights as one bundle (`rl.io.save_bundle`):
        `<path>.json`, naming `<path>.<digest>.npz`; returns both paths.

        A failed save leaves the previous one loadable. A trailing .json or .npz on
        `path` is dropped; other dots belong to the name ("run_beta0.1" writes
        run_beta0.1.json).
        """
        return save_bundle(_bundle_path(path), self.to_dict(), {"weights": self.weights})

    @classmethod
    def load(cls, path) -> "CMAC":
        """Reads a CMAC written by `save`; any fault is a ValueError naming the file."""
        data, arrays, json_path = _read(path, "CMAC")
        with _blame(json_path):
            _expect_names(arrays, ["weights"])
            config = CMACConfig.from_dict(data["config"])
            _expect_shape("weights", arrays["weights"],
                          _weights_shape(config, data["num_runs"], data["num_outputs"]))
            cmac = cls(config, data["num_runs"], data["num_outputs"])
            cmac.weights = arrays["weights"]
        return cmac


def check_size(config: CMACConfig, num_runs: int = 1, num_outputs=None) -> int:
    """Raises ValueError if a `CMAC` of these settings would need address tables over
    256 MiB or weights over 4 GiB; returns the number of hash sets it holds."""
    k = num_outputs or 1
    hashes = num_runs if config.hash_per_run and not config.collision_free else 1
    table_bytes = (8 * hashes * k * config.num_partitions
                   * sum(config.num_partitions * r + 1 for r in config.resolution))
    if table_bytes > _MAX_TABLE_BYTES:
        raise ValueError(
            f"address tables would take {table_bytes / 2**20:.0f} MiB (limit "
            f"{_MAX_TABLE_BYTES / 2**20:.0f}); share the hash across runs "
            "(hash_per_run=False), or use fewer partitions or a coarser resolution"
        )
    weight_bytes = 8 * num_runs * k * config.num_storage
    if weight_bytes > _MAX_WEIGHT_BYTES:
        raise ValueError(f"weights would take {weight_bytes / 2**30:.1f} GiB (limit "
                         f"{_MAX_WEIGHT_BYTES / 2**30:.0f}); use fewer runs, outputs or "
                         "storage elements")
    return hashes


def _address_table(config, hashes, k):
    """The address table T (P, columns), uint64, and column offsets (d, H, K), int64.

    Column columns[i, r, k] + q of T holds, for each partition t, the term
    a_{t,i}·c_{t,i}(q) of run r's and output k's hash (dimension 0's terms also
    hold a_{t,0}), so summing the d columns that x's levels pick gives h_t(c).
    Collision-free, the terms number the regions instead, shared by all runs
    and outputs.
    """
    coordinates = [_coordinates(config, i) for i in range(config.num_dims)]  # (P, Q_i)
    widths = [c.shape[1] for c in coordinates]
    if config.collision_free:
        sizes = [r + 1 for r in config.resolution]
        strides = np.cumprod([1] + sizes[:0:-1])[::-1]
        terms = [c * stride for c, stride in zip(coordinates, strides)]
        terms[0] = terms[0] + (np.arange(config.num_partitions) * int(np.prod(sizes)))[:, None]
        table = np.concatenate(terms, axis=1).astype(np.uint64)
        starts = np.cumsum([0] + widths[:-1])
        return table, np.broadcast_to(starts[:, None, None], (config.num_dims, 1, k)).copy()
    keys = np.stack([np.stack([hash_keys(config, r, j) for j in range(k)])
                     for r in range(hashes)])  # (H, K, P, d+1)
    blocks = []
    for i, c in enumerate(coordinates):
        term = keys[..., i + 1, None] * c.astype(np.uint64)  # (H, K, P, Q_i)
        if i == 0:
            term += keys[..., 0, None]
        blocks.append(term.transpose(2, 0, 1, 3).reshape(config.num_partitions, -1))
    table = np.ascontiguousarray(np.concatenate(blocks, axis=1))
    starts = np.cumsum([0] + [hashes * k * w for w in widths[:-1]])
    columns = (starts[:, None, None]
               + np.arange(hashes * k).reshape(1, hashes, k) * np.asarray(widths)[:, None, None])
    return table, columns


@numba.njit(cache=True, inline="always")
def _locate(x, lower, scale, top, columns, r, k, column):
    """Fills column[i] with the table column of x's level q_i = ⌊P·u_i⌋ (clipped)."""
    for i in range(x.shape[0]):
        u = min(max((x[i] - lower[i]) * scale[i], 0.0), top[i])
        column[i] = columns[i, r, k] + np.int64(u)  # truncation is the floor: u >= 0


@numba.njit(cache=True, inline="always")
def _element(table, column, t, mode, shift, storage):
    """Partition t's element: h_t = Σ_i T[t, column_i], then ⌊(h_t >> 32)·M / 2^32⌋.

    For M = 2^m that is h_t >> (64 − m); collision-free, h_t is the region's number.
    """
    h = table[t, column[0]]
    for i in range(1, column.shape[0]):
        h += table[t, column[i]]
    if mode == _SHIFT:
        h >>= shift
    elif mode == _FASTRANGE:
        h = ((h >> shift) * storage) >> shift
    return np.int64(h)


@numba.njit(cache=True)
def _address_kernel(x, runs, lower, scale, top, table, columns, mode, shift, storage, out):
    """out[n, k, t]: the element partition t of output k addresses for x[n] of run runs[n]."""
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            for t in range(out.shape[2]):
                out[n, k, t] = _element(table, column, t, mode, shift, storage)


@numba.njit(cache=True)
def _predict_kernel(x, runs, lower, scale, top, table, columns, mode, shift, storage,
                    weights, base, out):
    """out[n, k]: the average of the P elements output k of run runs[n] addresses for x[n]."""
    column = np.empty(x.shape[1], np.int64)
    num_partitions = table.shape[0]
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            start = base[runs[n], k]
            total = 0.0
            for t in range(num_partitions):
                total += weights[start + _element(table, column, t, mode, shift, storage)]
            out[n, k] = total * inverse


@numba.njit(cache=True)
def _lms_kernel(x, lower, scale, top, table, columns, mode, shift, storage, output,
                weights, base, target, rate, error, saved, limit):
    """`CMAC.update` on N samples of each of B runs, x (B·N, d) run by run: per run b,
    sample after sample, ε = target − prediction, then each addressed element += β_b ε.

    The elements are moved one partition after another, as `rl.lms.sparse_lms` does;
    their values before sample n are saved at saved[n·P:(n+1)·P]. If ε or a moved
    element leaves [−limit, limit], every sample so far is undone and the kernel
    returns the sample's index; otherwise −1.
    """
    num_dims = x.shape[1]
    num_samples = x.shape[0] // rate.shape[0]
    num_partitions = table.shape[0]
    column = np.empty(num_dims, np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            value = weights[element[t]]
            saved[n * num_partitions + t] = value
            total += value
        e = target[n] - total * inverse
        error[n] = e
        step = rate[b] * e
        for t in range(num_partitions):
            weights[element[t]] += step
        bad = not np.isfinite(e)
        for t in range(num_partitions):
            bad |= not abs(weights[element[t]]) <= limit
        if bad:
            _restore_kernel(x, lower, scale, top, table, columns, mode, shift, storage,
                            output, weights, base, saved, n + 1, rate.shape[0])
            return n
    return -1


@numba.njit(cache=True)
def _restore_kernel(x, lower, scale, top, table, columns, mode, shift, storage, output,
                    weights, base, saved, count, num_runs):
    """Undoes samples count − 1, …, 0 of `_lms_kernel`, last first, from `saved`."""
    num_samples = x.shape[0] // num_runs
    num_partitions = table.shape[0]
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(count - 1, -1, -1):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        for t in range(num_partitions - 1, -1, -1):
            weights[start + _element(table, column, t, mode, shift, storage)] = \
                saved[n * num_partitions + t]


def _unit_array(name, value, num_runs):
    """`value` as float64 (B,) in [0, 1], from a scalar or (B,)."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be real numbers, got {value!r}")
    if array.shape not in ((), (num_runs,)):
        raise ValueError(f"{name} must be a scalar or have shape ({num_runs},), got {array.shape}")
    array = np.broadcast_to(array.astype(float), (num_runs,))
    if not ((array >= 0) & (array <= 1)).all():
        raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
    return np.ascontiguousarray(array)


def _bool_array(name, value, num_runs):
    array = np.asarray(value)
    if array.dtype != bool or array.shape != (num_runs,):
        raise ValueError(f"{name} must be bool of shape ({num_runs},), got {array.dtype} "
                         f"of shape {array.shape}")
    return array


@numba.njit(cache=True, inline="always")
def _value(x, lower, scale, top, table, columns, r, k, column, mode, shift, storage,
           weights, start):
    """CMAC_k(x) of one run: the average of the P elements from `start` that x addresses."""
    _locate(x, lower, scale, top, columns, r, k, column)
    total = 0.0
    for t in range(table.shape[0]):
        total += weights[start + _element(table, column, t, mode, shift, storage)]
    return total * (1.0 / table.shape[0])


@numba.njit(cache=True)
def _td_kernel(x, x_next, lower, scale, top, table, columns, mode, shift, storage, upper,
               weights, base, output, reward, discount, rate, active, traces, decay,
               error, q_next, clipped):
    """`CMAC.td_update`: per active run, q' at x', δ, the step on output k at x, q' again."""
    num_dims = x.shape[1]
    num_outputs = q_next.shape[1]
    num_partitions = table.shape[0]
    column = np.empty(num_dims, np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    span = weights.shape[0] // x.shape[0]  # K·M elements per run
    for b in range(x.shape[0]):
        if not active[b]:
            continue
        r = b if per_run else 0
        outside = False
        for i in range(num_dims):
            if x_next[b, i] < lower[i] or x_next[b, i] > upper[i]:
                outside = True
        clipped[b] = outside
        best = -np.inf
        for k in range(num_outputs):
            v = _value(x_next[b], lower, scale, top, table, columns, r, k, column, mode, shift,
                       storage, weights, base[b, k])
            if v > best:
                best = v
        k = output[b]
        _locate(x[b], lower, scale, top, columns, r, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            total += weights[element[t]]
        delta = reward[b] + discount[b] * best - total * inverse
        error[b] = delta
        step = rate[b] * delta
        if traces.shape[0] > 0:
            first = b * span
            for m in range(first, first + span):
                traces[m] *= decay[b]
            for t in range(num_partitions):
                traces[element[t]] += 1.0
            for m in range(first, first + span):
                weights[m] += step * traces[m]
        else:
            for t in range(num_partitions):
                weights[element[t]] += step
        for k in range(num_outputs):
            q_next[b, k] = _value(x_next[b], lower, scale, top, table, columns, r, k, column,
                                  mode, shift, storage, weights, base[b, k])


def _bundle_path(path):
    """`path` without a trailing .json or .npz: the name of its bundle."""
    path = pathlib.Path(path)
    return path.with_name(path.stem) if path.suffix in (".json", ".npz") else path


def _read(path, kind):
    """Loads the bundle at `path`, checking that it describes a `kind`; returns
    (metadata, arrays, the JSON's path)."""
    path = _bundle_path(path)
    json_path = path.with_name(path.name + ".json")
    data, arrays = load_bundle(json_path)
    found = data.get("kind")
    if found != kind or not {"config", "num_runs", "num_outputs"} <= set(data):
        raise ValueError(f"{json_path} must describe a {kind}; it describes {found!r}")
    return data, arrays, json_path


@contextlib.contextmanager
def _blame(json_path):
    """Re-raises a TypeError, ValueError or OverflowError as a ValueError naming the file."""
    try:
        yield
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{json_path} does not describe a valid model: {error}") from None


def _weights_shape(config, num_runs, num_outputs):
    """The weights' shape for these settings (checked first, so nothing big is allocated
    for a file that does not fit)."""
    for name, value in (("num_runs", num_runs), ("num_outputs", num_outputs)):
        if value is not None and not (is_integer(value) and value >= 1):
            raise ValueError(f"{name} must be an int >= 1, got {value!r}")
    if num_runs is None:
        raise ValueError("num_runs must be an int >= 1, got None")
    return (num_runs,) + (() if num_outputs is None else (num_outputs,)) + (config.num_storage,)


def _expect_names(arrays, names):
    if sorted(arrays) != sorted(names):
        raise ValueError(f"the arrays must be {sorted(names)}, got {sorted(arrays)}")


def _expect_shape(name, array, shape):
    if array.shape != shape:
        raise ValueError(f"array {name!r} must have shape {shape}, got {array.shape}")
