"""Configurations × seeds of an experiment on a local process pool or a Dask cluster, into
one resumable JSON Lines log.

A sweep is an experiment (an `Experiment` value: the runner imports no experiment;
`rl.experiments.registry` names the lab's), its seeds, base settings, a grid (every
combination of the listed values) and named variants (each a set of settings); each
configuration is one job over all the seeds, batched as the learners are. Finished
jobs are appended to `results.jsonl` in the run directory as they come in, one line
each (`rl.common.io.append_jsonl`: whole lines with their digest, synced); a rerun into the
same directory skips the jobs that succeeded and runs the rest, and refuses a
directory made by another sweep. Files and job keys name the experiment by its name.

    from rl.experiments.registry import EXPERIMENTS
    sweep = Sweep.from_toml("study.toml", EXPERIMENTS)   # or Sweep(EXPERIMENTS["svic"], ...)
    run(sweep, "runs/study", Engine(workers=2))  # local pool (spawn), one worker per core
    run(sweep, "runs/study", Engine(scheduler="tcp://host:8786"))   # a Dask cluster
    records = load("runs/study")                 # one record per job, in the sweep's order

Engines do no scheduling of their own: the local pool is a `ProcessPoolExecutor`
(spawn), Dask's are its futures, `as_completed` and `retries`; a Dask worker that dies
mid-job has the job rescheduled by the scheduler. Dask's loggers stay at WARNING
unless `Engine(verbose=True)`. A local worker that dies breaks its pool
(`BrokenProcessPool`): the jobs finished so far are recorded and `run` raises
`WorkerLost`; running the same sweep again finishes the rest.
"""

import concurrent.futures
import contextlib
import dataclasses
import datetime
import fcntl
import functools
import hashlib
import importlib.metadata
import itertools
import json
import logging
import math
import os
import pathlib
import platform
import socket
import time
import traceback
import typing

import numpy as np

from rl.common import io
from rl.common.seeds import parse_seeds
from rl.runners.experiment import Experiment
from rl.runners.pool import spawn_pool
from tasks.checks import check_count

RESULTS = "results.jsonl"
MANIFEST = "sweep.json"
_LOCK = ".sweep.lock"
_ROOT = pathlib.Path(__file__).resolve().parents[2]    # the checkout: rl/runners/sweep.py


def _check_experiment(experiment):
    if not isinstance(experiment, Experiment):
        raise TypeError(f"experiment must be an Experiment, got {experiment!r}")
    return experiment


def _named(experiments, name):
    """`experiments[name]` (a mapping of names to `Experiment`s), or ValueError naming
    the experiments there are."""
    if name not in experiments:
        raise ValueError(f"experiment must be one of {sorted(experiments)}, got {name!r}")
    return _check_experiment(experiments[name])


class WorkerLost(RuntimeError):
    """A local pool's worker process died; the finished jobs are recorded."""


def _plain(value):
    """`value` as plain JSON data: tuples as lists, numpy scalars as Python's, NaN as None."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def _tuples(value):
    """Lists (TOML's and JSON's) as the tuples the configs hold."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _digest(obj):
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def build_config(experiment, settings):
    """`experiment`'s config with `settings` (a dict of its fields) over its defaults;
    ValueError naming an unknown field, or the config's own error."""
    config_type = _check_experiment(experiment).config_type
    fields = {f.name for f in dataclasses.fields(config_type)}
    unknown = sorted(set(settings) - fields)
    if unknown:
        raise ValueError(f"unknown {config_type.__name__} settings {unknown}; "
                         f"settings are {sorted(fields)}")
    return config_type(**{k: _tuples(v) for k, v in settings.items()})


class Job(typing.NamedTuple):
    """One configuration on all the sweep's seeds. `params`: the swept values that
    name it ("variant" and the grid's); `config`: every setting, as JSON data."""

    key: str
    name: str
    params: dict
    config: dict
    seeds: list


def value_label(value):
    """A swept value as text: tuples as comma lists."""
    return ",".join(map(value_label, value)) if isinstance(value, (list, tuple)) else f"{value}"


@dataclasses.dataclass(frozen=True)
class Sweep:
    """An experiment's configurations × seeds.

    Attributes:
      experiment: the `Experiment` its jobs run; files and job keys name it by its name.
      seeds: the seeds every job runs, batched.
      base: settings every job shares, over the config's defaults.
      grid: setting -> the values it takes; the jobs are every combination.
      variants: (name, settings) pairs; each is combined with every grid point.
    """

    experiment: Experiment
    seeds: tuple
    base: dict = dataclasses.field(default_factory=dict)
    grid: dict = dataclasses.field(default_factory=dict)
    variants: tuple = ()
    _jobs: tuple = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        _check_experiment(self.experiment)
        object.__setattr__(self, "seeds", parse_seeds(self.seeds))
        for name in ("base", "grid"):
            if not isinstance(getattr(self, name), dict):
                raise TypeError(f"{name} must be a table of settings, got "
                                f"{getattr(self, name)!r}")
        for setting, values in self.grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise ValueError(f"grid.{setting} must be a non-empty list of values, "
                                 f"got {values!r}")
        variants = tuple(self.variants)
        if not all(isinstance(v, (list, tuple)) and len(v) == 2 and isinstance(v[0], str)
                   and isinstance(v[1], dict) for v in variants):
            raise TypeError("variants must be (name, settings) pairs")
        names = [v[0] for v in variants]
        if len(set(names)) != len(names):
            raise ValueError(f"variant names must be distinct, got {names}")
        object.__setattr__(self, "variants", tuple((n, dict(s)) for n, s in variants))
        jobs = self._expand()   # every configuration is built (and so checked) here
        if len({job.name for job in jobs}) != len(jobs):
            raise ValueError("the grid has repeated values: two jobs would have one name")
        object.__setattr__(self, "_jobs", tuple(jobs))

    @property
    def parameters(self):
        """The swept settings: "variant" (if there are variants), then the grid's."""
        return (["variant"] if self.variants else []) + list(self.grid)

    def jobs(self):
        """The jobs, variants outermost, the grid's last setting fastest."""
        return list(self._jobs)

    def _expand(self):
        out = []
        for variant, overrides in self.variants or (("", {}),):
            for point in itertools.product(*self.grid.values()):
                chosen = dict(zip(self.grid, point))
                settings = {**self.base, **overrides, **chosen}
                where = f"variant {variant!r}, " if variant else ""
                try:
                    config = build_config(self.experiment, settings)
                except (TypeError, ValueError) as error:
                    raise type(error)(f"{where}{chosen or 'base'}: {error}") from None
                params = ({"variant": variant} if variant else {}) | _plain(chosen)
                name = ", ".join([variant] * bool(variant)
                                 + [f"{k}={value_label(v)}" for k, v in chosen.items()]) or "base"
                config = _plain(dataclasses.asdict(config))
                key = _digest([self.experiment.name, name, config, list(self.seeds)])[:16]
                out.append(Job(key, name, params, config, list(self.seeds)))
        return out

    def fingerprint(self):
        """A digest of the jobs (names, settings, seeds): equal for the same sweep."""
        return _digest([self.experiment.name, [job.key for job in self.jobs()]])

    def to_dict(self):
        return _plain({"experiment": self.experiment.name, "seeds": self.seeds, "base": self.base,
                       "grid": self.grid, "variants": [list(v) for v in self.variants]})

    @classmethod
    def from_dict(cls, data, experiments):
        """A sweep from a dict (a TOML or JSON document): experiment (a name in
        `experiments`, a mapping of names to `Experiment`s), seeds, and the optional
        tables base and grid and list variants (each a table with a name)."""
        if not isinstance(data, dict):
            raise TypeError(f"a sweep must be a table, got {type(data).__name__}")
        unknown = sorted(set(data) - {"experiment", "seeds", "base", "grid", "variants"})
        if unknown or "experiment" not in data or "seeds" not in data:
            raise ValueError(f"a sweep needs 'experiment' and 'seeds' and may have 'base', "
                             f"'grid', 'variants'; got {sorted(data)}")
        variants = []
        for entry in data.get("variants", []):
            if isinstance(entry, dict) and isinstance(entry.get("name"), str):
                variants.append((entry["name"], {k: v for k, v in entry.items() if k != "name"}))
            elif isinstance(entry, (list, tuple)) and len(entry) == 2:
                variants.append(tuple(entry))
            else:
                raise ValueError(f"each variant must be a table with a 'name', got {entry!r}")
        return cls(_named(experiments, data["experiment"]), data["seeds"],
                   data.get("base", {}),
                   data.get("grid", {}), tuple(variants))

    @classmethod
    def from_toml(cls, path, experiments):
        """A sweep from a TOML file (see `from_dict`); ValueError naming the file."""
        return io.read_toml(path, lambda data: cls.from_dict(data, experiments))


@dataclasses.dataclass(frozen=True)
class Engine:
    """Where jobs run: `workers` local processes (1: in this process), or a Dask
    cluster at `scheduler` ("tcp://host:8786"), or a `distributed.LocalCluster` of
    `local_cluster` worker processes on 127.0.0.1. `retries`: Dask's, per job.
    `verbose`: Dask's INFO logs on stderr (this process's and a LocalCluster's
    workers'); else its loggers are at WARNING."""

    workers: int = 1
    scheduler: str | None = None
    local_cluster: int | None = None
    retries: int = 1
    verbose: bool = False

    def __post_init__(self):
        check_count("workers", self.workers)
        check_count("retries", self.retries, minimum=0)
        if not isinstance(self.verbose, bool):
            raise TypeError(f"verbose must be True or False, got {self.verbose!r}")
        if self.scheduler is not None and self.local_cluster is not None:
            raise ValueError("give a scheduler address or a local cluster size, not both")
        if self.scheduler is not None and not (isinstance(self.scheduler, str)
                                               and "://" in self.scheduler):
            raise ValueError(f"scheduler must be an address like tcp://host:8786, got "
                             f"{self.scheduler!r}")
        if self.local_cluster is not None:
            check_count("local_cluster", self.local_cluster)

    def describe(self):
        if self.scheduler is not None:
            return f"the Dask cluster at {self.scheduler}"
        if self.local_cluster is not None:
            return f"a Dask LocalCluster of {self.local_cluster} worker processes"
        return f"{self.workers} local worker process(es)" if self.workers > 1 else "one process"


@functools.cache
def versions():
    """The lab's version, the SHA-256 of requirements.lock (None where the lab is
    installed without it), Python's and numpy's versions."""
    try:
        lab = importlib.metadata.version("rl-control-lab")
    except importlib.metadata.PackageNotFoundError:
        lab = None
    lock = _ROOT / "requirements.lock"
    return {"lab": lab,
            "lock_sha256": hashlib.sha256(lock.read_bytes()).hexdigest() if lock.exists() else None,
            "python": platform.python_version(), "numpy": np.__version__}


def run_job(experiment, config, seeds):
    """Runs one job where it is called (a worker): `experiment`'s `run_seeds` on the
    config built from `config` (a dict of its settings). Returns its per-seed results
    as JSON data, the wall and CPU time (of this process) and where it ran."""
    start, cpu = time.perf_counter(), time.process_time()
    results = experiment.run_seeds(build_config(experiment, config), seeds)
    return {"results": _plain(results), "wall_s": time.perf_counter() - start,
            "cpu_s": time.process_time() - cpu,
            "versions": versions(), "host": socket.gethostname(), "pid": os.getpid()}


def _record(job, outcome=None, error=None, tb=None):
    record = {"key": job.key, "name": job.name, "params": job.params, "config": job.config,
              "seeds": job.seeds, "status": "ok" if error is None else "error",
              "finished": datetime.datetime.now(datetime.timezone.utc).isoformat()}
    if error is None:
        return {**record, **outcome, "error": None, "traceback": None}
    text = "".join(traceback.format_exception(type(error), error, tb or error.__traceback__))
    return {**record, "results": None, "wall_s": None, "cpu_s": None,
            "error": f"{type(error).__name__}: {error}", "traceback": text}


def _in_process(experiment, jobs):
    for job in jobs:
        try:
            outcome = run_job(experiment, job.config, job.seeds)
        except Exception as error:    # recorded with its traceback; the sweep goes on
            yield _record(job, error=error)
        else:
            yield _record(job, outcome)


def local_pool(experiment, jobs, workers):
    """`execute`'s local engine: `jobs` on a spawn pool of `workers` processes (1 too,
    where `execute` would run them in this process), records as they finish."""
    with spawn_pool(min(workers, len(jobs))) as pool:
        futures = {pool.submit(run_job, experiment, job.config, job.seeds): job for job in jobs}
        lost = None
        for future in concurrent.futures.as_completed(futures):
            error = future.exception()
            if isinstance(error, concurrent.futures.process.BrokenProcessPool):
                lost = error
            elif error is not None:
                yield _record(futures[future], error=error)
            else:
                yield _record(futures[future], future.result())
        if lost is not None:
            raise WorkerLost(f"a local worker process died ({lost}); the finished jobs are "
                             "recorded, run the same sweep again to run the rest")


@contextlib.contextmanager
def quiet_dask():
    """Within it, Dask's loggers ("distributed" and below) are at WARNING, here and in
    the worker processes a LocalCluster's nannies spawn (which read
    DASK_LOGGING__DISTRIBUTED as they import distributed)."""
    import dask
    import distributed  # noqa: F401  (its import sets its loggers' levels: first)

    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.DASK_LOGGING__DISTRIBUTED":
                              "warning"}):
            yield
    finally:
        logger.setLevel(level)


def _dask(experiment, jobs, engine):
    from distributed import Client, LocalCluster, as_completed

    with contextlib.ExitStack() as stack:
        if not engine.verbose:
            stack.enter_context(quiet_dask())
        address = engine.scheduler
        if engine.local_cluster is not None:
            address = stack.enter_context(LocalCluster(
                n_workers=engine.local_cluster, threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address=None,
                silence_logs=False if engine.verbose else logging.WARNING))
        client = stack.enter_context(Client(address))
        futures = {client.submit(run_job, experiment, job.config, job.seeds,
                                 key=f"sweep-{job.key}", pure=False, retries=engine.retries): job
                   for job in jobs}
        for future in as_completed(futures):
            job = futures[future]
            if future.status == "error":
                yield _record(job, error=future.exception(), tb=future.traceback())
            else:
                yield _record(job, future.result())
            future.release()


def execute(experiment, jobs, engine=Engine()):
    """Runs `jobs` of `experiment` on `engine`, yielding each job's record as it
    finishes (in no fixed order); a job that raises yields a record of its error."""
    _check_experiment(experiment)
    if not isinstance(engine, Engine):
        raise TypeError(f"engine must be an Engine, got {type(engine).__name__}")
    jobs = list(jobs)
    if not jobs:
        return iter(())
    if engine.scheduler is not None or engine.local_cluster is not None:
        return _dask(experiment, jobs, engine)
    if engine.workers == 1 or len(jobs) == 1:
        return _in_process(experiment, jobs)
    return local_pool(experiment, jobs, engine.workers)


@contextlib.contextmanager
def _exclusive(out):
    with open(out / _LOCK, "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(f"{out} is in use by another sweep") from None
        yield


def claim(sweep, out):
    """Makes `out` the run directory of `sweep`: writes its manifest (the sweep, its
    fingerprint, the versions), or checks the one there is `sweep`'s; ValueError if
    `out` was made by another sweep."""
    out = pathlib.Path(out)
    manifest = out / MANIFEST
    if manifest.exists():
        try:
            found = json.loads(manifest.read_text(encoding="utf-8"))["fingerprint"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{manifest} is not a sweep manifest: {error}") from None
        if found != sweep.fingerprint():
            raise ValueError(f"{out} holds a different sweep (its grid, settings or seeds "
                             f"differ); give another --out")
        return out
    if (out / RESULTS).exists():
        raise ValueError(f"{out} has {RESULTS} but no {MANIFEST}; give another --out")
    io.write_json_atomic(manifest, {"sweep": sweep.to_dict(), "fingerprint": sweep.fingerprint(),
                                    "jobs": len(sweep.jobs()), "versions": versions()})
    return out


def load(out, sweep=None):
    """The records in `out`'s log, one per job: its successful record if it has one,
    else its last error. In the sweep's job order if `sweep` is given (jobs not yet
    run are left out), else in the log's order."""
    records, _ = io.read_jsonl(pathlib.Path(out) / RESULTS)
    latest = {}
    for record in records:
        if latest.get(record["key"], {}).get("status") != "ok":
            latest[record["key"]] = record
    if sweep is None:
        return list(latest.values())
    return [latest[job.key] for job in sweep.jobs() if job.key in latest]


def run(sweep, out, engine=Engine(), progress=None):
    """Runs the jobs of `sweep` that `out` holds no result of, appending each record
    to `out`/results.jsonl as it finishes; returns every job's record (`load`).

    Args:
      progress: None, or a callable on each new record.
    Raises:
      ValueError if `out` belongs to another sweep or another run is writing it;
      WorkerLost if a local worker process died (rerun to finish).
    """
    if not isinstance(sweep, Sweep):
        raise TypeError(f"sweep must be a Sweep, got {type(sweep).__name__}")
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with _exclusive(out):
        claim(sweep, out)
        fd = io.open_jsonl(out / RESULTS)
        try:
            done = {r["key"] for r in load(out) if r["status"] == "ok"}
            todo = [job for job in sweep.jobs() if job.key not in done]
            for record in execute(sweep.experiment, todo, engine):
                io.append_jsonl(fd, record)
                if progress is not None:
                    progress(record)
        finally:
            os.close(fd)
    return load(out, sweep)
