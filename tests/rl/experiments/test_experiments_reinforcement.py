"""Continuous and goal reinforcement (`rl.experiments.reinforcement`, scripts/reinforcement.py):
learning time, when a seed has learned the goal, goal runs that stop once every seed has,
the presets, and a small real run."""

import importlib
import math
import pathlib
import sys

import pytest

from experiment_records import seed_records
from rl.experiments import reinforcement, summary
from rl.svic import SVICConfig, TrialRecord

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"


def test_reinforcement_small_run(tmp_path):
    config = reinforcement.ReinforcementConfig(seeds=2, continuous_trials=3, goal_trials=10,
                                               goal_time_limit=0.5)
    results = reinforcement.run(config)
    assert len(results["goal"]) == 20          # every goal trial runs
    assert all(r["trials"] == 10 for r in results["goal_rows"])
    out = reinforcement.write(results, tmp_path)
    assert "a few seconds" in (out / "report.md").read_text()
    assert (out / "reinforcement.png").exists()
    rows = summary.read(out)
    assert [r["trials"] for r in rows] == [3, 3, 10] and {r["seeds"] for r in rows} == {2}
    assert "a few seconds" in rows[0]["claim"] and "Goal" in rows[2]["claim"]


def test_learning_time_sums_the_trials_before_balance():
    records = seed_records(0, 3, greedy_after=2)
    times = reinforcement.learning_time(records, [0])
    assert times["learning"][0][0] == pytest.approx(3 * 100 * 0.02)
    assert times["greedy"][0][0] == pytest.approx(2 * 100 * 0.02)


def test_the_script_s_help_and_bad_flags(tmp_path):
    sys.path.insert(0, str(SCRIPTS))
    from script_helpers import run_main

    main = importlib.import_module("reinforcement").main
    result = run_main(main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout
    result = run_main(main, ["--out", str(tmp_path / "x"), "--seeds", "0"])
    assert result.returncode == 2 and "seeds" in result.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()


def goal_records(seed, pattern):
    """Goal trials of `seed` from a pattern: G reached the goal, f failed, . timed out."""
    return [TrialRecord(seed, trial, 100, mark == "f", mark == ".", 1.0, 1.0, -1, False,
                        math.nan, math.nan, 0) for trial, mark in enumerate(pattern, 1)]


@pytest.mark.parametrize("pattern, trial", [("GGGGGGGG", 8), ("fGGGGGGGG", 9),
                                            ("GGf.GGGGGG", 10), ("GGGGGGGfffG", None),
                                            ("GGGGGGG", None), ("", None),
                                            ("ffffffffffGGGGGfGGG", 19)])
def test_a_seed_learned_the_goal_when_8_of_its_last_10_trials_reached_it(pattern, trial):
    hits = [reinforcement.reached_goal(r) for r in goal_records(0, pattern)]
    assert reinforcement.learned_trial(hits) == trial


def test_goal_outcomes_and_their_quartiles():
    records = (goal_records(0, "f" * 2 + "G" * 8) + goal_records(1, "G" * 20)
               + goal_records(2, "f." * 10))
    rows = reinforcement.goal_outcomes(records, [0, 1, 2])
    assert [r["learned_trial"] for r in rows] == [10, 8, None]
    assert [r["failures_to_learn"] for r in rows] == [2, 0, None]
    assert [r["first_reached"] for r in rows] == [3, 1, None]
    assert rows[2]["timed_out"] == 10 and rows[2]["failed"] == 10
    stats = reinforcement.goal_stats(rows, 20)
    assert stats["learned"] == pytest.approx(2 / 3)
    assert (stats["q1"], stats["median"], math.isinf(stats["q3"])) == (8, 10, True)
    assert math.isinf(stats["max"])


class _ScriptedLearner:
    """Stands in for SVIC: seed s's trials follow PATTERNS[s], then reach the goal."""

    PATTERNS = {0: "GGGGGGGG", 1: "ffffGGGGGGGGGG"}

    def __init__(self, config, seeds, nthread=1):
        self.seeds, self.records = list(seeds), []

    def train(self):
        for trial in range(1, 1000):
            for seed in self.seeds:
                mark = (self.PATTERNS[seed] + "G" * 1000)[trial - 1]
                record = goal_records(seed, mark)[0]._replace(trial=trial)
                self.records.append(record)
                yield record


def test_goal_runs_stop_once_every_seed_has_learned(monkeypatch):
    monkeypatch.setattr(reinforcement, "SVIC", _ScriptedLearner)
    config = SVICConfig(task="goal", include_cart_position=True, resolution=(3, 3, 3, 3),
                        max_trials=100, stop_when_balanced=False, greedy_trials=False)
    rows = reinforcement.goal_run_seeds(config, [0, 1])
    assert [r["trials_to_learn"] for r in rows] == [8, 12]
    assert [r["trials"] for r in rows] == [12, 12]          # seed 1 learned at trial 12
    assert [r["failures_to_learn"] for r in rows] == [0, 4]
    with pytest.raises(ValueError, match="goal task"):
        reinforcement.goal_run_seeds(SVICConfig(), [0])


def test_the_experiments_use_their_presets():
    config = reinforcement.ReinforcementConfig(seeds=1, continuous_trials=7, goal_trials=20)
    goal = config.goal_config()
    assert goal.include_cart_position and len(goal.resolution) == 4
    assert goal.cart_bounds[0] <= 0.9 and goal.cart_bounds[1] >= 1.1   # the box holds the goal
    assert (goal.task, goal.max_trials, goal.greedy_trials) == ("goal", 20, False)
    preset = SVICConfig.preset("continuous")
    continuous = config.continuous_config()
    assert continuous.task == "balance_continuous" and continuous.max_trials == 7
    assert continuous.learning_rate == preset.learning_rate
