"""A training run's directory (`rl.experiments.training`): trials.csv written and read back
as the records, a new run refusing to overwrite one, a resume refusing what is not a run,
and one-environment-at-a-time evaluation of its policies. The resume after a kill is tested
with the policies it keeps (tests/rl/svic/test_svic_policy_files.py) and through the script
(tests/scripts/test_train_svic.py)."""

import json

import pytest

from rl.experiments import training
from rl.svic import SVICConfig, policy_files

CONFIG = SVICConfig(max_trials=3, time_limit=1.0, stop_when_balanced=False)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    learner, log = training.start(run_dir, CONFIG, [4, 7])
    training.train(run_dir, learner, log)
    return run_dir, learner


def test_trials_csv_reads_back_as_the_learners_records(run):
    run_dir, learner = run
    assert training.read_trials(run_dir / "trials.csv") == learner.records
    assert len(learner.records) == 2 * CONFIG.max_trials
    assert json.loads((run_dir / "config.json").read_text()) == {"svic": CONFIG.to_dict(),
                                                                 "seeds": [4, 7]}


def test_a_run_directory_is_never_started_twice(run):
    run_dir, _ = run
    before = (run_dir / "trials.csv").read_bytes()
    with pytest.raises(ValueError, match="already holds a run; resume it with --resume"):
        training.start(run_dir, CONFIG, [4, 7])
    assert (run_dir / "trials.csv").read_bytes() == before


def test_resume_names_what_is_not_a_run(tmp_path):
    with pytest.raises(ValueError, match="is not a training run's config"):
        training.resume(tmp_path)
    (tmp_path / "config.json").write_text(json.dumps({"svic": CONFIG.to_dict(), "seeds": [1]}))
    with pytest.raises(ValueError, match="holds no checkpoint to resume"):
        training.resume(tmp_path)


def test_a_trial_log_resumed_keeps_only_complete_rows(tmp_path, run):
    run_dir, learner = run
    path = tmp_path / "trials.csv"
    path.write_text((run_dir / "trials.csv").read_text() + "4,9,1")     # a row cut short
    training.TrialLog(path, resume_count=3).close()
    assert training.read_trials(path) == learner.records[:3]
    with pytest.raises(ValueError, match="holds 3 rows, fewer than the checkpoint's 5"):
        training.TrialLog(path, resume_count=5)


def test_evaluate_runs_each_policy_on_its_own_environment_seeds(run):
    run_dir, _ = run
    policies = policy_files.load_policies(run_dir / "policies")
    rows = training.evaluate(policies, CONFIG, episodes=2, time_limit=0.5)
    assert [(row["seed"], row["episode"]) for row in rows] == [(4, 0), (4, 1), (7, 0), (7, 1)]
    for row in rows:
        assert 0 < row["steps"] <= 25 and row["seconds"] == round(row["steps"] * 0.02, 2)
        assert row["balanced"] == (row["steps"] == 25)
    assert training.evaluate(policies, CONFIG, episodes=2, time_limit=0.5) == rows
