"""Each seed's greedy policy kept at its first balanced judgement: exactly the weights its
trial ran with, kept across a resume, refused where it does not fit."""

import json

import numpy as np
import pytest

import tasks
from rl.experiments import training
from rl.svic.policy_files import KeptPolicies
from rl.svic import SVIC, SVICConfig, GreedyPolicy, cmac_weights, seed_streams

SEEDS = [0, 1, 2]
CONFIG = SVICConfig(max_trials=8, time_limit=3.0, stop_when_balanced=False)


def greedy_trial(config, seed, number, policy):
    """Greedy trial `number` (1, 2, ...) of seed `seed` rerun by `policy` on its own
    tasks.load twin: (steps, lasted the limit, peak |ẋ|, final |x|)."""
    env = tasks.load("cartpole", config.task, {**config.task_kwargs(),
                                               "random": seed_streams(seed)[1]})
    for _ in range(number):
        timestep = env.reset()
    steps, peak = 0, 0.0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
        peak = max(peak, abs(float(timestep.observation["state"][2])))
    return (steps, timestep.discount == 1.0, peak,
            abs(float(timestep.observation["cart_position"])))


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    learner, log = training.start(run_dir, CONFIG, SEEDS)
    training.train(run_dir, learner, log, checkpoint_every=50)
    return run_dir, learner


def test_weights_as_a_record_is_yielded_rerun_its_greedy_trial_step_for_step():
    learner = SVIC(CONFIG, SEEDS)
    greedy_trials = dict.fromkeys(SEEDS, 0)
    checked = 0
    for record in learner.train():
        if record.greedy_steps < 0:
            continue
        greedy_trials[record.seed] += 1
        policy = GreedyPolicy(CONFIG, training.seed_weights(learner, record.seed))
        assert greedy_trial(CONFIG, record.seed, greedy_trials[record.seed], policy) == (
            record.greedy_steps, record.greedy_balanced, record.greedy_peak_speed,
            record.greedy_final_position), record
        checked += 1
    assert checked >= 10 and any(not r.greedy_balanced for r in learner.records if
                                 r.greedy_steps >= 0)


def test_the_kept_greedy_policy_is_the_one_its_balanced_greedy_trial_ran(trained):
    run_dir, learner = trained
    kept = KeptPolicies.load(run_dir / "kept")
    assert kept.judgements == ("greedy", "learning")
    policies = kept.policy_set("greedy")
    assert len(policies.seeds) >= 2
    for seed in policies.seeds:
        own = [r for r in learner.records if r.seed == seed]
        first = next(r for r in own if r.greedy_balanced)
        assert kept.trial("greedy", seed) == first.trial < CONFIG.max_trials
        number = sum(r.greedy_steps >= 0 for r in own[:first.trial])
        assert greedy_trial(CONFIG, seed, number, policies.policy(seed)) == (
            first.greedy_steps, True, first.greedy_peak_speed, first.greedy_final_position)
    # learning went on, and the final policy is another one
    final = cmac_weights(learner.cmac)
    assert not np.array_equal(policies.weights, final[..., [SEEDS.index(s) for s in
                                                            policies.seeds], :, :])


def test_the_learning_judgement_keeps_the_weights_after_its_trial(tmp_path):
    for greedy_trials in (True, False):
        config = SVICConfig(max_trials=10, time_limit=1.0, stop_when_balanced=False,
                            greedy_trials=greedy_trials)
        run_dir = tmp_path / str(greedy_trials)
        learner, log = training.start(run_dir, config, SEEDS)
        training.train(run_dir, learner, log)
        kept = KeptPolicies.load(run_dir / "kept")
        assert kept.judgements[0] == ("greedy" if greedy_trials else "learning")
        policies = kept.policy_set("learning")
        assert policies.seeds
        for seed in policies.seeds:
            trial = kept.trial("learning", seed)
            assert trial == next(r.trial for r in learner.records
                                 if r.seed == seed and r.balanced)
            # the same seed stopped after that trial ends with those weights
            alone = SVIC(SVICConfig(**{**config.to_dict(), "max_trials": trial}), [seed])
            alone.run()
            np.testing.assert_array_equal(policies.weights[..., policies.seeds.index(seed),
                                                           :, :],
                                          cmac_weights(alone.cmac)[..., 0, :, :])


def kept_arrays(run_dir):
    kept = KeptPolicies.load(run_dir / "kept")
    return {j: (kept.trials[j].tolist(), kept.weights[j]) for j in kept.judgements}


def test_a_resumed_run_keeps_the_same_policies(tmp_path, trained):
    whole, _ = trained
    run_dir = tmp_path / "killed"
    learner, log = training.start(run_dir, CONFIG, SEEDS)
    events = []

    def stop_after_the_second_kept(record):
        if record.greedy_balanced and record.seed not in events:
            events.append(record.seed)
        if len(events) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        training.train(run_dir, learner, log, checkpoint_every=50,
                       progress=stop_after_the_second_kept)
    # kept.json holds a policy the checkpoint's records do not show yet
    saved = SVIC.load(run_dir / "checkpoint.json")
    assert KeptPolicies.load(run_dir / "kept").trial("greedy", events[1]) is not None
    assert not any(r.greedy_balanced and r.seed == events[1] for r in saved.records)

    learner, log = training.resume(run_dir)
    assert KeptPolicies.load(run_dir / "kept").trial("greedy", events[1]) is None
    training.train(run_dir, learner, log, checkpoint_every=50)
    expected, got = kept_arrays(whole), kept_arrays(run_dir)
    assert expected.keys() == got.keys()
    for judgement in expected:
        assert got[judgement][0] == expected[judgement][0]
        np.testing.assert_array_equal(got[judgement][1], expected[judgement][1])
    assert (run_dir / "trials.csv").read_text() == (whole / "trials.csv").read_text()


def test_kept_policies_refuse_what_does_not_fit(tmp_path, trained):
    run_dir, learner = trained
    kept = KeptPolicies.load(run_dir / "kept")
    seed = kept.policy_set("greedy").seeds[0]
    earlier = [r for r in learner.records if not (r.seed == seed and r.greedy_balanced)]
    with pytest.raises(ValueError, match=f"seed {seed}'s greedy policy"):
        KeptPolicies.load(run_dir / "kept").cut_back(
            [r._replace(trial=r.trial + 1) if r.seed == seed else r for r in learner.records])
    cut = KeptPolicies.load(run_dir / "kept")
    cut.cut_back(earlier)
    assert cut.trial("greedy", seed) is None
    with pytest.raises(ValueError, match="judgement"):
        kept.keep("other", 0, 1, kept.weights["greedy"][..., 0, :, :])
    with pytest.raises(ValueError, match="trial"):
        kept.keep("greedy", 0, 0, kept.weights["greedy"][..., 0, :, :])
    with pytest.raises(ValueError, match="one seed's finite weights"):
        kept.keep("greedy", 0, 1, kept.weights["greedy"][..., 0, :, :1])
    path = tmp_path / "bad.json"
    metadata = json.loads((run_dir / "kept.json").read_text())
    for change, field in (({"kind": "SVIC"}, "kind"), ({"seeds": [1, 1, 2]}, "seeds"),
                          ({"config": {"learning_rate": 7}}, "config")):
        path.write_text(json.dumps({**metadata, **change}))
        (tmp_path / metadata["arrays"]["file"]).write_bytes(
            (run_dir / metadata["arrays"]["file"]).read_bytes())
        with pytest.raises(ValueError, match=field):
            KeptPolicies.load(path)
    other = KeptPolicies(SVICConfig(greedy_trials=False), SEEDS)
    (tmp_path / "run").mkdir()
    other.save(tmp_path / "run" / "kept")
    with pytest.raises(ValueError, match="another run"):
        training.read_kept(tmp_path / "run", learner)
