"""Optuna studies over a learner's config: which settings balance after the fewest failures.

A tuning searches ranges of fields of a config dataclass (`rl.svic.SVICConfig`,
`rl.ase_ace.ASEACEConfig`, ...) with Optuna's seeded TPE sampler. Each trial runs the
learner on the tuning seeds and scores it by the censored median of the failures before
balance under one judgement (a seed that never balanced counts as its trial budget,
`censored_quantile`; `Tuning.quantile` takes another quantile, such as 0.9 for settings
that balance 9 seeds in 10), plus the budget times the shortfall of the share balanced
below the quantile (`shortfall_score`, which orders the trials the quantile alone ties at
the budget), minimised; the share of seeds balanced is kept with the trial and breaks ties
between equal scores (`best_trial`). A judgement may measure
something else than failures (simulated seconds, trials to learn): the experiment names
it, and what an unbalanced seed counts as (`Experiment.censored_at`). TPE draws its first
10 trials at random, then models the good and the bad trials' settings. The study ends by
re-running the best settings, and the base settings beside them, on report seeds disjoint
from the tuning seeds.

    tuning = Tuning.from_toml("docs/tune/svic-chapter-a.toml", EXPERIMENTS)
    ran, results = run(tuning, "runs/tune")   # study.db, config.json, trials.csv, best.json,
                                              # study.png, report.md

The study lives in an Optuna storage, by default the SQLite file study.db in the run
directory, so a killed run resumes where it stopped: the trials it finished are kept
and only the rest of `trials` are run. Any storage URL Optuna takes shares one study
among processes on several machines (each `run` on the same storage and study name
adds trials until the study has `trials` finished ones; each process finishes the trial
it started, so W workers may end up to W − 1 over). A study records its search
(`Tuning.fingerprint`) and refuses a process that brings another one.

The runner takes what it runs as a value, an `Experiment`, and never imports
`rl.experiments` (where the lab's experiments are listed for `scripts/tune.py`).
"""

import dataclasses
import datetime
import os
import pathlib
import socket
import tempfile
import time
import warnings

import numpy as np
import optuna
import sqlalchemy

from rl.common import interrupts, io
from rl.common.seeds import parse_seeds
from rl.common.stats import censored_median, censored_quantile
from rl.tune import reporting
from rl.runners.experiment import Experiment
from rl.tune.space import Param, plain, tuples
from tasks.checks import check_count, is_real

STUDY_DB = "study.db"
_FINISHED = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
# A tuning's TOML keys: those it needs, and those with a default (`Tuning`'s fields).
_REQUIRED = ("experiment", "seeds", "report_seeds", "params")
_OPTIONAL = ("judgement", "base", "trials", "seed", "study", "quantile")


# -- the objective, as a pure function --------------------------------------------------


def share_balanced(failures):
    """The share of seeds that balanced (whose failures are not None)."""
    return sum(f is not None for f in failures) / len(failures)


def shortfall_score(failures, budget, quantile=0.5):
    """A trial's score: the `censored_quantile`, plus `budget` times the shortfall
    max(0, quantile − share balanced). The quantile alone is the budget wherever fewer
    than `quantile` of the seeds balance, and such trials tie, which leaves TPE nothing
    to follow; the shortfall orders them by the share balanced, as `best_trial` breaks
    ties. A measured quantile (below the budget) is the score unchanged: its share
    balanced is at least `quantile`, so its shortfall is 0."""
    shortfall = max(0.0, quantile - share_balanced(failures))
    return censored_quantile(failures, budget, quantile) + budget * shortfall


# -- the tuning -------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Tuning:
    """A study's search, checked whole before any trial runs.

    Attributes:
      experiment: the `Experiment` tuned.
      params: the searched fields, `Param`s.
      seeds: the tuning seeds every trial runs.
      report_seeds: the seeds the best settings are reported on (none of `seeds`).
      judgement: a key of the experiment's judgements ("learning", "greedy").
      base: fixed settings over the config's defaults (the budget among them).
      trials: finished trials the study should hold.
      seed: the TPE sampler's seed.
      study: the study's name in its storage ("" names it experiment-judgement).
      quantile: q of the objective, the censored q-quantile of failures on the tuning
        seeds (0.5, the median; 0.9 asks that 9 seeds in 10 balance, and quickly), plus
        the shortfall of the share balanced below q (`shortfall_score`).
    """

    experiment: Experiment
    params: tuple
    seeds: tuple
    report_seeds: tuple
    judgement: str = "learning"
    base: dict = dataclasses.field(default_factory=dict)
    trials: int = 20
    seed: int = 0
    study: str = ""
    quantile: float = 0.5

    def __post_init__(self):
        experiment = self.experiment
        if not is_real(self.quantile) or not 0 < self.quantile < 1:
            raise ValueError(f"quantile must be a number in (0, 1), got {self.quantile!r}")
        object.__setattr__(self, "quantile", float(self.quantile))
        if not isinstance(experiment, Experiment):
            raise TypeError(f"experiment must be an rl.runners.experiment.Experiment, got {experiment!r}")
        if not experiment.judgements:
            raise ValueError(f"experiment {experiment.name} has no judgements to tune by")
        if self.judgement not in experiment.judgements:
            raise ValueError(f"judgement must be one of {sorted(experiment.judgements)} for "
                             f"{experiment.name}, got {self.judgement!r}")
        object.__setattr__(self, "seeds", parse_seeds(self.seeds, "seeds"))
        object.__setattr__(self, "report_seeds",
                           parse_seeds(self.report_seeds, "report_seeds"))
        overlap = sorted(set(self.seeds) & set(self.report_seeds))
        if overlap:
            raise ValueError(f"report_seeds must not be tuning seeds; both hold {overlap}")
        object.__setattr__(self, "trials", check_count("trials", self.trials))
        object.__setattr__(self, "seed", check_count("seed", self.seed, minimum=0))
        if not isinstance(self.study, str):
            raise ValueError(f"study must be a name, got {self.study!r}")
        if not self.study:
            object.__setattr__(self, "study", f"{experiment.name}-{self.judgement}")
        if not isinstance(self.base, dict):
            raise ValueError(f"base must be a table of settings, got {self.base!r}")
        base = {k: tuples(v) for k, v in self.base.items()}
        fields = {f.name for f in dataclasses.fields(experiment.config_type)}
        unknown = sorted(set(base) - fields)
        if unknown:
            raise ValueError(f"base: unknown {experiment.config_type.__name__} fields "
                             f"{unknown}; fields are {sorted(fields)}")
        try:
            experiment.config_type(**base)
        except (TypeError, ValueError) as error:
            raise ValueError(f"base: {error}") from None
        object.__setattr__(self, "base", base)
        params = tuple(self.params)
        if not params or not all(isinstance(p, Param) for p in params):
            raise ValueError("a tuning needs at least one parameter (rl.tune.Param) to search")
        names = [p.name for p in params]
        if len(set(names)) != len(names):
            raise ValueError(f"each parameter is searched once, got {names}")
        for param in params:
            if param.name == experiment.budget:
                raise ValueError(f"parameter {param.name}: it is the trial budget the "
                                 f"objective censors at; set it in base instead")
            param.check(experiment.config_type, base)
        object.__setattr__(self, "params", params)

    def config(self, settings):
        """The config of `settings` (searched values) over `base`."""
        return self.experiment.config_type(**{**self.base,
                                              **{k: tuples(v) for k, v in settings.items()}})

    def settings(self, params):
        """The searched fields' values of a trial's `params` (Optuna's, tuples as labels)."""
        return {p.name: p.value(params[p.name]) for p in self.params}

    def fingerprint(self):
        """What a study must agree on to share trials: the experiment, the judgement,
        the tuning seeds, the base, the space, the quantile where it is not the median,
        and the score (`shortfall_score`; a study scored by the quantile alone, from
        before the shortfall, lacks the key and is refused)."""
        return {"experiment": self.experiment.name, "judgement": self.judgement,
                "seeds": list(self.seeds),
                "base": {k: plain(v) for k, v in self.base.items()},   # as the storage keeps it
                "params": {p.name: p.to_dict() for p in self.params},
                **({} if self.quantile == 0.5 else {"quantile": self.quantile}),
                "score": "quantile + budget * shortfall"}

    def to_dict(self):
        return {**self.fingerprint(), "report_seeds": list(self.report_seeds),
                "trials": self.trials, "seed": self.seed, "study": self.study,
                "quantile": self.quantile}

    @classmethod
    def from_dict(cls, data, experiments):
        """A tuning from a TOML document: experiment (a key of `experiments`), seeds and
        report_seeds (lists or {first, count}), [params] (a table per field), and
        optionally judgement, [base], trials, seed, study, quantile."""
        if not isinstance(data, dict):
            raise ValueError(f"a tuning must be a table, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_REQUIRED) - set(_OPTIONAL))
        missing = sorted(set(_REQUIRED) - set(data))
        if unknown or missing:
            raise ValueError(f"a tuning needs {', '.join(_REQUIRED)}, and may have "
                             f"{', '.join(_OPTIONAL)}; missing {missing}, unknown {unknown}")
        if data["experiment"] not in experiments:
            raise ValueError(f"experiment must be one of {sorted(experiments)}, "
                             f"got {data['experiment']!r}")
        if not isinstance(data["params"], dict):
            raise ValueError("params must be a table of parameters")
        params = tuple(Param.from_dict(n, d) for n, d in data["params"].items())
        rest = {k: data[k] for k in _OPTIONAL if k in data}
        return cls(experiments[data["experiment"]], params, data["seeds"],
                   data["report_seeds"], **rest)

    @classmethod
    def from_toml(cls, path, experiments):
        """A tuning from a TOML file (see `from_dict`); ValueError naming the file."""
        return io.read_toml(path, lambda data: cls.from_dict(data, experiments))


# -- the study --------------------------------------------------------------------------


def storage_url(out, storage=None):
    """`storage`, or the SQLite file study.db in the run directory `out`."""
    if storage is not None:
        return storage
    return f"sqlite:///{(pathlib.Path(out) / STUDY_DB).resolve()}"


def shown_url(url):
    """A storage URL without its password, for files and messages."""
    try:
        return sqlalchemy.engine.make_url(url).render_as_string(hide_password=True)
    except sqlalchemy.exc.ArgumentError:    # not a URL: opening it will say so
        return url


def _write_ahead(connection, record):
    """SQLite's write-ahead log, synced at its checkpoints rather than at each commit: a
    killed process loses no commit, and readers do not wait for the writer."""
    connection.execute("PRAGMA journal_mode=WAL")
    connection.execute("PRAGMA synchronous=NORMAL")


def _storage(url, attempts=5):
    """Optuna's RDBStorage at `url`. Workers that start together on a new database race
    to create its tables (optuna/optuna#1092): the loser tries again once they exist."""
    sqlite = url.startswith("sqlite:///")
    if sqlite:
        pathlib.Path(url[len("sqlite:///"):]).parent.mkdir(parents=True, exist_ok=True)
    for attempt in range(attempts):
        try:
            storage = optuna.storages.RDBStorage(
                url, engine_kwargs={"connect_args": {"timeout": 60}} if sqlite else None)
            break
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.OperationalError,
                sqlalchemy.exc.ProgrammingError) as error:
            if attempt == attempts - 1:
                raise ValueError(f"cannot open the storage {shown_url(url)}: "
                                 f"{' '.join(str(error).split())}") from None
            time.sleep(0.2 * (attempt + 1))
        except (ImportError, sqlalchemy.exc.ArgumentError) as error:
            raise ValueError(f"storage {shown_url(url)} is not a database Optuna can open: "
                             f"{' '.join(str(error).split())}") from None
    if sqlite:
        sqlalchemy.event.listen(storage.engine, "connect", _write_ahead)
        storage.engine.dispose()        # connections from here on are write-ahead
    return storage


def open_study(tuning, url):
    """The study `tuning.study` in the storage at `url`, created if new (SQLite in
    write-ahead mode, waiting up to a minute for another worker's write); ValueError
    if it holds another search. Its TPE sampler is seeded by `tuning.seed` and the
    trials the study already has, so that a resumed process does not repeat the
    first one's draws."""
    storage = _storage(url)
    study = optuna.create_study(storage=storage, study_name=tuning.study,
                                direction="minimize", load_if_exists=True)
    recorded, wanted = study.user_attrs.get("tuning"), tuning.fingerprint()
    if recorded is None:
        study.set_user_attr("tuning", wanted)
    elif recorded != wanted:
        changed = sorted(k for k in {*recorded, *wanted} if recorded.get(k) != wanted.get(k))
        raise ValueError(f"study {tuning.study!r} in {shown_url(url)} searches another "
                         f"tuning (it differs in {', '.join(changed)}); give another --study "
                         f"or the same search")
    state = np.random.SeedSequence([tuning.seed, len(study.trials)]).generate_state(1)[0]
    study.sampler = optuna.samplers.TPESampler(seed=int(state))
    return study


def finished(study):
    """The study's finished trials (complete, or pruned as a refused combination)."""
    return study.get_trials(deepcopy=False, states=_FINISHED)


def objective(tuning):
    """Optuna's objective for `tuning`: the `shortfall_score` at `Tuning.quantile` (the
    median by default) of failures before balance on the tuning seeds. A trial's user
    attributes:
    "worker" (host:pid), "balanced" (the share of seeds), "outcome" (each seed's
    failures, None if it did not balance, and the run's seconds). A combination of
    values the config refuses is pruned (its reason in "refused")."""
    experiment = tuning.experiment
    key = experiment.judgements[tuning.judgement]
    worker = f"{socket.gethostname()}:{os.getpid()}"

    def score(trial):
        trial.set_user_attr("worker", worker)
        settings = {p.name: p.suggest(trial) for p in tuning.params}
        try:
            config = tuning.config(settings)
        except (TypeError, ValueError) as error:
            trial.set_user_attr("refused", str(error))
            raise optuna.TrialPruned(str(error)) from None
        start = time.perf_counter()
        rows = experiment.run_seeds(config, tuning.seeds)
        failures = [row[key] for row in rows]
        trial.set_user_attr("outcome", {"failures": failures,
                                        "seconds": time.perf_counter() - start})
        trial.set_user_attr("balanced", share_balanced(failures))
        return shortfall_score(failures, experiment.censored_at(config, tuning.judgement),
                               tuning.quantile)

    return score


def optimize(tuning, study, progress=None):
    """Runs trials until `study` has `tuning.trials` finished ones (0 if it has);
    `progress` is called after each. Returns the number this process ran. Ctrl-C
    (KeyboardInterrupt) marks the running trial failed and propagates; one that comes
    while Optuna writes a trial to storage waits until the write is done
    (`rl.common.interrupts.only_inside`), so that no trial is left running in the study."""
    todo = tuning.trials - len(finished(study))
    if todo <= 0:
        return 0
    before = len(study.trials)
    with interrupts.only_inside(objective(tuning)) as (score, check):
        callbacks = [optuna.study.MaxTrialsCallback(tuning.trials, states=_FINISHED)]
        if progress is not None:
            callbacks.append(lambda study, trial: progress(trial))
        callbacks.append(lambda study, trial: check())
        study.optimize(score, n_trials=todo, callbacks=callbacks)
        check()
    return len(study.trials) - before


def best_trial(study):
    """The complete trial of the lowest score; among equal scores the one
    that balanced the larger share of seeds, then the earliest."""
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if not complete:
        raise ValueError(f"study {study.study_name!r} has no complete trial")
    return min(complete, key=lambda t: (t.value, -t.user_attrs["balanced"], t.number))


def evaluate(tuning, settings, seeds):
    """`settings` over the base on `seeds`: per-seed failures before balance (None: not
    balanced), their censored median and quartiles, and the share balanced."""
    config = tuning.config(settings)
    rows = tuning.experiment.run_seeds(config, seeds)
    failures = [row[tuning.experiment.judgements[tuning.judgement]] for row in rows]
    budget = tuning.experiment.censored_at(config, tuning.judgement)
    values = np.array([budget if f is None else f for f in failures], dtype=float)
    q1, q3 = (float(np.quantile(values, q, method="inverted_cdf")) for q in (0.25, 0.75))
    return {"seeds": list(seeds), "failures": failures, "budget": budget, "q1": q1,
            "median": censored_median(failures, budget), "q3": q3,
            "balanced": share_balanced(failures)}


def importances(study):
    """Optuna's parameter importances of the complete trials ({} where it finds none;
    equal where too few trials tell them apart, which it would warn of)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return optuna.importance.get_param_importances(study)
    except (ValueError, RuntimeError, ZeroDivisionError):
        return {}


def report(tuning, study, url):
    """The best trial re-run on the report seeds, beside the base settings there: the
    best settings with their provenance, the study's trials and importances."""
    best = best_trial(study)
    searched = tuning.settings(best.params)
    return {"settings": plain({**tuning.base, **searched}), "searched": plain(searched),
            "provenance": {
                "study": tuning.study, "storage": shown_url(url),
                "experiment": tuning.experiment.name, "judgement": tuning.judgement,
                "tuning_seeds": list(tuning.seeds), "trials": len(finished(study)),
                "best_trial": best.number, "objective": reporting.score_name(tuning.quantile),
                "tuning_score": best.value,
                "tuning_median": censored_median(
                    best.user_attrs["outcome"]["failures"],
                    tuning.experiment.censored_at(tuning.config(searched), tuning.judgement)),
                "tuning_balanced": best.user_attrs["balanced"],
                "sampler": f"TPESampler, seed {tuning.seed}", "optuna": optuna.__version__,
                "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
                    timespec="seconds")},
            "report": evaluate(tuning, searched, tuning.report_seeds),
            "base_report": evaluate(tuning, {}, tuning.report_seeds),
            "importances": importances(study),
            "trials": study.get_trials(deepcopy=False), "tuning": tuning}


def run(tuning, out, storage=None, progress=None, write_report=True):
    """Runs `tuning`'s study to its trial count and writes the run directory `out`:
    config.json and trials.csv, and with `write_report` the best settings re-run on
    the report seeds (best.json, study.png, report.md; `reporting.write`).

    Args:
      tuning: a `Tuning`.
      out: the run directory.
      storage: an Optuna storage URL (default: sqlite:///out/study.db).
      progress: None, or a callable on each trial this process finishes.

    Returns:
      (trials this process ran, `report`'s results or None).
    """
    out = pathlib.Path(out)
    url = storage_url(out, storage)
    study = open_study(tuning, url)
    io.write_json_atomic(out / "config.json", {**tuning.to_dict(), "storage": shown_url(url)})
    try:
        ran = optimize(tuning, study, progress)
    finally:
        reporting.write_trials(tuning, study.get_trials(deepcopy=False), out)
    if not write_report:
        return ran, None
    results = report(tuning, study, url)
    reporting.write(results, out)
    return ran, results


def _timed(call):
    """(wall seconds, CPU seconds of this process) of `call()`."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def trial_overhead(tuning, rounds=3):
    """How much a study's trial costs over running its configuration directly: `tuning`
    narrowed to one point (each parameter at its low end or first choice) on its
    tuning seeds, run directly and as a trial of a study on SQLite in a temporary
    directory, in interleaved rounds. Returns the best wall and CPU seconds of each
    and their ratios, direct / trial (1: no overhead)."""
    point = tuple(Param(p.name, "categorical", choices=(p.values[0],)) for p in tuning.params)
    narrow = dataclasses.replace(tuning, params=point, trials=1, study="overhead")
    config = narrow.config({p.name: p.choices[0] for p in point})
    best = {"direct": (np.inf, np.inf), "trial": (np.inf, np.inf)}
    with tempfile.TemporaryDirectory() as tmp:
        study = open_study(narrow, storage_url(tmp))
        calls = {"direct": lambda: narrow.experiment.run_seeds(config, narrow.seeds),
                 "trial": lambda: study.optimize(objective(narrow), n_trials=1)}
        for _ in range(check_count("rounds", rounds)):
            for name, call in calls.items():
                best[name] = tuple(map(min, best[name], _timed(call)))
    (direct, direct_cpu), (trial, trial_cpu) = best["direct"], best["trial"]
    return {"direct_s": direct, "trial_s": trial, "ratio": direct / trial,
            "direct_cpu_s": direct_cpu, "trial_cpu_s": trial_cpu,
            "cpu_ratio": direct_cpu / trial_cpu}
