"""The value the runners take (`rl.runners.experiment.Experiment`): its checks, what an
unbalanced seed counts as, and the units of its judgements."""

import pytest

from rl.experiments import common
from rl.experiments.registry import TUNABLE as EXPERIMENTS
from rl.runners.experiment import Experiment

SVIC = EXPERIMENTS["svic"]


def test_an_experiment_refuses_a_censor_of_no_judgement():
    with pytest.raises(ValueError, match="censors must map judgements"):
        Experiment("x", SVIC.config_type, common.run_seeds, {"m": "a measure"},
                   judgements={"j": "m"}, censors={"other": (len, "s")})
    with pytest.raises(ValueError, match="censors must map judgements"):
        Experiment("x", SVIC.config_type, common.run_seeds, {"m": "a measure"},
                   judgements={"j": "m"}, censors={"j": len})


@pytest.mark.parametrize("change, error, message", [
    ({"name": ""}, ValueError, "name must be a non-empty string"),
    ({"config_type": dict}, TypeError, "config_type must be a dataclass type"),
    ({"run_seeds": "common.run_seeds"}, TypeError, "run_seeds must be callable"),
    ({"metrics": {}}, ValueError, "metrics must be a non-empty dict"),
    ({"judgements": {"j": "other"}}, ValueError, "judgements must map names to metrics of"),
    ({"judgements": {"j": "m"}, "budget": "trials"}, ValueError,
     "budget must be a field of SVICConfig, got 'trials'"),
])
def test_an_experiment_checks_what_the_runners_rely_on(change, error, message):
    fields = {"name": "x", "config_type": SVIC.config_type, "run_seeds": common.run_seeds,
              "metrics": {"m": "a measure"}, **change}
    with pytest.raises(error, match=message):
        Experiment(**fields)


def test_an_unbalanced_seed_counts_as_the_budget_unless_a_censor_says_otherwise():
    experiment = Experiment("x", SVIC.config_type, common.run_seeds, {"m": "a measure"},
                            judgements={"j": "m", "k": "m"},
                            censors={"k": (lambda config: config.time_limit * 2, "s")})
    config = SVIC.config_type(max_trials=7, time_limit=3.0)
    assert experiment.censored_at(config, "j") == 7 and experiment.unit("j") == "trials"
    assert experiment.censored_at(config, "k") == 6.0 and experiment.unit("k") == "s"
