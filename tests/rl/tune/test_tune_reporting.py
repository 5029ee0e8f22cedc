"""What a finished study writes (`rl.tune.reporting`): trials.csv, best.json, study.png and
report.md, from a study's results, without running one."""

import csv
import json

import optuna

from rl.tune import reporting
from tune_helpers import TINY, tiny

DISTRIBUTIONS = {"learning_rate": optuna.distributions.FloatDistribution(0.05, 0.9, log=True),
                 "num_partitions": optuna.distributions.IntDistribution(2, 6)}


def trial(number, value, balanced, state=optuna.trial.TrialState.COMPLETE, **attrs):
    made = optuna.trial.create_trial(
        state=state, value=value if state == optuna.trial.TrialState.COMPLETE else None,
        params={"learning_rate": 0.1 * (number + 1), "num_partitions": 2 + number},
        distributions=DISTRIBUTIONS, user_attrs={"balanced": balanced, **attrs})
    made.number = number
    return made


def results(tuning=None):
    """A study's results as `rl.tune.report` gives them: two complete trials and a pruned
    one; the best balanced both tuning seeds, the base neither report seed."""
    tuning = tuning or tiny()
    trials = [trial(0, 3.0, 0.5), trial(1, 1.0, 1.0, worker="host:1"),
              trial(2, None, 0.0, optuna.trial.TrialState.PRUNED, refused="choose one")]
    searched = {"learning_rate": 0.2, "num_partitions": 3}
    return {"tuning": tuning, "trials": trials, "searched": searched,
            "settings": {**TINY, **searched}, "importances": {"learning_rate": 0.7,
                                                              "num_partitions": float("nan")},
            "provenance": {"storage": "sqlite:///study.db", "optuna": optuna.__version__,
                           "sampler": "TPESampler(seed=0)", "best_trial": 1,
                           "tuning_score": 1.0, "tuning_balanced": 1.0},
            "report": {"seeds": [10, 11, 12], "budget": 3, "balanced": 0.5, "q1": 1.0,
                       "median": 3.0, "q3": 3.0, "failures": [1, None, None]},
            "base_report": {"seeds": [10, 11, 12], "budget": 3, "balanced": 0.0, "q1": 3.0,
                            "median": 3.0, "q3": 3.0, "failures": [None] * 3}}


def test_a_study_s_score_is_named_by_its_quantile():
    assert reporting.objective_name(0.5) == "median"
    assert reporting.objective_name(0.9) == "0.9-quantile"
    assert reporting.score_name(0.25) == "0.25-quantile + shortfall"


def test_the_trials_are_rows_of_their_parameters_scores_and_refusals(tmp_path):
    made = results()
    header, rows = reporting.trial_rows(made["tuning"], made["trials"])
    assert header[:6] == ["number", "state", "value", "balanced", "learning_rate",
                          "num_partitions"]
    assert [row[:6] for row in rows] == [[0, "COMPLETE", 3.0, 0.5, 0.1, 2],
                                         [1, "COMPLETE", 1.0, 1.0, 0.2, 3],
                                         [2, "PRUNED", "", 0.0, 0.30000000000000004, 4]]
    assert rows[1][header.index("worker")] == "host:1"
    assert rows[2][header.index("refused")] == "choose one"
    reporting.write_trials(made["tuning"], made["trials"], tmp_path)
    with open(tmp_path / reporting.TRIALS, newline="") as f:
        assert next(csv.reader(f)) == header


def test_the_report_shows_a_censored_quantile_as_beyond_the_budget():
    text = reporting.markdown(results())
    assert text.startswith("# Tuning svic: ")
    assert "| best | 50% | 1 | — | — |" in text and "| base | 0% | — | — | — |" in text
    assert "On the report seeds 10–12, never tuned on" in text
    assert "tuning seeds 0, 1." in text             # two seeds are listed, not a range
    assert "2 complete trials (1 combinations the config refused, 0 failed" in text
    assert "| `num_partitions` | int in [2, 6] | 3 |" in text


def test_a_finished_study_writes_its_four_files(tmp_path):
    out = reporting.write(results(), tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == ["best.json", "report.md", "study.png",
                                                     "trials.csv"]
    best = json.loads((out / reporting.BEST).read_text())
    assert best["searched"] == {"learning_rate": 0.2, "num_partitions": 3}
    assert best["importances"] == {"learning_rate": 0.7}       # NaN is no importance
    assert (out / reporting.FIGURE).read_bytes()[:4] == b"\x89PNG"
