"""What the tuning tests share: SVIC at tiny sizes, a tiny `Tuning` of it, and the
states of a stored study's trials."""

import optuna

from rl import tune
from rl.experiments.registry import TUNABLE as EXPERIMENTS
from rl.tune.space import Param

SVIC = EXPERIMENTS["svic"]
TINY = {"max_trials": 3, "time_limit": 0.4, "greedy_trials": False}


def tiny(**kwargs):
    """A `Tuning` of SVIC at `TINY` over β and the partitions, on seeds 0, 1 (report 10, 11)."""
    params = (Param("learning_rate", "float", 0.05, 0.9, log=True),
              Param("num_partitions", "int", 2, 6))
    return tune.Tuning(**{"experiment": SVIC, "params": params, "seeds": (0, 1),
                          "report_seeds": (10, 11), "base": TINY, "trials": 3, **kwargs})


def states(url, name):
    """The state names of study `name`'s trials in storage `url`, in order."""
    return [t.state.name for t in optuna.load_study(study_name=name, storage=url).trials]
