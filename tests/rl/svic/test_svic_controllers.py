"""The hand-written controllers and the loading of any controller by name."""

import json

import numpy as np
import pytest

import tasks
from rl.svic import controllers
from rl.experiments import training
from rl.svic import SVIC, SVICConfig, GreedyPolicy
from tasks.controllers import BangBang, RandomActions


def _run(policy, seconds, seed=0, start=None):
    env = tasks.load("cartpole", "balance", {"random": seed, "time_limit": seconds})
    timestep = env.reset()
    if start is not None:
        with env.physics.reset_context():
            env.physics.data.qpos[:], env.physics.data.qvel[:] = start
        timestep = env.step(2)
    steps, peak = 0, 0.0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
        peak = max(peak, abs(float(timestep.observation["cart_position"])))
    return timestep, peak


@pytest.mark.parametrize("start", [None, ([0.0, 0.15], [0.0, 0.0]), ([1.5, 0.0], [0.0, 0.0]),
                                   ([0.0, 0.05], [2.0, 0.0])])
def test_bang_bang_balances_and_keeps_the_cart_near_the_centre(start):
    timestep, peak = _run(BangBang(), 20.0, start=start)
    assert timestep.discount == 1.0         # truncated at the limit, not failed
    assert peak < 2.0


def test_bang_bang_pushes_toward_the_lean_and_rests_inside_the_deadband():
    policy = BangBang()
    lean = {"state": np.array([0.05, 0.0, 0.0]), "cart_position": np.float64(0.0)}
    assert policy(lean) == 0
    assert policy({**lean, "state": -lean["state"]}) == 1
    assert policy({**lean, "state": np.zeros(3)}) == 2


def test_random_actions_follow_their_seed():
    observation = {"state": np.zeros(3), "cart_position": 0.0}
    a, b = RandomActions(5), RandomActions(5)
    assert [a(observation) for _ in range(50)] == [b(observation) for _ in range(50)]
    assert set(a(observation) for _ in range(200)) == {0, 1, 2}


@pytest.mark.parametrize("kwargs, error", [
    ({"deadband": -1.0}, ValueError), ({"velocity_gain": "1"}, TypeError),
    ({"position_gain": float("nan")}, ValueError)])
def test_bang_bang_rejects_bad_gains(kwargs, error):
    with pytest.raises(error, match=next(iter(kwargs))):
        BangBang(**kwargs)


@pytest.mark.parametrize("observation, error", [
    ({"state": np.zeros(2), "cart_position": 0.0}, ValueError),
    ([0.0, 0.0, 0.0], TypeError), ({"state": np.zeros(3)}, TypeError)])
def test_controllers_reject_what_is_not_a_cart_pole_observation(observation, error):
    with pytest.raises(error, match="state"):
        BangBang()(observation)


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
