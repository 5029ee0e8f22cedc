"""Optuna studies over a learner's config: which settings balance after the fewest failures.

    tuning = Tuning.from_toml("docs/tune/track.toml")
    run(tuning, out=pathlib.Path("runs/tune"))    # trials.csv, best.json, study.png, report.md

The modules, in reading order:
  study      the study: its `Tuning`, storage, objective, optimization and best trial;
  space      what a study searches: one `Param` per config field;
  reporting  what a finished study writes into its run directory.
"""

from rl.common.stats import censored_median, censored_quantile
from rl.tune.space import Param
from rl.tune.study import (STUDY_DB, Tuning, best_trial, evaluate, finished, importances,
                           objective, open_study, optimize, report, run, share_balanced,
                           shortfall_score, shown_url, storage_url, trial_overhead)

__all__ = ["STUDY_DB", "Param", "Tuning", "best_trial", "censored_median", "censored_quantile",
           "evaluate", "finished", "importances", "objective", "open_study", "optimize",
           "report", "run", "share_balanced", "shortfall_score", "shown_url", "storage_url",
           "trial_overhead"]
