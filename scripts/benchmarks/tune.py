"""A tuning trial's overhead: one SVIC configuration run as one trial of an Optuna study
on SQLite against the same configuration run directly (`rl.tune.trial_overhead`).

Peer: the direct `run_seeds` call. Ours: the trial (sampling, storage writes and the
objective's bookkeeping around the same run). Ratio = direct time / trial time, 1 for
no overhead. 8 seeds × 20 trials of at most 5 s each (4 seeds × 10 trials × 2 s quick):
short trials, where the overhead weighs most; real tuning trials are longer.
"""

import optuna

from benchmarks.common import Comparison
from rl import tune
from rl.experiments.registry import TUNABLE as EXPERIMENTS
from rl.tune.space import Param


def compare(quick):
    optuna.logging.set_verbosity(optuna.logging.WARNING)   # not a line per trial
    seeds, trials, seconds = (4, 10, 2.0) if quick else (8, 20, 5.0)
    tuning = tune.Tuning(EXPERIMENTS["svic"], (Param("learning_rate", "float", 0.5, 0.9),),
                         seeds=range(seeds), report_seeds=range(seeds, 2 * seeds),
                         base={"max_trials": trials, "time_limit": seconds,
                               "stop_when_balanced": False})
    measured = tune.trial_overhead(tuning, rounds=2 if quick else 3)
    return [Comparison(f"tuning trial ({seeds} seeds x {trials} trials) vs the run alone",
                       1.0 / measured["trial_s"], 1.0 / measured["direct_s"], "runs/s", 0.95)]
