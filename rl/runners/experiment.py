"""What the runners (`rl.runners.sweep`, `rl.tune`) run: an `Experiment`, given to them as a value.

The lab's own are named in `rl.experiments.registry`; the runners never import them.
"""

import dataclasses
import typing


@dataclasses.dataclass(frozen=True)
class Experiment:
    """An experiment a sweep can run and, with judgements, a study can tune.

    Attributes:
      name: its name in sweep and tuning files, manifests, job keys and study names.
      config_type: a frozen config dataclass; settings go over its defaults.
      run_seeds: `run_seeds(config, seeds)` -> a dict per seed. Local pool workers and
        Dask's get it pickled, so it is a module-level function (pickled by name).
      metrics: per-seed result -> what it measures, for a sweep's summary (None: not
        reached).
      judgements: for tuning, judgement -> the per-seed result holding the failures
        before balance under it (None: never balanced); empty if it cannot be tuned.
      budget: the config's field of trials per seed, the count an unbalanced seed is
        censored at when tuning.
      censors: for a judgement whose measure is not a count of trials (seconds, say),
        judgement -> (censor, unit): `censor(config)` is the value an unbalanced seed
        counts as, at least any measured one, and `unit` names the measure's unit.
    """

    name: str
    config_type: type
    run_seeds: typing.Callable
    metrics: dict
    judgements: dict = dataclasses.field(default_factory=dict)
    budget: str = "max_trials"
    censors: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        if not (isinstance(self.config_type, type) and dataclasses.is_dataclass(self.config_type)):
            raise TypeError(f"config_type must be a dataclass type, got {self.config_type!r}")
        if not callable(self.run_seeds):
            raise TypeError(f"run_seeds must be callable, got {self.run_seeds!r}")
        if not (isinstance(self.metrics, dict) and self.metrics
                and all(isinstance(k, str) and isinstance(v, str)
                        for k, v in self.metrics.items())):
            raise ValueError(f"metrics must be a non-empty dict of name -> description, "
                             f"got {self.metrics!r}")
        if not (isinstance(self.judgements, dict)
                and all(isinstance(k, str) and v in self.metrics
                        for k, v in self.judgements.items())):
            raise ValueError(f"judgements must map names to metrics of {sorted(self.metrics)}, "
                             f"got {self.judgements!r}")
        if self.judgements and self.budget not in {
                f.name for f in dataclasses.fields(self.config_type)}:
            raise ValueError(f"budget must be a field of {self.config_type.__name__}, "
                             f"got {self.budget!r}")
        if not (isinstance(self.censors, dict) and set(self.censors) <= set(self.judgements)
                and all(isinstance(v, tuple) and len(v) == 2 and callable(v[0])
                        and isinstance(v[1], str) for v in self.censors.values())):
            raise ValueError(f"censors must map judgements of {sorted(self.judgements)} to "
                             f"(censor(config), unit), got {self.censors!r}")

    def censored_at(self, config, judgement):
        """What a seed that never balanced under `judgement` counts as: its censor's
        value, or the config's trial budget."""
        if judgement in self.censors:
            return self.censors[judgement][0](config)
        return getattr(config, self.budget)

    def unit(self, judgement):
        """The unit of `judgement`'s measure: "trials" unless its censor names another."""
        return self.censors[judgement][1] if judgement in self.censors else "trials"
