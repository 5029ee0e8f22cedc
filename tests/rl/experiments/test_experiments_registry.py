"""The lab's experiments by name (`rl.experiments.registry`): each under its own name,
pickled by reference as a spawned worker receives it, and the tunable ones."""

import pickle

from rl.experiments.registry import EXPERIMENTS, TUNABLE


def test_the_registry_names_each_experiment_by_its_name_and_pickles_by_reference():
    assert sorted(EXPERIMENTS) == ["ase_ace", "cmac", "sb3", "svi", "svic", "svic_goal"]
    for name, experiment in EXPERIMENTS.items():
        assert experiment.name == name
        data = pickle.dumps(experiment)       # what a spawned local worker receives
        assert experiment.run_seeds.__module__.encode() in data
        assert pickle.loads(data) == experiment


def test_the_tunable_experiments_are_those_with_judgements():
    assert sorted(TUNABLE) == ["ase_ace", "sb3", "svic", "svic_goal"]
    assert all(TUNABLE[name] is EXPERIMENTS[name] for name in TUNABLE)
    assert EXPERIMENTS["svic"].censored_at(EXPERIMENTS["svic"].config_type(max_trials=5),
                                           "learning") == 5
