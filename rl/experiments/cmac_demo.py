"""CMAC demonstrations: hashing collisions, offsets, multiresolution, drift, TD(0).

Each demonstration runs B seeds in lockstep, one CMAC weight set per seed; where
storage is hashed (fewer elements than regions), each seed has its own hash functions,
and the report says which demonstrations hash (with the defaults only the storage
sweep). Targets are observed with white Gaussian noise, y'(x) = y(x) + v, and errors
are the RMSE against y on a grid (`cmac_fit`). The report's prose and figures are in
`cmac_demo_report`.

    results = run(DemoConfig(seeds=2, storage_max=256))
    write(results, "out/cmac_demo")   # storage, offsets, multiresolution, drift: .csv, .png;
                                      # td.csv, report.md
"""

import dataclasses
import pathlib
import time

import numpy as np

import tasks
from rl.common import io
from rl.cmac import CMAC, CMACConfig, check_size
from rl.experiments import cmac_demo_report, summary, taxicab
from rl.experiments.cmac_fit import GRID_POINTS, grid, rmse, target_1d, target_2d, unit_box
from rl.cmac.multiresolution import MultiresolutionCMAC, MultiresolutionConfig, Parallel, Staged
from rl.cmac.td import TabularValues, TD0Config, learn_values

MAX_STORAGE = 1 << 31  # CMACConfig's limit on num_storage
TEST_POINTS = {**GRID_POINTS, 3: 13}  # test grid points per axis, by dimension
OFFSETS = ("asymmetric", "uniform")


@dataclasses.dataclass(frozen=True)
class DemoConfig:
    """Every setting of the demonstrations; the defaults are the reported run."""

    seeds: int = 8
    noise: float = 0.1
    num_partitions: int = 8
    learning_rate: float = 0.1
    # Storage sweep: 1-D and 2-D targets at a fixed resolution, M doubling from
    # storage_min to storage_max.
    storage_min: int = 16
    storage_max: int = 4096
    resolution_1d: int = 32
    resolution_2d: int = 16
    samples_1d: int = 20_000
    samples_2d: int = 30_000
    # Offsets: asymmetric against uniform, collision-free, on plane waves
    # sin 2π(k·x) in many directions (the offsets' geometry favours some), 2-D and 3-D.
    offset_samples: int = 3000
    offset_learning_rate: float = 0.5
    offset_directions: int = 8
    resolution_3d: int = 8
    # Vanilla against multiresolution, 2-D; levels 2, 4, 8, 16 regions per dimension.
    multiresolution_samples: int = 20_000
    coarsest: int = 2
    num_levels: int = 4
    level_storage: int = 4096
    staged_learning_rate: float = 0.5
    parallel_learning_rate: float = 0.2
    parallel_ratio: float = 0.5
    # Drift: y = sin(2π(x − t/period)) in 1-D; staged stages end at a third of the run.
    drift_steps: int = 30_000
    drift_period: int = 100_000
    # TD(0) on the taxicab, the optimal policy at γ = 0.4.
    td_steps: int = 20_000
    td_runs: int = 4

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not isinstance(value, field.type) or isinstance(value, bool):
                raise TypeError(f"{field.name} must be {field.type.__name__}, got {value!r}")
            if field.type is int and value < 1:
                raise ValueError(f"{field.name} must be >= 1, got {value!r}")
            if field.type is float and not 0 <= value <= 1:
                raise ValueError(f"{field.name} must lie in [0, 1], got {value!r}")
        for name in ("storage_min", "storage_max", "level_storage"):
            if getattr(self, name) > MAX_STORAGE:
                raise ValueError(f"{name} must be <= {MAX_STORAGE} (2**31), got "
                                 f"{getattr(self, name)}")
        if self.td_runs > 1000:
            raise ValueError(f"td_runs must be <= 1000, got {self.td_runs}")
        if self.storage_max < self.storage_min:
            raise ValueError(f"storage_max ({self.storage_max}) must be >= storage_min "
                             f"({self.storage_min})")
        for name in ("staged_learning_rate", "parallel_learning_rate"):
            if getattr(self, name) == 0:
                raise ValueError(f"{name} must lie in (0, 1], got 0.0")
        if not 0 < self.parallel_ratio < 1:
            raise ValueError(f"parallel_ratio must lie in (0, 1) (finer levels learn slower), "
                             f"got {self.parallel_ratio!r}")
        # A staged level learns for samples // num_levels steps (drift: in a third of the steps).
        for name, least in (("multiresolution_samples", self.num_levels),
                            ("drift_steps", 3 * self.num_levels)):
            if getattr(self, name) < least:
                raise ValueError(f"{name} must be >= {least} (num_levels = {self.num_levels}), "
                                 f"got {getattr(self, name)}")

        self._check_layouts()

    def _check_layouts(self):
        """Builds every CMAC layout the demonstrations use and checks its size, so that a
        setting that cannot run fails here, naming the settings behind the layout."""
        layouts = [(f"resolution_{dims}d, num_partitions, seeds, storage_max",
                    lambda dims=dims, m=m: [self.storage_layout(dims, m)])
                   for dims in (1, 2) for m in self.storage]
        layouts += [(f"resolution_{dims}d, num_partitions",
                     lambda dims=dims: [self.offsets_layout(dims)]) for dims in (2, 3)]
        layouts += [("coarsest, num_levels, num_partitions, level_storage, seeds",
                     lambda: self.multiresolution_stack().levels),
                    ("coarsest, num_levels", lambda: self.drift_stack().levels)]
        for names, make in layouts:
            try:
                for layout in make():
                    check_size(layout, self.seeds)
            except (TypeError, ValueError) as error:
                raise ValueError(f"{names}: {error}") from None

    @property
    def storage(self) -> tuple:
        """M of the sweep: storage_min, doubling while at most storage_max."""
        sizes = [self.storage_min]
        while sizes[-1] * 2 <= self.storage_max:
            sizes.append(sizes[-1] * 2)
        return tuple(sizes)

    def storage_layout(self, dims, storage):
        """The storage sweep's CMAC: M = `storage` elements, hashed per seed."""
        return unit_box(dims, getattr(self, f"resolution_{dims}d"),
                        num_partitions=self.num_partitions, num_storage=storage,
                        hash_per_run=True, hash_seed=storage)

    def offsets_layout(self, dims, offsets="asymmetric"):
        """The offsets comparison's CMAC: an element for every region."""
        resolution = getattr(self, f"resolution_{dims}d")
        regions = unit_box(dims, resolution, num_partitions=self.num_partitions).num_regions
        return unit_box(dims, resolution, num_partitions=self.num_partitions,
                        num_storage=regions, offsets=offsets)

    def multiresolution_stack(self):
        """The 2-D stack of levels coarsest, 2·coarsest, ... against a vanilla CMAC."""
        return MultiresolutionConfig.geometric(
            (0.0, 0.0), (1.0, 1.0), self.coarsest, self.num_levels,
            num_partitions=self.num_partitions, num_storage=self.level_storage,
            hash_per_run=True)

    def drift_stack(self):
        """The 1-D stack that follows the drifting target."""
        return MultiresolutionConfig.geometric((0.0,), (1.0,), self.coarsest, self.num_levels,
                                               num_partitions=4, num_storage=1024,
                                               hash_per_run=True)

    @property
    def total_steps(self):
        """The learning steps of all the demonstrations (for a progress bar)."""
        return (len(self.storage) * (self.samples_1d + self.samples_2d)
                + 2 * len(OFFSETS) * self.offset_directions * self.offset_samples
                + 3 * self.multiresolution_samples + 2 * self.drift_steps
                + 2 * self.td_steps)


def plane_waves(dims, count):
    """Wave vectors k (count, dims), |k| = 1.5 periods across the box: evenly spread
    angles in 2-D, random directions (seeded) in 3-D."""
    if dims == 2:
        angles = np.pi * np.arange(count) / count
        directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    else:
        directions = np.random.default_rng(5).standard_normal((count, dims))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return 1.5 * directions


def checkpoints(samples, count=16):
    """About `count` sample counts from 10 to `samples`, geometrically spaced."""
    return sorted(set(np.unique(np.geomspace(10, samples, count).astype(int)).tolist()))


def learn(model, target, samples, rates, noise, rng, test, at, progress):
    """Trains on noisy samples of `target`; returns {samples seen: RMSE per seed}."""
    runs, dims = test.shape[0], test.shape[-1]
    curve = {}
    for t in range(samples):
        x = rng.random((runs, dims))
        model.update(x, target(x) + noise * rng.standard_normal(runs), rates(t))
        if t + 1 in at:
            curve[t + 1] = rmse(model, target, test)
        progress(1)
    return curve


def storage_sweep(config, progress):
    """RMSE and collisions against storage M, 1-D and 2-D: {(dims, M): {"rmse",
    "colliding" (per seed), "regions"}}, and seed 0's 1-D fit {M: prediction}."""
    results, fits = {}, {}
    cases = ((1, config.samples_1d, target_1d), (2, config.samples_2d, target_2d))
    for dims, samples, target in cases:
        test = grid(dims, config.seeds)
        for storage in config.storage:
            layout = config.storage_layout(dims, storage)
            cmac = CMAC(layout, config.seeds)
            rng = np.random.default_rng([dims, storage])
            error = learn(cmac, target, samples, lambda t: config.learning_rate, config.noise,
                          rng, test, {samples}, progress)[samples]
            results[dims, storage] = {"rmse": error, "regions": layout.num_regions,
                                      "colliding": cmac.collisions() / layout.num_regions}
            if dims == 1:
                fits[storage] = cmac.predict(test)[0]
    return results, fits


def offsets_comparison(config, progress):
    """Asymmetric against uniform offsets, collision-free, on plane waves in many
    directions: {"curves": {(dims, direction, offsets): {samples: RMSE per seed}},
    "at": the sample counts, "waves": {dims: wave vectors}}."""
    at = sorted({config.offset_samples // 10, config.offset_samples // 3, config.offset_samples})
    curves, waves = {}, {}
    for dims in (2, 3):
        test = grid(dims, config.seeds, TEST_POINTS[dims])
        waves[dims] = plane_waves(dims, config.offset_directions)
        for direction, k in enumerate(waves[dims]):
            def target(x, k=k):
                return np.sin(2 * np.pi * x @ k)
            for offsets in OFFSETS:
                rng = np.random.default_rng([dims, direction])  # the same samples for both
                curves[dims, direction, offsets] = learn(
                    CMAC(config.offsets_layout(dims, offsets), config.seeds), target,
                    config.offset_samples, lambda t: config.offset_learning_rate,
                    config.noise, rng, test, set(at), progress)
    return {"curves": curves, "at": at, "waves": waves}


def multiresolution_comparison(config, progress):
    """Vanilla CMAC at the finest resolution against staged and parallel stacks, 2-D:
    {"curves": {method: {samples: RMSE per seed}}, "at", "staged", "parallel", "stack"}."""
    samples = config.multiresolution_samples
    stack = config.multiresolution_stack()
    finest = stack.levels[-1]
    staged = Staged(samples // config.num_levels, config.staged_learning_rate)
    parallel = Parallel(config.parallel_learning_rate, config.parallel_ratio)
    methods = {
        f"vanilla ({finest.resolution[0]}², β = {config.learning_rate})":
            (CMAC(finest, config.seeds), lambda t: config.learning_rate),
        "multiresolution, staged": (MultiresolutionCMAC(stack, config.seeds),
                                    lambda t: staged.rates(t, config.num_levels)),
        "multiresolution, parallel": (MultiresolutionCMAC(stack, config.seeds),
                                      lambda t: parallel.rates(t, config.num_levels)),
    }
    test = grid(2, config.seeds)
    at = checkpoints(samples)
    curves = {}
    for name, (model, rates) in methods.items():
        rng = np.random.default_rng(11)  # the same samples for every method
        curves[name] = learn(model, target_2d, samples, rates, config.noise, rng, test, set(at),
                             progress)
    return {"curves": curves, "at": at, "staged": staged, "parallel": parallel, "stack": stack}


def drift_comparison(config, progress):
    """A slowly drifting 1-D target: staged stacks freeze, parallel stacks follow.
    {"curves": {method: {step: RMSE per seed}}, "end_of_stages", "stack"}."""
    steps, period = config.drift_steps, config.drift_period
    stack = config.drift_stack()
    staged = Staged(steps // (3 * config.num_levels), config.staged_learning_rate)
    parallel = Parallel(config.parallel_learning_rate, config.parallel_ratio)
    methods = {"staged": (MultiresolutionCMAC(stack, config.seeds), staged),
               "parallel": (MultiresolutionCMAC(stack, config.seeds), parallel)}
    test = grid(1, config.seeds)
    every = max(steps // 60, 1)
    curves = {name: {} for name in methods}
    for name, (model, schedule) in methods.items():
        rng = np.random.default_rng(13)
        for t in range(steps):
            def target(x, t=t):
                return np.sin(2 * np.pi * (x[..., 0] - t / period))
            x = rng.random((config.seeds, 1))
            model.update(x, target(x) + config.noise * rng.standard_normal(config.seeds),
                         schedule.rates(t, config.num_levels))
            if (t + 1) % every == 0:
                curves[name][t + 1] = rmse(model, target, test)
            progress(1)
    return {"curves": curves, "end_of_stages": staged.steps_per_level * config.num_levels,
            "stack": stack}


def td_on_taxicab(config, progress):
    """TD(0) of the taxicab's optimal policy at γ = 0.4, tabular and CMAC, against V^η:
    {"plan": policy iteration's, "values": {approximator: V (runs, states)}, "td"}."""
    td = TD0Config(discount=0.4, learning_rate=1.0, decay=20.0, steps=config.td_steps)
    env, plan = taxicab.solved(td.discount)
    runs = config.td_runs
    # Two regions across three towns: neighbouring towns share storage elements.
    cmac = CMAC(CMACConfig((-0.5,), (2.5,), 2, num_partitions=4, num_storage=64), runs)
    learners = {"tabular": (TabularValues(env.num_states, runs), None,
                            np.repeat(np.arange(3)[None], runs, 0)),
                "CMAC (town index as input, 2 regions, 4 partitions)":
                    (cmac, lambda s: s[:, None].astype(float),
                     np.repeat(np.arange(3.0)[None, :, None], runs, 0))}
    values = {}
    for name, (learner, encode, states) in learners.items():
        envs = [tasks.load("howard", "taxicab", task_kwargs={"random": seed})
                for seed in range(runs)]
        learn_values(envs, plan.policy, learner, td, encode=encode)
        values[name] = learner.predict(states)
        progress(td.steps)
    return {"plan": plan, "values": values, "td": td}


def run(config, progress=None):
    """Runs every demonstration; returns a dict of results.

    Args:
      config: a `DemoConfig`.
      progress: None, or a callable on the learning steps done since its last call
        (`config.total_steps` in all).

    Returns:
      {"config", "storage", "fits", "offsets", "multiresolution", "drift", "td",
      "seconds"}: each demonstration's dict (see its function), and the run time.
    """
    if not isinstance(config, DemoConfig):
        raise TypeError(f"config must be a DemoConfig, got {type(config).__name__}")
    progress = progress or (lambda steps: None)
    start = time.perf_counter()
    storage, fits = storage_sweep(config, progress)
    results = {"config": config, "storage": storage, "fits": fits,
               "offsets": offsets_comparison(config, progress),
               "multiresolution": multiresolution_comparison(config, progress),
               "drift": drift_comparison(config, progress),
               "td": td_on_taxicab(config, progress)}
    results["seconds"] = time.perf_counter() - start
    return results


def write(results, out):
    """Writes storage, offsets, multiresolution and drift (.csv of metrics, .png), td.csv
    summary.json and report.md into `out`; returns it."""
    out = pathlib.Path(out)
    io.write_csv_atomic(out / "storage.csv",
                        ["dims", "storage", "seed", "regions", "rmse", "colliding_fraction"],
                        [(dims, storage, seed, entry["regions"], e, c)
                         for (dims, storage), entry in results["storage"].items()
                         for seed, (e, c) in enumerate(zip(entry["rmse"], entry["colliding"]))])
    offsets = results["offsets"]
    io.write_csv_atomic(out / "offsets.csv",
                        ["dims", "direction", "wave_vector", "offsets", "samples", "seed", "rmse"],
                        [(dims, direction, " ".join(f"{v:.4f}" for v in
                                                    offsets["waves"][dims][direction]),
                          kind, n, seed, e)
                         for (dims, direction, kind), curve in offsets["curves"].items()
                         for n in offsets["at"] for seed, e in enumerate(curve[n])])
    multiresolution = results["multiresolution"]
    io.write_csv_atomic(out / "multiresolution.csv", ["method", "samples", "seed", "rmse"],
                        curve_rows(multiresolution["curves"]))
    io.write_csv_atomic(out / "drift.csv", ["method", "step", "seed", "rmse"],
                        curve_rows(results["drift"]["curves"]))
    td = results["td"]
    io.write_csv_atomic(out / "td.csv",
                        ["approximator", "state", "exact", "learned_mean", "learned_std"],
                        [(name, state, td["plan"].values[state], values[:, state].mean(),
                          values[:, state].std())
                         for name, values in td["values"].items()
                         for state in range(len(td["plan"].values))])
    cmac_demo_report.plot_storage(results, out / "storage.png")
    cmac_demo_report.plot_offsets(results, out / "offsets.png")
    cmac_demo_report.plot_multiresolution(results, out / "multiresolution.png")
    cmac_demo_report.plot_drift(results, out / "drift.png")
    summary.write(cmac_demo_report.summary_rows(results), out)
    io.write_text_atomic(out / "report.md", cmac_demo_report.report(results))
    return out


def curve_rows(curves):
    """(method, samples, seed, RMSE) rows of {method: {samples: RMSE per seed}}."""
    return [(name, n, seed, e) for name, curve in curves.items() for n, errors in curve.items()
            for seed, e in enumerate(errors)]
