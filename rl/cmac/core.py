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
the terms a_{t,i}·c_{t,i}(q_i) are tabulated once per (q_i, t): the CMAC's
`address_table` (`rl.cmac.kernels.address_table`, built once from the config's
quantization and offsets and the hash keys here). Addressing an input is then one table
look-up and one add per dimension. Addressing, prediction and the LMS and TD steps are
compiled loops over runs and inputs (numba, `rl.cmac.kernels`), so that small batches
pay no per-sample overhead; their arguments are checked in `rl.cmac.checks`, and
`rl.cmac.files` reads saved CMACs back.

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

import dataclasses
import math

import numpy as np

from rl.cmac.checks import (check_counts, check_initial_value, check_inputs, check_layout,
                            check_runs, check_samples, check_size, check_traces,
                            check_transition, check_weights)
from rl.cmac.files import bundle_path, load_model
from rl.cmac.kernels import (address_kernel, address_table, lms_kernel,
                             predict_kernel, restore_kernel, td_kernel)
from rl.common.fields import known_fields
from rl.common.io import save_bundle

OFFSETS = ("asymmetric", "uniform")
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
        for name, value in check_layout(self, OFFSETS).items():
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

    def quantization(self):
        """Step 1's (lower, scale, top), float64 (d,) each: P·u_i = (x_i − lower_i)·scale_i,
        clipped to [0, top_i], top_i = P·resolution_i; its floor is the level q_i."""
        lower = np.asarray(self.lower)
        top = self.num_partitions * np.asarray(self.resolution, dtype=float)
        return lower, top / (np.asarray(self.upper) - lower), top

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
        return cls(**known_fields(cls, data))


def hash_keys(config: CMACConfig, run: int, output: int) -> np.ndarray:
    """The keys a_{t,i} of one run's and output's hash functions, uint64 (P, d+1).

    Drawn from `numpy.random.SeedSequence((hash_seed, run, output))`, whose
    output is fixed across processes, platforms and numpy versions; so run r's
    hash functions do not depend on how many runs the batch holds.
    """
    seed = np.random.SeedSequence((config.hash_seed, run, output))
    size = config.num_partitions * (config.num_dims + 1)
    return seed.generate_state(size, dtype=np.uint64).reshape(config.num_partitions, -1)


def _region_inputs(config, addresses):
    """An input in each region (t, c), the middle of the quantum q_i = max(c_i·P − k_{t,i}, 0):
    float64 (P·G, d) for the G regions of each partition, and each one's partition t."""
    grids = np.meshgrid(*[np.arange(r + 1) for r in config.resolution], indexing="ij")
    coords = np.stack([g.ravel() for g in grids], axis=-1)  # (G, d)
    levels = np.maximum(coords * config.num_partitions
                        - config.partition_offsets()[:, None, :], 0)  # (P, G, d)
    inputs = addresses.lower + (levels.reshape(-1, config.num_dims) + 0.5) / addresses.scale
    return inputs, np.repeat(np.arange(config.num_partitions), coords.shape[0])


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
      address_table: the tabulated addressing the kernels read; read-only.
    """

    def __init__(self, config: CMACConfig, num_runs: int = 1, num_outputs=None,
                 initial_value: float = 0.0):
        if not isinstance(config, CMACConfig):
            raise TypeError(f"config must be a CMACConfig, got {type(config).__name__}")
        self.config = config
        self.num_runs, self.num_outputs = check_counts(num_runs, num_outputs)
        # |w| <= max float / P: the sum of any P elements, and so every prediction, is finite.
        self._limit = _FLOAT_MAX / config.num_partitions
        initial_value = check_initial_value(initial_value, self._limit)
        k = self.num_outputs or 1
        hashes = check_size(config, self.num_runs, self.num_outputs)
        # Step 3's keys (hash set r, output j), tabulated with step 1's scale per level.
        keys = None if config.collision_free else np.stack(
            [np.stack([hash_keys(config, r, j) for j in range(k)]) for r in range(hashes)])
        self._addresses = address_table(config, keys, self.num_runs, k)
        self._fields = tuple(self._addresses)  # as the kernels take it (rl.cmac.kernels)
        self._weights = np.full((self.num_runs, k, config.num_storage), initial_value)
        self._flat = self._weights.reshape(-1)  # as the kernels address it
        self._runs = np.arange(self.num_runs)
        # The undo log: `update` saves the values it overwrites in `_saved` (as `lms_kernel`
        # steps), to restore them if it fails, or later with `undo_update` (the last
        # successful update's samples are `_last`).
        self._saved = np.empty(0)
        self._last = None

    @property
    def weights(self) -> np.ndarray:
        return self._weights if self.num_outputs else self._weights[:, 0]

    @weights.setter
    def weights(self, value):
        self.weights[...] = check_weights(value, self.weights.shape, self._limit)

    @property
    def address_table(self):
        """The `rl.cmac.kernels.AddressTable` the kernels address inputs with: the box,
        step 1's scale, step 3's hash terms per level and where each run's and output's
        storage starts. Read-only: its arrays are this CMAC's own."""
        return self._addresses

    # -- addressing -------------------------------------------------------

    def _check(self, x, runs=None):
        return check_inputs(x, self.num_runs if runs is None else runs.size,
                            self.config.num_dims)

    def _rows(self, x, runs=None):
        """Checked x (B, ..., d), or (R, ..., d) of runs `runs` (R,), → rows (N, d)
        float64 and each row's run (N,)."""
        runs = self._runs if runs is None else runs
        rows = np.ascontiguousarray(x.reshape(-1, self.config.num_dims), dtype=float)
        return rows, np.repeat(runs, rows.shape[0] // runs.size)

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
        address_kernel(self._fields, rows, runs, out)
        out = out.reshape(x.shape[:-1] + out.shape[1:])
        return out if self.num_outputs else out[..., 0, :]

    def predict(self, x, runs=None) -> np.ndarray:
        """The output for each input: the average of the P elements it addresses.

        Args:
          x: inputs (B, ..., d), or (R, ..., d) with `runs`; values outside the box
            clip to it.
          runs: None for every run, or R distinct runs whose inputs x holds, in order.

        Returns:
          float64 (B, ...), or (B, ..., K) with outputs (R in place of B with runs).
        """
        runs = None if runs is None else check_runs(runs, self.num_runs)
        x = self._check(x, runs)
        rows, runs = self._rows(x, runs)
        out = np.empty((rows.shape[0], self._weights.shape[1]))
        predict_kernel(self._fields, self._flat, rows, runs, out)
        out = out.reshape(x.shape[:-1] + out.shape[1:])
        return out if self.num_outputs else out[..., 0]

    def update(self, x, target, learning_rate, output=None) -> np.ndarray:
        """LMS steps toward `target` at `x`, one per sample; returns ε = target − prediction.

        Each of the P elements a sample addresses moves by β·ε (an element
        addressed by two of its partitions moves twice, as two sequential
        updates would). If no two of x's partitions share an element, the
        prediction at x moves by exactly β·ε, so β = 1 fits the sample in one
        step. This is tiles3's rule with step size α/P, α = β, and the chapter's
        w ← w + β ε φ(x). The step is `rl.cmac.lms.sparse_lms` on `addresses(x)`,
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
        samples, shape = check_samples(self._check(x), target, learning_rate, output,
                                       self.config.num_dims, self.num_outputs)
        error = np.empty(shape)
        size = samples.x.shape[0] * self.config.num_partitions
        if self._saved.size < size:
            self._saved = np.empty(size)
        self._last = None
        failed = lms_kernel(self._fields, self._flat, tuple(samples), error.reshape(-1),
                            self._saved, self._limit)
        if failed >= 0:
            run, sample = divmod(failed, samples.x.shape[0] // self.num_runs)
            raise ValueError(
                f"update refused: sample {sample} of run {run} (target "
                f"{samples.target[failed]:.4g}, learning_rate {samples.rate[run]:.4g}) would "
                f"take its error or weights beyond the float range (|w| <= {self._limit:.4g}); "
                "nothing was changed")
        self._last = samples
        return error

    def undo_update(self):
        """Restores the weights as they were before the last successful `update` (a
        multiresolution stack undoes its coarser levels so when a finer one refuses).

        Raises:
          ValueError: if no successful `update` is there to undo (none since the last
            undo, or the last update refused).
        """
        if self._last is None:
            raise ValueError("no update to undo: undo_update restores the last successful "
                             "update, once")
        restore_kernel(self._fields, self._flat, tuple(self._last), self._saved,
                       self._last.x.shape[0])
        self._last = None

    # -- SVIC's step, fused ----------------------------------------------------

    def count_clipped(self, x) -> np.ndarray:
        """How many inputs of each run lie outside the box [lower, upper] (and so
        are clipped to its edge), int64 (B,).

        Args:
          x: inputs (B, ..., d).
        """
        x = self._check(x)
        rows, runs = self._rows(x)
        outside = ((rows < self._addresses.lower) | (rows > self._addresses.upper)).any(axis=1)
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
        step = check_transition((self.num_runs, self.config.num_dims), self.num_outputs,
                                x, output, reward, discount, x_next, learning_rate, active)
        traces, decay = check_traces(traces, trace_decay, self._weights.shape)
        error = np.zeros(self.num_runs)
        q_next = np.zeros((self.num_runs, self.num_outputs))
        clipped = np.zeros(self.num_runs, bool)
        td_kernel(self._fields, self._flat, tuple(step), traces, decay, error, q_next,
                  clipped)
        return error, q_next, clipped

    # -- collisions and persistence ------------------------------------------

    def collisions(self) -> np.ndarray:
        """Regions that share their storage element with another region, per run.

        Each region (t, c) is addressed through an input in it (`_region_inputs`).

        Returns:
          int64 (B,), or (B, K) with outputs; 0 everywhere when `collision_free`.
        """
        config = self.config
        k = self._weights.shape[1]
        hashes = self._addresses.columns.shape[1]
        counts = np.zeros((hashes, k), dtype=np.int64)
        if not config.collision_free:
            inputs, partition = _region_inputs(config, self._addresses)
            elements = np.empty((inputs.shape[0], k, config.num_partitions), dtype=np.int64)
            for r in range(hashes):
                address_kernel(self._fields, inputs, np.full(inputs.shape[0], r), elements)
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
        """Writes the configuration and weights as one bundle (`rl.common.io.save_bundle`):
        `<path>.json`, naming `<path>.<digest>.npz`; returns both paths.

        A failed save leaves the previous one loadable. A trailing .json or .npz on
        `path` is dropped; other dots belong to the name ("run_beta0.1" writes
        run_beta0.1.json).
        """
        return save_bundle(bundle_path(path), self.to_dict(), {"weights": self.weights})

    @classmethod
    def load(cls, path) -> "CMAC":
        """Reads a CMAC written by `save`; any fault is a ValueError naming the file."""
        def build(config, num_runs, num_outputs, arrays):
            cmac = cls(config, num_runs, num_outputs)
            cmac.weights = arrays["weights"]
            return cmac
        return load_model(path, "CMAC", CMACConfig.from_dict,
                          lambda config: {"weights": config}, build)
