"""Any cart-pole controller loaded by name (`rl.svic.controllers.load`): the built-in ones,
and a trained seed's greedy policy from a run or its files, kept policies first, with
the line saying which it took and the run's own task."""

import json
import shutil

import numpy as np
import pytest

from rl.experiments import training
from rl.svic import SVICConfig, GreedyPolicy, cmac_weights, controllers
from rl.svic.policy_files import KeptPolicies, load_policy_set
from tasks.controllers import BangBang, RandomActions

PROBE = {"state": np.array([0.01, -0.2, 0.3]), "cart_position": 0.0}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A real run of seeds 4 and 7 on a ±2.4 m track, both kept by (b) and (a)."""
    run_dir = tmp_path_factory.mktemp("run")
    config = SVICConfig(max_trials=6, time_limit=0.5, track_limit=2.4)
    learner, log = training.start(run_dir, config, seeds=[4, 7])
    training.train(run_dir, learner, log, checkpoint_every=50)
    kept = KeptPolicies.load(run_dir / "kept.json")
    assert (kept.trials["greedy"] > 0).all() and (kept.trials["learning"] > 0).all()
    return run_dir, learner, kept


def same(policy, weights):
    """Whether `policy` acts by `weights` (one seed's, `cmac_weights`' layout less the seed)."""
    return np.array_equal(policy.action_values(PROBE),
                          GreedyPolicy(policy.config, weights).action_values(PROBE))


def test_load_builds_the_built_in_controllers():
    controller = controllers.load("bang-bang")
    assert isinstance(controller.policy, BangBang) and controller.policies is None
    assert isinstance(controllers.load("random", seed=3).policy, RandomActions)
    assert controllers.load("random", seed=3).taken == "random actions (stream 3)"
    assert controllers.load("bang-bang").task("barto") == ("barto", {})
    assert controllers.load("bang-bang").task() == ("balance", {})


@pytest.mark.parametrize("which", ["dir", "kept"])
def test_a_run_or_its_kept_file_means_the_kept_b_policy(trained, which):
    run_dir, _, kept = trained
    path = run_dir if which == "dir" else run_dir / "kept.json"
    controller = controllers.load(path, seed=7)
    assert controller.taken == (f"seed 7's kept (b) policy from {run_dir / 'kept.json'} "
                                f"(kept at trial {kept.trial('greedy', 7)})")
    assert same(controller.policy, kept.weights["greedy"][..., 1, :, :])
    assert controller.policies.seeds == (7,)
    first = controllers.load(path)
    assert first.taken.startswith("seed 4's kept (b) policy")
    learning = controllers.load(path, seed=7, kept="a")
    assert learning.taken.startswith(f"seed 7's kept (a) policy from {run_dir / 'kept.json'}")
    assert same(learning.policy, kept.weights["learning"][..., 1, :, :])


def test_a_seed_without_a_kept_b_policy_falls_back_to_kept_a_then_final(trained, tmp_path):
    run_dir, learner, kept = trained
    shutil.copytree(run_dir, tmp_path / "run")
    partial = KeptPolicies(kept.config, kept.seeds)
    partial.keep("learning", 0, 2, kept.weights["learning"][..., 0, :, :])
    partial.save(tmp_path / "run" / "kept")
    seed4 = controllers.load(tmp_path / "run")
    assert seed4.taken == (f"seed 4's kept (a) policy from {tmp_path / 'run' / 'kept.json'} "
                           "(kept at trial 2; no kept (b) policy)")
    seed7 = controllers.load(tmp_path / "run", seed=7)
    assert seed7.taken == (f"seed 7's final policy from {tmp_path / 'run' / 'policies.json'} "
                           "(no kept (b) or kept (a) policy)")
    assert same(seed7.policy, cmac_weights(learner.cmac)[..., 1, :, :])
    with pytest.raises(ValueError, match=r"holds no kept \(b\) policy of seed 7"):
        controllers.load(tmp_path / "run", seed=7, kept="b")


def test_a_run_without_kept_json_falls_back_and_says_so(trained, tmp_path):
    run_dir, learner, _ = trained
    shutil.copytree(run_dir, tmp_path / "run", ignore=shutil.ignore_patterns("kept*"))
    controller = controllers.load(tmp_path / "run", seed=7)
    assert controller.taken == f"seed 7's final policy from {tmp_path / 'run' / 'policies.json'}"
    final = load_policy_set(run_dir / "policies.json")
    assert same(controller.policy, final.weights[..., 1, :, :])
    for path in tmp_path.glob("run/policies*"):
        path.unlink()
    latest = controllers.load(tmp_path / "run")
    assert latest.taken == (f"seed 4's latest policy from {tmp_path / 'run' / 'checkpoint.json'} "
                            "(its learner's last checkpoint)")
    with pytest.raises(ValueError, match="holds no kept.json"):
        controllers.load(tmp_path / "run", kept="a")


@pytest.mark.parametrize("name", ["policies", "checkpoint"])
def test_the_final_and_latest_files_by_name(trained, name):
    run_dir, learner, _ = trained
    controller = controllers.load(run_dir / f"{name}.json", seed=7)
    assert same(controller.policy, cmac_weights(learner.cmac)[..., 1, :, :])
    assert controller.taken.startswith("seed 7's " + {"policies": "final",
                                                      "checkpoint": "latest"}[name])


def test_a_trained_controller_runs_on_its_runs_task(trained):
    run_dir, _, _ = trained
    controller = controllers.load(run_dir)
    own = ("balance", {"time_limit": 0.5, "track_limit": 2.4, "force": 20.0, "num_actions": 3})
    assert controller.task() == own
    assert controller.task("balance", track_limit=2.4) == own      # the same task, asked for
    with pytest.raises(ValueError) as refused:
        controller.task("balance")
    assert str(refused.value) == (
        f"controller {run_dir} was trained on balance with track_limit 2.4, force 20, "
        "num_actions 3; the task asked for is balance with an unbounded track, force 20, "
        "num_actions 3; omit --task and the task's options to run it on its run's own task")
    with pytest.raises(ValueError, match="the task asked for is barto: balance with "
                                         "track_limit 2.4, force 10, num_actions 2"):
        controller.task("barto")
    with pytest.raises(ValueError, match="force 5"):
        controller.task(track_limit=2.4, force=5.0)


def test_load_names_what_it_cannot_use(trained, tmp_path):
    run_dir, _, _ = trained
    with pytest.raises(ValueError, match=r"no kept \(b\) or kept \(a\) or final policy of "
                                         r"seed 5 \(the run's seeds: \[4, 7\]\)"):
        controllers.load(run_dir, seed=5)
    with pytest.raises(ValueError, match="bang-bang"):
        controllers.load(tmp_path / "missing")
    with pytest.raises(ValueError, match="holds none of kept.json, policies.json"):
        controllers.load(tmp_path)
    with pytest.raises(ValueError, match="kept must be one of"):
        controllers.load(run_dir, kept="c")
    with pytest.raises(ValueError, match="bang-bang is built in"):
        controllers.load("bang-bang", kept="b")
    with pytest.raises(ValueError, match="policies.json is of kind 'SVIC policies'"):
        controllers.load(run_dir / "policies.json", kept="a")
    (tmp_path / "evaluation.csv").write_text("seed\n")
    with pytest.raises(ValueError, match="an evaluation .* give its run directory"):
        controllers.load(tmp_path / "evaluation.csv")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        controllers.load(bad)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"kind": "something else"}))
    with pytest.raises(ValueError, match="other.json: field 'kind'"):
        controllers.load(other)


def test_kept_b_needs_greedy_trials(tmp_path):
    config = SVICConfig(max_trials=1, time_limit=0.1, greedy_trials=False)
    learner, log = training.start(tmp_path, config, seeds=[0])
    training.train(tmp_path, learner, log)
    with pytest.raises(ValueError, match=r"no kept \(b\) policies: its run had no greedy"):
        controllers.load(tmp_path, kept="b")
    assert controllers.load(tmp_path).taken.startswith("seed 0's kept (a) policy")
