"""CMAC demonstrations: hashing collisions, offsets, multiresolution, drift, TD(0).

    python scripts/cmac_demo.py                             # the defaults, under a minute
    python scripts/cmac_demo.py --seeds 2 --out runs/cmac   # any setting, another directory

Writes into the run directory: config.json, one CSV of metrics per
demonstration, PNG figures and report.md (a section for out/REPORT.md).
Each demonstration runs B seeds in lockstep, one CMAC weight set per seed;
where storage is hashed (fewer elements than regions), each seed has its own
hash functions, and the report says which demonstrations hash (with the
defaults only the storage sweep). Targets are observed with white Gaussian
noise, y'(x) = y(x) + v, and errors are RMSE against y on a grid.
"""

import dataclasses
import math
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import cli  # noqa: E402
import tasks  # noqa: E402
from rl import io  # noqa: E402
from rl.cmac import CMAC, CMACConfig, check_size  # noqa: E402
from rl.experiments.cmac_fit import target_1d, target_2d  # noqa: E402
from rl.multiresolution import (MultiresolutionCMAC, MultiresolutionConfig, Parallel,  # noqa: E402
                                Staged)
from rl.planning import policy_iteration  # noqa: E402
from rl.td import TabularValues, TD0Config, learn_values  # noqa: E402


MAX_STORAGE = 1 << 31  # CMACConfig's limit on num_storage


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
                    lambda dims=dims, m=m: [box(dims, getattr(self, f"resolution_{dims}d"),
                                                num_partitions=self.num_partitions,
                                                num_storage=m, hash_per_run=True)])
                   for dims in (1, 2) for m in self.storage]
        for dims in (2, 3):
            def offsets(dims=dims):
                regions = box(dims, getattr(self, f"resolution_{dims}d"),
                              num_partitions=self.num_partitions).num_regions
                return [box(dims, getattr(self, f"resolution_{dims}d"),
                            num_partitions=self.num_partitions, num_storage=regions)]
            layouts.append((f"resolution_{dims}d, num_partitions", offsets))
        layouts += [
            ("coarsest, num_levels, num_partitions, level_storage, seeds",
             lambda: MultiresolutionConfig.geometric(
                 (0.0, 0.0), (1.0, 1.0), self.coarsest, self.num_levels,
                 num_partitions=self.num_partitions, num_storage=self.level_storage,
                 hash_per_run=True).levels),
            ("coarsest, num_levels", lambda: MultiresolutionConfig.geometric(
                (0.0,), (1.0,), self.coarsest, self.num_levels, num_partitions=4,
                num_storage=1024, hash_per_run=True).levels)]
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


SIGNIFICANCE = 0.05  # of the offsets' sign tests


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


def grid(dims, points, runs):
    axes = np.meshgrid(*[np.linspace(0, 1, points)] * dims, indexing="ij")
    return np.repeat(np.stack(axes, -1).reshape(1, -1, dims), runs, axis=0)


def rmse(model, target, test):
    return np.sqrt(np.mean((model.predict(test) - target(test)) ** 2, axis=1))


def checkpoints(samples, count=16):
    return sorted(set(np.unique(np.geomspace(10, samples, count).astype(int)).tolist()))


def learn(model, target, samples, rates, noise, rng, test, at, bar):
    """Trains on noisy samples of `target`; returns {samples seen: RMSE per seed}."""
    runs, dims = test.shape[0], test.shape[-1]
    curve = {}
    for t in range(samples):
        x = rng.random((runs, dims))
        model.update(x, target(x) + noise * rng.standard_normal(runs), rates(t))
        if t + 1 in at:
            curve[t + 1] = rmse(model, target, test)
        bar.update()
    return curve


def box(dims, resolution, **fields):
    return CMACConfig((0.0,) * dims, (1.0,) * dims, resolution, **fields)


def storage_sweep(config, out, bar):
    """RMSE and collisions against storage M, 1-D and 2-D."""
    rows, results = [], {}
    cases = ((1, config.resolution_1d, config.samples_1d, target_1d),
             (2, config.resolution_2d, config.samples_2d, target_2d))
    fits = {}
    for dims, resolution, samples, target in cases:
        test = grid(dims, 101 if dims == 1 else 41, config.seeds)
        for storage in config.storage:
            layout = box(dims, resolution, num_partitions=config.num_partitions,
                         num_storage=storage, hash_per_run=True, hash_seed=storage)
            cmac = CMAC(layout, config.seeds)
            rng = np.random.default_rng([dims, storage])
            error = learn(cmac, target, samples, lambda t: config.learning_rate, config.noise,
                          rng, test, {samples}, bar)[samples]
            collided = cmac.collisions() / layout.num_regions
            results[dims, storage] = (error, collided, layout.num_regions)
            rows += [(dims, storage, seed, layout.num_regions, e, c)
                     for seed, (e, c) in enumerate(zip(error, collided))]
            if dims == 1:
                fits[storage] = cmac.predict(test)[0]
    io.write_csv_atomic(out / "storage.csv",
                        ["dims", "storage", "seed", "regions", "rmse", "colliding_fraction"], rows)

    figure, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for dims, marker in ((1, "o"), (2, "s")):
        means = [results[dims, m][0].mean() for m in config.storage]
        spread = [results[dims, m][0].std() for m in config.storage]
        axes[0].errorbar(config.storage, means, spread, marker=marker, capsize=3,
                         label=f"{dims}-D ({results[dims, config.storage[0]][2]} regions)")
        axes[1].plot(config.storage, [results[dims, m][1].mean() for m in config.storage],
                     marker=marker, label=f"{dims}-D")
    for axis, label in ((axes[0], "test RMSE"), (axes[1], "regions sharing an element")):
        axis.set_xscale("log", base=2)
        axis.set_xlabel("storage elements M")
        axis.set_ylabel(label)
        axis.legend()
        axis.grid(alpha=0.3)
    axes[0].axhline(config.noise, color="gray", ls=":", lw=1)
    axes[0].set_title(
        f"P = {config.num_partitions}, {config.seeds} seeds, β = {config.learning_rate}")
    axes[1].set_title("hash collisions")
    x = grid(1, 101, 1)[0, :, 0]
    axes[2].plot(x, target_1d(x[:, None]), "k", lw=2, label="target")
    for storage in (config.storage[0], 64, config.storage[-1]):
        if storage in fits:
            axes[2].plot(x, fits[storage], label=f"M = {storage}")
    axes[2].set_title(f"1-D fits (resolution {config.resolution_1d}, seed 0)")
    axes[2].set_xlabel("x")
    axes[2].legend()
    figure.tight_layout()
    io.write_figure_atomic(out / "storage.png", figure)
    plt.close(figure)
    return results


def offsets_comparison(config, out, bar):
    """Asymmetric against uniform offsets, collision-free, on plane waves in many directions."""
    cases = ((2, config.resolution_2d, 41), (3, config.resolution_3d, 13))
    at = sorted({config.offset_samples // 10, config.offset_samples // 3, config.offset_samples})
    curves, rows = {}, []
    for dims, resolution, points in cases:
        test = grid(dims, points, config.seeds)
        for direction, k in enumerate(plane_waves(dims, config.offset_directions)):
            def target(x, k=k):
                return np.sin(2 * np.pi * x @ k)
            for offsets in ("asymmetric", "uniform"):
                regions = box(dims, resolution, num_partitions=config.num_partitions).num_regions
                layout = box(dims, resolution, num_partitions=config.num_partitions,
                             num_storage=regions, offsets=offsets)
                rng = np.random.default_rng([dims, direction])  # the same samples for both
                curve = learn(CMAC(layout, config.seeds), target, config.offset_samples,
                              lambda t: config.offset_learning_rate, config.noise, rng, test,
                              set(at), bar)
                curves[dims, direction, offsets] = curve
                wave = " ".join(f"{v:.4f}" for v in k)
                rows += [(dims, direction, wave, offsets, n, seed, e)
                         for n in at for seed, e in enumerate(curve[n])]
    io.write_csv_atomic(out / "offsets.csv",
                        ["dims", "direction", "wave_vector", "offsets", "samples", "seed", "rmse"],
                        rows)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for axis, (dims, *_) in zip(axes, cases):
        for n in at:
            gains = [100 * np.mean(1 - curves[dims, j, "asymmetric"][n]
                                   / curves[dims, j, "uniform"][n])
                     for j in range(config.offset_directions)]
            axis.plot(range(config.offset_directions), gains, marker="o", label=f"{n} samples")
        axis.axhline(0, color="gray", lw=1)
        axis.set_xlabel(f"wave direction j (angle π·j/{config.offset_directions})" if dims == 2
                        else "wave direction j (random)")
        axis.set_ylabel("error of uniform − asymmetric, % of uniform's")
        axis.set_title(f"{dims}-D plane waves, P = {config.num_partitions}, "
                       f"β = {config.offset_learning_rate}")
        axis.legend()
        axis.grid(alpha=0.3)
    figure.tight_layout()
    io.write_figure_atomic(out / "offsets.png", figure)
    plt.close(figure)
    return curves, at


def multiresolution_comparison(config, out, bar):
    """Vanilla CMAC at the finest resolution against staged and parallel stacks, 2-D."""
    samples = config.multiresolution_samples
    stack = MultiresolutionConfig.geometric(
        (0.0, 0.0), (1.0, 1.0), config.coarsest, config.num_levels,
        num_partitions=config.num_partitions, num_storage=config.level_storage, hash_per_run=True)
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
    test = grid(2, 41, config.seeds)
    at = checkpoints(samples)
    curves, rows = {}, []
    for name, (model, rates) in methods.items():
        rng = np.random.default_rng(11)  # the same samples for every method
        curves[name] = learn(model, target_2d, samples, rates, config.noise, rng, test, set(at),
                             bar)
        rows += [(name, n, seed, e) for n in at for seed, e in enumerate(curves[name][n])]
    io.write_csv_atomic(out / "multiresolution.csv", ["method", "samples", "seed", "rmse"], rows)
    figure, axis = plt.subplots(figsize=(6.5, 4.2))
    for name, curve in curves.items():
        axis.plot(at, [curve[n].mean() for n in at], marker=".", label=name)
    for level in range(1, config.num_levels):
        axis.axvline(level * staged.steps_per_level, color="gray", ls=":", lw=1)
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("samples")
    axis.set_ylabel("test RMSE")
    axis.set_title("2-D target: levels 2², 4², 8², 16² (dotted: staged level changes)")
    axis.legend()
    axis.grid(alpha=0.3, which="both")
    figure.tight_layout()
    io.write_figure_atomic(out / "multiresolution.png", figure)
    plt.close(figure)
    return curves, at, staged, parallel, stack


def drift_comparison(config, out, bar):
    """A slowly drifting 1-D target: staged stacks freeze, parallel stacks follow."""
    steps, period = config.drift_steps, config.drift_period
    stack = MultiresolutionConfig.geometric((0.0,), (1.0,), config.coarsest, config.num_levels,
                                            num_partitions=4, num_storage=1024, hash_per_run=True)
    staged = Staged(steps // (3 * config.num_levels), config.staged_learning_rate)
    parallel = Parallel(config.parallel_learning_rate, config.parallel_ratio)
    methods = {"staged": (MultiresolutionCMAC(stack, config.seeds), staged),
               "parallel": (MultiresolutionCMAC(stack, config.seeds), parallel)}
    test = grid(1, 101, config.seeds)
    every = max(steps // 60, 1)
    curves, rows = {name: {} for name in methods}, []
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
                rows += [(name, t + 1, seed, e) for seed, e in enumerate(curves[name][t + 1])]
            bar.update()
    io.write_csv_atomic(out / "drift.csv", ["method", "step", "seed", "rmse"], rows)
    end_of_stages = staged.steps_per_level * config.num_levels
    figure, axis = plt.subplots(figsize=(6.5, 4.2))
    for name, curve in curves.items():
        steps_seen = sorted(curve)
        axis.plot(steps_seen, [curve[n].mean() for n in steps_seen], label=name)
    axis.axvline(end_of_stages, color="gray", ls=":", lw=1, label="staged schedule ends")
    axis.set_xlabel("step t")
    axis.set_ylabel("RMSE against the current target")
    axis.set_title(f"y = sin 2π(x − t/{period}): a target that drifts")
    axis.legend()
    axis.grid(alpha=0.3)
    figure.tight_layout()
    io.write_figure_atomic(out / "drift.png", figure)
    plt.close(figure)
    return curves, end_of_stages, stack


def td_on_taxicab(config, out, bar):
    """TD(0) of the taxicab's optimal policy at γ = 0.4, tabular and CMAC, against V^η."""
    td = TD0Config(discount=0.4, learning_rate=1.0, decay=20.0, steps=config.td_steps)
    env = tasks.load("howard", "taxicab")
    plan = policy_iteration(env.transitions, env.rewards, td.discount, env.available)
    runs = config.td_runs
    # Two regions across three towns: neighbouring towns share storage elements.
    cmac = CMAC(CMACConfig((-0.5,), (2.5,), 2, num_partitions=4, num_storage=64), runs)
    learners = {"tabular": (TabularValues(env.num_states, runs), None,
                            np.repeat(np.arange(3)[None], runs, 0)),
                "CMAC (town index as input, 2 regions, 4 partitions)":
                    (cmac, lambda s: s[:, None].astype(float),
                     np.repeat(np.arange(3.0)[None, :, None], runs, 0))}
    results, rows = {}, []
    for name, (learner, encode, states) in learners.items():
        envs = [tasks.load("howard", "taxicab", task_kwargs={"random": seed})
                for seed in range(runs)]
        learn_values(envs, plan.policy, learner, td, encode=encode)
        values = learner.predict(states)
        results[name] = values
        rows += [(name, state, plan.values[state], values[:, state].mean(), values[:, state].std())
                 for state in range(env.num_states)]
        bar.update(td.steps)
    io.write_csv_atomic(out / "td.csv",
                        ["approximator", "state", "exact", "learned_mean", "learned_std"], rows)
    return plan, results, td


def sign_test(wins, losses):
    """Two-sided p-value of the sign test of `wins` against `losses` (ties left out): the
    chance of a split at least this uneven if each pair went either way with probability 1/2."""
    pairs = wins + losses
    tail = sum(math.comb(pairs, k) for k in range(min(wins, losses) + 1))
    return min(1.0, 2 * tail / 2**pairs)


def offsets_cells(curves, at, directions):
    """Per target dimension and sample count: both offsets' mean RMSE, the mean paired gain
    (uniform − asymmetric) / uniform, wins and losses of asymmetric over the (direction,
    seed) pairs, and the sign test's p."""
    cells = []
    for dims in sorted({key[0] for key in curves}):
        for n in at:
            a, u = (np.stack([curves[dims, j, offsets][n] for j in range(directions)])
                    for offsets in ("asymmetric", "uniform"))
            wins, losses = int((a < u).sum()), int((a > u).sum())
            cells.append({"dims": dims, "samples": n, "asymmetric": a.mean(),
                          "uniform": u.mean(), "gain": np.mean(1 - a / u), "wins": wins,
                          "losses": losses, "pairs": a.size, "p": sign_test(wins, losses)})
    return cells


def offsets_verdict(cells):
    """The offsets' conclusion from the measured cells, significance level `SIGNIFICANCE`."""
    def where(group):
        return ", ".join(f"{c['dims']}-D at {c['samples']} samples" for c in group)

    better = [c for c in cells if c["p"] < SIGNIFICANCE and c["wins"] > c["losses"]]
    worse = [c for c in cells if c["p"] < SIGNIFICANCE and c["wins"] < c["losses"]]
    noise = [c for c in cells if c["p"] >= SIGNIFICANCE]
    gains = [c["gain"] for c in cells]
    text = [f"Asymmetric offsets have the lower RMSE in {len(better)} of {len(cells)} rows "
            f"and uniform offsets in {len(worse)}" + (f" ({where(worse)})" if worse else "")
            + f" (sign test, p < {SIGNIFICANCE}); the effect size, the mean gain, lies between "
            f"{min(gains):+.2%} and {max(gains):+.2%} of uniform's RMSE."]
    if noise:
        text.append(f"The difference is within noise (p ≥ {SIGNIFICANCE}) for {where(noise)}.")
    geometry = ("uniform offsets displace every partition along the diagonal, which stretches "
                "their generalization along it (tests/test_cmac.py), and tiles3 uses asymmetric "
                "ones")
    if worse or not better:
        text.append(f"Asymmetric offsets stay the default on geometry, not on these numbers: "
                    f"{geometry}.")
    else:
        text.append("Asymmetric offsets are the default: they are lower wherever the difference "
                    "is measurable" + ("; where it is within noise the choice rests on "
                                       f"geometry: {geometry}." if noise else "."))
    return " ".join(text)


def hashed_demonstrations(storage, multiresolution_stack, drift_stack):
    """The demonstrations whose storage has fewer elements than regions."""
    hashed = {"the storage sweep": [m < regions for (_, m), (*_, regions) in storage.items()],
              "vanilla against multiresolution":
                  [not c.collision_free for c in multiresolution_stack.levels],
              "the drifting target": [not c.collision_free for c in drift_stack.levels]}
    return [name for name, layouts in hashed.items() if any(layouts)]


def report(config, storage, offsets, multires, drift, td, seconds):
    hashed = ", ".join(hashed_demonstrations(storage, multires[-1], drift[-1])) or "none"
    lines = ["## CMAC approximators", "",
             f"{config.seeds} seeds in lockstep, one weight set each; where storage is hashed "
             f"(fewer elements than regions: {hashed}) each seed has its own hash functions, "
             "elsewhere every region has an element of its own. Samples "
             f"y(x) + N(0, {config.noise}²); RMSE against y on a grid (mean ± std over seeds); "
             f"P = {config.num_partitions} partitions; β = {config.learning_rate} unless stated.", "",
             "### What hashing collisions cost", "",
             f"Resolution {config.resolution_1d} (1-D, {config.samples_1d} samples) and "
             f"{config.resolution_2d}² (2-D, {config.samples_2d} samples).", "",
             "| M | 1-D RMSE | 1-D regions sharing | 2-D RMSE | 2-D regions sharing |",
             "| ---: | ---: | ---: | ---: | ---: |"]
    for m in config.storage:
        e1, c1, _ = storage[1, m]
        e2, c2, _ = storage[2, m]
        lines.append(f"| {m} | {e1.mean():.3f} ± {e1.std():.3f} | {c1.mean():.0%} "
                     f"| {e2.mean():.3f} ± {e2.std():.3f} | {c2.mean():.0%} |")
    lines += ["", f"Regions: {storage[1, config.storage[0]][2]} (1-D), "
              f"{storage[2, config.storage[0]][2]} (2-D); at M ≥ regions each has an element "
              "of its own and nothing collides.", "", "![storage sweep](storage.png)", ""]
    cells = offsets_cells(*offsets, config.offset_directions)
    lines += ["### Offsets: asymmetric against uniform", "",
              f"Plane waves y = sin 2π(k·x) in {config.offset_directions} directions, "
              f"|k| = 1.5; collision-free storage; β = {config.offset_learning_rate}; the same "
              "samples for both offsets. Gain = (uniform − asymmetric RMSE) / uniform, averaged "
              "over the paired (direction, seed) comparisons; asymmetric lower counts them, and "
              "p is the two-sided sign test of its wins against its losses.", "",
              "| target | samples | asymmetric RMSE | uniform RMSE | gain | asymmetric lower "
              "| p |", "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for c in cells:
        lines.append(f"| {c['dims']}-D | {c['samples']} | {c['asymmetric']:.4f} "
                     f"| {c['uniform']:.4f} | {c['gain']:+.2%} | {c['wins']}/{c['pairs']} "
                     f"| {c['p']:.2g} |")
    lines += ["", offsets_verdict(cells), "", "![offsets](offsets.png)", ""]
    curves, at, staged, parallel, stack = multires
    lines += ["### Vanilla against multiresolution (2-D)", "",
              f"Levels {', '.join(str(level.resolution[0]) + '²' for level in stack.levels)}; "
              f"staged: {staged.steps_per_level} samples per level, β from "
              f"{staged.initial_learning_rate} to 0; parallel: β_l = "
              f"{parallel.initial_learning_rate}·{parallel.ratio}^l.", "",
              "| method | " + " | ".join(f"{n} samples" for n in at[::3]) + " |",
              "| --- |" + " ---: |" * len(at[::3])]
    for name, curve in curves.items():
        lines.append(f"| {name} | " + " | ".join(f"{curve[n].mean():.3f}" for n in at[::3]) + " |")
    curves, end, _ = drift
    final = max(curves["staged"])
    lines += ["", "![multiresolution](multiresolution.png)", "", "### A drifting target", "",
              f"y = sin 2π(x − t/{config.drift_period}), 1-D; the staged schedule ends at "
              f"step {end}.", "",
              f"| method | RMSE at step {end} | RMSE at step {final} |", "| --- | ---: | ---: |"]
    at_end = min(curves["staged"], key=lambda n: abs(n - end))
    for name, curve in curves.items():
        lines.append(f"| {name} | {curve[at_end].mean():.3f} | {curve[final].mean():.3f} |")
    plan, results, td_config = td
    lines += ["", "![drift](drift.png)", "", "### TD(0) on the taxicab", "",
              f"Policy {plan.policy.tolist()} (optimal at γ = {td_config.discount}), "
              f"{td_config.steps} steps, β_t = {td_config.learning_rate}·{td_config.decay}/"
              f"({td_config.decay} + t), {config.td_runs} runs; exact V^η by value determination.",
              "", "| state | exact | " + " | ".join(results) + " |",
              "| ---: | ---: |" + " ---: |" * len(results)]
    for state, exact in enumerate(plan.values):
        lines.append(f"| {state + 1} | {exact:.3f} | " + " | ".join(
            f"{values[:, state].mean():.3f} ± {values[:, state].std():.3f}"
            for values in results.values()) + " |")
    lines += ["", f"Run time {seconds:.0f} s.", ""]
    return "\n".join(lines)


def main(argv=None):
    """Runs every demonstration into `--out`; returns the run directory."""
    config, out = cli.parse_config(DemoConfig, __doc__, "out/cmac_demo", argv)
    total = (len(config.storage) * (config.samples_1d + config.samples_2d)
             + 4 * config.offset_directions * config.offset_samples
             + 3 * config.multiresolution_samples + 2 * config.drift_steps + 2 * config.td_steps)
    start = time.perf_counter()
    with tqdm(total=total, desc="cmac demo", unit="step") as bar:
        storage = storage_sweep(config, out, bar)
        offsets = offsets_comparison(config, out, bar)
        multires = multiresolution_comparison(config, out, bar)
        drift = drift_comparison(config, out, bar)
        td = td_on_taxicab(config, out, bar)
    text = report(config, storage, offsets, multires, drift, td, time.perf_counter() - start)
    io.write_text_atomic(out / "report.md", text)
    print(text)
    return out


if __name__ == "__main__":
    main()
