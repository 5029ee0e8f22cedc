"""Any cart-pole controller loaded by name (`rl.svic.controllers.load`): the built-in ones
and a trained seed's greedy policy from a run or its files."""

import json

import numpy as np
import pytest

from rl.svic import controllers
from rl.experiments import training
from rl.svic import SVICConfig, GreedyPolicy
from tasks.controllers import BangBang, RandomActions


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    config = SVICConfig(max_trials=3, time_limit=2.0)
    learner, log = training.start(run_dir, config, seeds=[4, 7])
    training.train(run_dir, learner, log, checkpoint_every=50)
    return run_dir, learner


def test_load_builds_the_built_in_controllers():
    assert isinstance(controllers.load("bang-bang"), BangBang)
    assert isinstance(controllers.load("random", seed=3), RandomActions)


@pytest.mark.parametrize("which", ["dir", "policies", "checkpoint"])
def test_load_finds_a_trained_seed_in_a_run_or_its_files(trained, which):
    run_dir, learner = trained
    path = {"dir": run_dir, "policies": run_dir / "policies.json",
            "checkpoint": run_dir / "checkpoint.json"}[which]
    policy = controllers.load(path, seed=7)
    assert isinstance(policy, GreedyPolicy)
    probe = {"state": np.array([0.01, -0.2, 0.3]), "cart_position": 0.0}
    np.testing.assert_array_equal(policy.action_values(probe),
                                  learner.policy(1).action_values(probe))
    first = controllers.load(path)
    np.testing.assert_array_equal(first.action_values(probe),
                                  learner.policy(0).action_values(probe))


def test_load_names_what_it_cannot_use(trained, tmp_path):
    run_dir, _ = trained
    with pytest.raises(ValueError, match="seed 5"):
        controllers.load(run_dir, seed=5)
    with pytest.raises(ValueError, match="bang-bang"):
        controllers.load(tmp_path / "missing")
    with pytest.raises(ValueError, match="neither"):
        controllers.load(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        controllers.load(bad)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"kind": "something else"}))
    with pytest.raises(ValueError, match="other.json"):
        controllers.load(other)
