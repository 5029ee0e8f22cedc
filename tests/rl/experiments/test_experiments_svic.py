"""The SVIC experiments (rl.experiments): claim checks on constructed records, small
real runs of each experiment and their scripts."""

import csv
import importlib
import math
import pathlib
import sys

import numpy as np
import pytest

from rl.common.stats import censored_quantiles
from rl.experiments import common, figure_1_4, reinforcement, svic_study
from rl.svic import SVICConfig, TrialRecord

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"


def seed_records(seed, failures, balanced=True, greedy_after=None, peak=1.0):
    """`failures` failed trials, then (if balanced) one 600 s trial; the greedy trial
    balances after learning trial `greedy_after` (None: never)."""
    out = []
    for trial in range(1, failures + 2 if balanced else failures + 1):
        last = balanced and trial == failures + 1
        greedy = greedy_after is not None and trial >= greedy_after
        out.append(TrialRecord(seed, trial, 30000 if last else 100, not last, last,
                               peak, 5.0, 30000 if greedy else 50, greedy,
                               peak if greedy else 0.5, 3.0, 0))
    return out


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


def test_figure_1_4_small_run_writes_everything(tmp_path):
    config = figure_1_4.Figure14Config(seeds=3, max_trials=4, time_limit=1.0, value_points=5)
    results = figure_1_4.run(config)
    out = figure_1_4.write(results, tmp_path)
    with open(out / "trials.csv") as f:
        trials = list(csv.DictReader(f))
    assert {row["run"] for row in trials} == {"unbounded", "track ±2.4 m"}
    per_run = sum(r["run"] == "unbounded" for r in trials)
    assert per_run == len(results["runs"][0]["records"]) and 3 <= per_run <= 12
    assert len(list(csv.reader(open(out / "seeds.csv")))) == 1 + 2 * 3
    report = (out / "report.md").read_text()
    assert "balances after 38 failures" in report.lower() and report.count("**") >= 8
    for name in ("figure_1_4.png", "ecdf.png", "cart.png", "value.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    assert results["value"]["action"].shape == (5, 5)
    again = figure_1_4.run(config)
    assert again["runs"][1]["records"] == results["runs"][1]["records"]


def test_study_runs_variants_on_its_own_seeds(tmp_path):
    config = svic_study.StudyConfig(seeds=2, max_trials=3, time_limit=1.0, workers=1,
                                    variants="defaults,trace 0.8")
    assert config.seed_list == [1000, 1001]
    results = svic_study.run(config)
    assert [row["name"] for row in results["rows"]] == ["defaults", "trace 0.8"]
    assert results["rows"][1]["svic"].trace == 0.8
    out = svic_study.write(results, tmp_path)
    assert len(list(csv.reader(open(out / "study.csv")))) == 3
    assert "Not varied" in (out / "report.md").read_text()
    with pytest.raises(ValueError, match="not among"):
        svic_study.StudyConfig(variants="no such variant")


def test_every_study_variant_is_a_valid_config():
    config = svic_study.StudyConfig(seeds=1, max_trials=1)
    assert len(config.selected()) >= 20 and config.selected()[0][0] == "defaults"


def test_every_study_variant_can_be_chosen_by_name():
    for name, *_ in svic_study.available_variants():
        chosen = svic_study.StudyConfig(seeds=1, max_trials=1, variants=name).selected()
        assert [v[0] for v in chosen] == [name]


def test_reinforcement_small_run(tmp_path):
    config = reinforcement.ReinforcementConfig(seeds=2, continuous_trials=3, goal_trials=10,
                                               goal_time_limit=0.5)
    results = reinforcement.run(config)
    assert len(results["goal"]) == 20          # every goal trial runs
    assert all(r["trials"] == 10 for r in results["goal_rows"])
    out = reinforcement.write(results, tmp_path)
    assert "a few seconds" in (out / "report.md").read_text()
    assert (out / "reinforcement.png").exists()


def test_learning_time_sums_the_trials_before_balance():
    records = seed_records(0, 3, greedy_after=2)
    times = reinforcement.learning_time(records, [0])
    assert times["learning"][0][0] == pytest.approx(3 * 100 * 0.02)
    assert times["greedy"][0][0] == pytest.approx(2 * 100 * 0.02)


@pytest.mark.parametrize("script", ["figure_1_4", "svic_study", "reinforcement"])
def test_scripts_help_and_bad_flags(script, tmp_path):
    sys.path.insert(0, str(SCRIPTS))
    from script_helpers import run_main

    main = importlib.import_module(script).main
    result = run_main(main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout
    result = run_main(main, ["--out", str(tmp_path / "x"), "--seeds", "0"])
    assert result.returncode == 2 and "seeds" in result.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()


def test_learner_overrides_are_checked():
    with pytest.raises(ValueError, match="unknown SVICConfig fields"):
        figure_1_4.Figure14Config(learner='{"nope": 1}')
    assert figure_1_4.Figure14Config(learner='{"trace": 0.8}').svic_config().trace == 0.8


def test_greedy_time_til_failure_holds_after_the_greedy_balance():
    records = seed_records(0, 4, greedy_after=3)
    ttf = common.time_til_failure(records, [0], 6, 600.0, "greedy")
    assert list(ttf[0]) == [1.0, 1.0, 600.0, 600.0, 600.0, 600.0]


def test_reproduce_sizes_keep_seeds_apart():
    sys.path.insert(0, str(SCRIPTS))
    import reproduce

    figure = reproduce.SVIC_SIZES[figure_1_4]
    study = reproduce.SVIC_SIZES[svic_study]
    assert figure.seeds >= 32 and study.seeds >= 8
    assert not set(figure.seed_list) & set(study.seed_list)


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


def test_figure_1_4_tuned_rows_follow_the_chapter_rows_of_their_track_and_judgement(tmp_path):
    config = figure_1_4.Figure14Config(seeds=2, max_trials=2, time_limit=0.5, value_points=3,
                                       tuned="chapter-a, track")
    assert figure_1_4.Figure14Config().tuned == ""        # off by default: no extra cost
    results = figure_1_4.run(config)
    names = [entry["name"] for entry in results["runs"]]
    assert names == ["unbounded", "track ±2.4 m", "unbounded, tuned chapter-a",
                     "track ±2.4 m, tuned track"]
    tuned = results["runs"][2]["svic"]
    assert tuned == SVICConfig.preset("chapter-a", max_trials=2, time_limit=0.5)
    rows = [line.split(" | ")[:2] for line in figure_1_4.report(results).splitlines()
            if line.startswith(("| unbounded", "| track ±"))]
    (a, b) = (common.JUDGEMENT_NAMES[j] for j in ("learning", "greedy"))
    n = SVICConfig.preset("track").greedy_starts
    assert n > 1 and results["runs"][3]["svic"].greedy_starts == n
    starts = (f"(b) {n} greedy trials in a row after it, each from its own start, "
              "last the time limit")
    assert rows == [["| unbounded", a], ["| unbounded, tuned chapter-a", a], ["| unbounded", b],
                    ["| track ±2.4 m", a], ["| track ±2.4 m", b],
                    ["| track ±2.4 m, tuned track", starts]]
    out = figure_1_4.write(results, tmp_path)
    assert "SVICConfig.preset(NAME)" in (out / "report.md").read_text()
    with pytest.raises(ValueError, match="unknown SVIC preset 'nope'"):
        figure_1_4.Figure14Config(tuned="nope")
