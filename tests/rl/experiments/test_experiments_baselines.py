"""rl.experiments.baselines: SB3's learners judged as every learner is, at tiny budgets."""

import csv
import json

import pytest

from rl.experiments import baselines
from rl.experiments.registry import EXPERIMENTS

TINY = dict(seeds=2, total_steps=1024, check_every=512, starts=4, num_envs=4)


@pytest.mark.parametrize("kwargs, match", [
    ({"algorithm": "a2c"}, "algorithm must be one of"), ({"task": "goal"}, "task must be one of"),
    ({"algorithm": "ppo", "buffer_size": 10}, r"ppo takes no \['buffer_size'\]"),
    ({"algorithm": "dqn", "n_steps": 10}, r"dqn takes no \['n_steps'\]"),
    ({"check_every": 0}, "check_every"), ({"learning_rate": -1.0}, "learning_rate"),
    ({"time_limit": 0.0}, "time_limit"), ({"net_arch": (64, 0)}, "net_arch"),
])
def test_bad_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        baselines.BaselinesConfig(**kwargs)


def test_settings_left_none_are_sb3s_and_decay_starts_from_its_default():
    assert baselines.BaselinesConfig().keywords() == {}
    kw = baselines.BaselinesConfig(linear_decay=True, n_steps=32, net_arch=(64, 64)).keywords()
    assert kw["n_steps"] == 32 and kw["policy_kwargs"] == {"net_arch": [64, 64]}
    assert kw["learning_rate"](1.0) == 3e-4 and kw["learning_rate"](0.5) == 1.5e-4
    assert kw["clip_range"](0.0) == 0.0
    assert baselines.BaselinesConfig(algorithm="dqn").budget_seconds() == 6000.0


def test_the_experiment_is_tunable_by_seconds_of_experience():
    experiment = EXPERIMENTS["sb3"]
    assert experiment.judgements == {"solved": "seconds_to_solve"}
    assert experiment.budget == "total_steps"
    assert experiment.censors["solved"][0](baselines.BaselinesConfig(total_steps=500)) == 10.0


sb3 = pytest.importorskip("stable_baselines3", reason="needs the baselines extra: make baselines")


@pytest.mark.parametrize("algorithm", ["ppo", "dqn"])
def test_a_learner_that_lasts_is_solved_at_its_first_check(algorithm, tmp_path):
    """With 0.1 s episodes any policy lasts: solved at the first check, 512 steps in."""
    extra = {"n_steps": 128} if algorithm == "ppo" else {"learning_starts": 64}
    config = baselines.BaselinesConfig(algorithm=algorithm, time_limit=0.1, **TINY, **extra)
    results = baselines.run(config)
    for seed in results["seeds"]:
        assert seed.solved_steps == 512 and len(seed.checks) == 1 and seed.checks[0][2] == 1.0
        assert seed.first_lasted_failures is not None and seed.cpu_seconds > 0
    baselines.write(results, tmp_path)
    rows = list(csv.DictReader(open(tmp_path / "seeds.csv")))
    assert [row["seconds_to_solve"] for row in rows] == ["10.24", "10.24"]
    summary = json.loads((tmp_path / "summary.json").read_text())["rows"]
    assert summary[0]["verdict"] == "2/2 solved" and summary[0]["seeds"] == 2


def test_a_learner_that_fails_is_censored_and_the_same_seed_repeats():
    config = baselines.BaselinesConfig(task="track", **TINY, n_steps=128)
    first, second = baselines.run_seeds(config, [5]), baselines.run_seeds(config, [5])
    assert first[0]["seconds_to_solve"] is None and first[0]["failures_to_solve"] is None
    assert {k: v for k, v in first[0].items() if k != "cpu_seconds"} == {
        k: v for k, v in second[0].items() if k != "cpu_seconds"}
