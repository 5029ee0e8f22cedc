"""What the SVIC experiments share (`rl.experiments.common`): the check of the chapter's
claim on constructed records, failures under both judgements, rows of trial records,
time-til-failure, the sweep job's simulated seconds and the experiments' options."""

import math

import pytest

from experiment_records import seed_records
from rl.common.stats import censored_quantiles
from rl.experiments import common
from rl.model_control import ModelControlConfig
from rl.svic import SVICConfig, TrialRecord


def test_claim_holds_when_the_median_is_38():
    counts = [30, 34, 38, 38, 38, 42, 45]
    records = [r for s, n in enumerate(counts) for r in seed_records(s, n)]
    stats = common.judgement_stats(records, range(len(counts)), "learning", 3.0)
    assert (stats["q1"], stats["median"], stats["q3"]) == (34, 38, 42)
    assert stats["verdict"] == "holds" and stats["balanced"] == 1.0
    assert stats["median_peak_speed"] == 1.0 and stats["within_speed_bound"] == 1.0


def test_claim_verdicts():
    assert common.claim_verdict((10, 20, 30)) == "holds (fewer failures)"
    assert common.claim_verdict((39, 60, 90)) == "does not hold"
    assert common.claim_verdict((20, math.inf, math.inf)) == "does not hold"
    assert common.claim_verdict((38, 38, 38)) == "holds"


def test_unbalanced_seeds_count_beyond_the_budget():
    records = (seed_records(0, 5) + seed_records(1, 100, balanced=False)
               + seed_records(2, 100, balanced=False))
    count, balanced = common.failures(records, [0, 1, 2], "learning")
    assert list(count) == [5, 100, 100] and list(balanced) == [True, False, False]
    q1, median, q3 = censored_quantiles(count, balanced)
    assert q1 == 5 and math.isinf(median) and math.isinf(q3)


def test_greedy_judgement_counts_failures_before_the_greedy_balance():
    records = seed_records(0, 50, greedy_after=12, peak=7.0)
    stats = common.judgement_stats(records, [0], "greedy", 3.0)
    assert stats["median"] == 11 and stats["within_speed_bound"] == 0.0
    assert common.judgement_stats(records, [0], "learning")["median"] == 50


def test_record_rows_and_time_til_failure():
    records = seed_records(0, 2)
    header, rows = common.record_rows(records, run="x")
    assert header[:3] == ["run", "seed", "trial"] and rows[0][:5] == ["x", 0, 1, 100, 1]
    ttf = common.time_til_failure(records, [0], 5, 600.0)
    assert list(ttf[0]) == [2.0, 2.0, 600.0, 600.0, 600.0]


def test_greedy_time_til_failure_holds_after_the_greedy_balance():
    records = seed_records(0, 4, greedy_after=3)
    ttf = common.time_til_failure(records, [0], 6, 600.0, "greedy")
    assert list(ttf[0]) == [1.0, 1.0, 600.0, 600.0, 600.0, 600.0]


def test_the_svic_experiment_measures_simulated_seconds_to_balance():
    config = SVICConfig(time_limit=0.1, max_trials=3)       # 5 steps: the first trial lasts
    rows = common.run_seeds(config, [0, 1])
    for row in rows:
        trial = row["balanced_trial"]
        own = [TrialRecord.from_dict(r) for r in row["records"]]
        assert row["learning_seconds_to_balance"] == pytest.approx(
            sum(r.steps for r in own[:trial - 1]) * 0.02)
        greedy = row["greedy_balanced_trial"]
        assert (row["greedy_seconds_to_balance"] is None) == (greedy is None)
    assert common.simulated_budget(config) == pytest.approx(0.3)


def test_a_learner_option_is_a_json_object_of_the_config_s_fields():
    assert common.learner_overrides("") == {}
    assert common.learner_overrides('{"trace": 0.8}') == {"trace": 0.8}
    assert common.learner_overrides('{"ridge": 2.0}', ModelControlConfig) == {"ridge": 2.0}
    for text, message in (("{", "learner must be a JSON object of SVICConfig fields, got '{': "),
                          ("[1]", "learner must be a JSON object of SVICConfig fields, got"),
                          ('{"nope": 1}', "learner: unknown SVICConfig fields \\['nope'\\]")):
        with pytest.raises(ValueError, match=message):
            common.learner_overrides(text)
    with pytest.raises(ValueError, match="unknown ModelControlConfig fields \\['trace'\\]"):
        common.learner_overrides('{"trace": 0.8}', ModelControlConfig)


def test_a_list_option_names_its_entries_in_order():
    assert common.name_list(" b, a ,,c", "tuned") == ["b", "a", "c"]
    assert common.name_list("", "tuned") == []
    assert common.name_list("x,y", "tasks", ("x", "y", "z"), at_least_one=True) == ["x", "y"]
    with pytest.raises(ValueError, match="tasks must be a comma-separated list of "
                                         "\\('x', 'y'\\), got 'x,w'"):
        common.name_list("x,w", "tasks", ("x", "y"))
    with pytest.raises(ValueError, match="tasks must be a comma-separated list"):
        common.name_list(" ", "tasks", ("x",), at_least_one=True)
    with pytest.raises(TypeError, match="tuned must be a comma-separated list, got 3"):
        common.name_list(3, "tuned")
