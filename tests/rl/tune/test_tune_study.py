"""Optuna studies over learner configs (`rl.tune.study`): the objective, a tuning's
checks, and studies on real SVIC at tiny sizes and real SQLite storage."""

import json
import multiprocessing
import os
import pathlib
import signal

import numpy as np
import optuna
import pytest

from rl import tune
from rl.common import stats
from rl.experiments import common
from rl.experiments.registry import TUNABLE as EXPERIMENTS
from rl.tune.space import Param
from tune_helpers import SVIC, TINY, states, tiny

DOCS = pathlib.Path(__file__).resolve().parents[3] / "docs"


def test_censored_median_counts_an_unbalanced_seed_as_the_budget():
    assert tune.censored_median([1, 3, None], 10) == 3
    assert tune.censored_median([None, None, 2], 10) == 10
    assert tune.censored_median([2, None], 10) == 2          # the lower middle, a measured count
    assert tune.censored_median([7], 10) == 7
    assert tune.share_balanced([1, None, None, 4]) == 0.5
    with pytest.raises(ValueError):
        tune.censored_median([], 10)
    with pytest.raises(ValueError):
        tune.censored_median([-1, 2], 10)


def test_the_tuner_scores_by_the_lab_s_one_censored_quantile():
    assert tune.censored_quantile is stats.censored_quantile
    assert tune.censored_median is stats.censored_median


def test_a_study_at_a_quantile_scores_it_and_records_it(tmp_path):
    out = tmp_path / "run"
    _, results = tune.run(tiny(trials=2, quantile=0.9), out)
    study = optuna.load_study(study_name="svic-learning", storage=tune.storage_url(out))
    for trial in study.trials:
        assert trial.value == tune.shortfall_score(trial.user_attrs["outcome"]["failures"],
                                                   3, 0.9)
    provenance = results["provenance"]
    assert provenance["objective"] == "0.9-quantile + shortfall"
    assert provenance["tuning_score"] == tune.best_trial(study).value
    assert "0.9-quantile" in (out / "report.md").read_text()
    with pytest.raises(ValueError, match="differs in quantile"):
        tune.open_study(tiny(trials=2), tune.storage_url(out))
    assert "quantile" not in tiny().fingerprint()       # a median study's record as before


def test_the_shortfall_orders_the_trials_a_censored_quantile_ties():
    failures = [4, None, 2, 9, 1, 3, 6, 8, 5, 7]        # 9 of 10 balanced
    assert tune.shortfall_score(failures, 30, 0.9) == 9        # measured: no shortfall
    assert tune.shortfall_score(failures, 30, 0.95) == pytest.approx(30 + 30 * 0.05)
    assert tune.shortfall_score([None] * 10, 30, 0.9) == pytest.approx(30 + 30 * 0.9)
    half, most = [1] * 5 + [None] * 5, [1] * 7 + [None] * 3
    assert tune.censored_quantile(half, 30, 0.9) == tune.censored_quantile(most, 30, 0.9) == 30
    assert tune.shortfall_score(half, 30, 0.9) == pytest.approx(42)
    assert tune.shortfall_score(most, 30, 0.9) == pytest.approx(36)
    rng = np.random.default_rng(1)
    for _ in range(300):
        quantile, budget = rng.uniform(0.05, 0.95), int(rng.integers(5, 50))
        count = rng.integers(0, budget, size=rng.integers(1, 20))
        failures = [int(c) if b else None for c, b in
                    zip(count, rng.random(count.size) < rng.random())]
        measured = tune.censored_quantile(failures, budget, quantile)
        score = tune.shortfall_score(failures, budget, quantile)
        if measured < budget:           # a measured quantile is the score, unchanged
            assert score == measured
        else:                           # past the budget, lower as more seeds balance
            assert score >= budget and score == pytest.approx(
                budget * (1 + quantile - tune.share_balanced(failures)))


def test_a_study_scored_by_the_quantile_alone_is_refused(tmp_path):
    url = tune.storage_url(tmp_path)
    old = optuna.create_study(storage=url, study_name="svic-learning")
    old.set_user_attr("tuning", {k: v for k, v in tiny().fingerprint().items() if k != "score"})
    with pytest.raises(ValueError, match="searches another tuning \\(it differs in score\\)"):
        tune.open_study(tiny(), url)


def test_best_trial_breaks_ties_by_the_share_balanced():
    study = optuna.create_study()
    distribution = {"x": optuna.distributions.FloatDistribution(0, 1)}
    for value, balanced in ((3.0, 0.5), (2.0, 0.25), (2.0, 0.75), (2.0, 0.75)):
        study.add_trial(optuna.trial.create_trial(value=value, params={"x": 0.5},
                                                  distributions=distribution,
                                                  user_attrs={"balanced": balanced}))
    assert tune.best_trial(study).number == 2


@pytest.mark.parametrize("change, message", [
    ({"report_seeds": (1, 2)}, "report_seeds must not be tuning seeds; both hold \\[1\\]"),
    ({"judgement": "chapter"},
     "judgement must be one of \\['greedy', 'greedy_seconds', 'learning', 'learning_seconds'\\]"),
    ({"base": {"bogus": 1}}, "base: unknown SVICConfig fields \\['bogus'\\]"),
    ({"base": {"learning_rate": 3}}, "base: learning_rate must lie in"),
    ({"params": ()}, "at least one parameter"),
    ({"seeds": (0, 0)}, "seeds: seeds must be distinct"),
    ({"trials": 0}, "trials must be an integer >= 1"),
    ({"quantile": 1.0}, "quantile must be a number in \\(0, 1\\), got 1.0"),
    ({"quantile": "0.9"}, "quantile must be a number in \\(0, 1\\), got '0.9'"),
])
def test_a_bad_tuning_is_refused(change, message):
    with pytest.raises(ValueError, match=message):
        tiny(**change)


def test_a_tuning_from_toml_and_from_flags(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text('experiment = "svic"\nseeds = {first = 5, count = 2}\nreport_seeds = [9]\n'
                    '[base]\nmax_trials = 3\n[params]\n'
                    'learning_rate = {type = "float", low = 0.1, high = 0.9, log = true}\n'
                    'resolution = {choices = [[3, 3, 3], [4, 4, 4]]}\n')
    tuning = tune.Tuning.from_toml(path, EXPERIMENTS)
    assert tuning.seeds == (5, 6) and tuning.study == "svic-learning"
    assert tuning.params[1].choices == ((3, 3, 3), (4, 4, 4))
    assert Param.from_flag("categorical", "resolution=[3,3,3],[4,4,4]") == tuning.params[1]
    assert Param.from_flag("float", "learning_rate=0.1:0.9:log") == tuning.params[0]
    assert Param.from_flag("categorical", "offsets=uniform,asymmetric").choices == (
        "uniform", "asymmetric")
    path.write_text(path.read_text().replace("log = true", "log = true, step = 2"))
    with pytest.raises(ValueError, match="t.toml: parameter learning_rate: unknown keys"):
        tune.Tuning.from_toml(path, EXPERIMENTS)


def test_the_example_toml_is_a_valid_tuning():
    example = DOCS / "tune" / "svic-chapter-a.toml"
    tuning = tune.Tuning.from_toml(example, EXPERIMENTS)
    assert not set(tuning.seeds) & set(tuning.report_seeds)


class _InterruptingSampler(optuna.samplers.TPESampler):
    """Sends this process SIGINT as Optuna prepares its second trial: in its own
    bookkeeping, after the trial is stored as running and before the objective starts."""

    def before_trial(self, study, trial):
        super().before_trial(study, trial)
        if trial.number == 1:
            os.kill(os.getpid(), signal.SIGINT)


def test_an_interrupt_in_optunas_bookkeeping_leaves_no_trial_running(tmp_path):
    tuning = tiny(trials=3)
    url = tune.storage_url(tmp_path)
    study = tune.open_study(tuning, url)
    study.sampler = _InterruptingSampler(seed=0)
    with pytest.raises(KeyboardInterrupt):
        tune.optimize(tuning, study)
    assert states(url, "svic-learning") == ["COMPLETE", "FAIL"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert tune.optimize(tuning, tune.open_study(tuning, url)) == 2
    assert states(url, "svic-learning") == ["COMPLETE", "FAIL", "COMPLETE", "COMPLETE"]


def test_a_study_resumes_and_reports_on_the_report_seeds(tmp_path):
    out = tmp_path / "run"
    ran, results = tune.run(tiny(trials=3), out, write_report=False)
    assert ran == 3 and results is None and not (out / "best.json").exists()
    url = tune.storage_url(out)
    assert url == f"sqlite:///{out.resolve()}/study.db" and states(url, "svic-learning") == [
        "COMPLETE"] * 3
    ran, results = tune.run(tiny(trials=5), out)        # the same study: only 2 more
    assert ran == 2 and states(url, "svic-learning") == ["COMPLETE"] * 5
    assert tune.run(tiny(trials=5), out, write_report=False)[0] == 0

    best = json.loads((out / "best.json").read_text())
    study = optuna.load_study(study_name="svic-learning", storage=url)
    chosen = tune.best_trial(study)
    assert best["provenance"]["best_trial"] == chosen.number
    assert best["provenance"]["tuning_seeds"] == [0, 1] and best["provenance"]["trials"] == 5
    assert best["provenance"]["study"] == "svic-learning" and best["provenance"]["date"]
    assert best["settings"] == {**TINY, **chosen.params}
    assert set(best["searched"]) == {"learning_rate", "num_partitions"}
    assert best["report"]["seeds"] == [10, 11]
    rerun = common.run_seeds(tiny().config(best["searched"]), [10, 11])
    assert best["report"]["failures"] == [r["learning_failures_to_balance"] for r in rerun]
    failures = chosen.user_attrs["outcome"]["failures"]
    assert chosen.value == tune.shortfall_score(failures, 3)
    assert chosen.user_attrs["balanced"] == tune.share_balanced(failures)

    lines = (out / "trials.csv").read_text().splitlines()
    assert lines[0].startswith("number,state,value,balanced,learning_rate,num_partitions")
    assert len(lines) == 6
    config = json.loads((out / "config.json").read_text())
    assert config["trials"] == 5 and config["params"]["num_partitions"]["type"] == "int"
    assert (out / "study.png").read_bytes()[:4] == b"\x89PNG"
    assert "| best |" in (out / "report.md").read_text()


def test_a_study_refuses_another_search(tmp_path):
    url = tune.storage_url(tmp_path)
    tune.open_study(tiny(), url)
    tune.open_study(tiny(trials=9, seed=4, report_seeds=(20,)), url)   # the same search
    with pytest.raises(ValueError, match="searches another tuning \\(it differs in params\\)"):
        tune.open_study(tiny(params=(Param("discount", "float", 0.9, 0.99),)), url)


def test_a_study_with_a_tuple_in_its_base_reopens(tmp_path):
    url = tune.storage_url(tmp_path)
    base = {**TINY, "resolution": [3, 3, 1]}
    tune.open_study(tiny(base=base), url)
    tune.open_study(tiny(base=base), url)


def _open_together(url, barrier, results):
    barrier.wait()
    try:
        tune.open_study(tiny(), url)
        results.put("ok")
    except Exception as error:      # reported to the test
        results.put(repr(error))


def test_workers_that_start_together_on_a_new_database_all_open_it(tmp_path):
    context = multiprocessing.get_context("fork")
    for round in range(3):
        url = tune.storage_url(tmp_path / str(round))
        barrier, results = context.Barrier(4), context.Queue()
        workers = [context.Process(target=_open_together, args=(url, barrier, results))
                   for _ in range(4)]
        for worker in workers:
            worker.start()
        outcomes = [results.get(timeout=120) for _ in workers]
        for worker in workers:
            worker.join()
        assert outcomes == ["ok"] * 4


def test_a_combination_the_config_refuses_is_pruned(tmp_path):
    params = (Param("trace", "float", 0.1, 0.9), Param("return_steps", "int", 1, 3))
    tuning = tiny(params=params, trials=3)
    tune.run(tuning, tmp_path, write_report=False)
    trials = optuna.load_study(study_name=tuning.study, storage=tune.storage_url(tmp_path)).trials
    pruned = [t for t in trials if t.state.name == "PRUNED"]
    assert len(trials) == 3 and pruned
    assert all("choose one" in t.user_attrs["refused"] and t.params["return_steps"] > 1
               for t in pruned)


def test_trial_overhead_compares_one_configuration(tmp_path):
    measured = tune.trial_overhead(tiny(), rounds=1)
    assert measured["direct_s"] > 0 and measured["trial_s"] > 0
    assert measured["ratio"] == pytest.approx(measured["direct_s"] / measured["trial_s"])


def test_ase_ace_is_tuned_by_the_same_runner(tmp_path):
    experiment = EXPERIMENTS["ase_ace"]
    base = {"max_trials": 4, "balance_steps": 150}
    with pytest.raises(ValueError, match="judgement must be one of \\['chapter', 'learning'\\]"):
        tune.Tuning(experiment, [Param("discount", "float", 0.8, 0.99)], (0,), (5,), "greedy",
                    base)
    tuning = tune.Tuning(experiment, [Param("critic_learning_rate", "float", 0.1, 1.0)],
                         (0, 1), (5, 6), base=base, trials=2)
    _, results = tune.run(tuning, tmp_path)
    rows = experiment.run_seeds(tuning.config(results["searched"]), [5, 6])
    assert results["report"]["failures"] == [r["learning_failures_to_balance"] for r in rows]
    assert all(r["learning_failures_to_balance"] in (None, r["failures"]) for r in rows)
    assert json.loads((tmp_path / "best.json").read_text())["provenance"]["experiment"] == (
        "ase_ace")


def test_a_study_by_simulated_seconds_censors_at_the_whole_budget(tmp_path):
    assert SVIC.censored_at(SVIC.config_type(**TINY), "learning") == 3
    assert SVIC.censored_at(SVIC.config_type(**TINY), "learning_seconds") == pytest.approx(1.2)
    assert (SVIC.unit("learning"), SVIC.unit("greedy_seconds")) == ("trials", "s")
    seconds = tiny(judgement="learning_seconds", trials=2, study="seconds")
    ran, results = tune.run(seconds, tmp_path / "run")
    assert ran == 2 and results["report"]["budget"] == pytest.approx(1.2)
    rerun = common.run_seeds(seconds.config(results["searched"]), [10, 11])
    assert results["report"]["failures"] == [r["learning_seconds_to_balance"] for r in rerun]
    report = (tmp_path / "run" / "report.md").read_text()
    assert "simulated seconds of learning before (a)" in report and "median [s]" in report


def test_the_goal_and_continuous_studies_are_valid_tunings():
    for name in ("goal", "continuous"):
        tuning = tune.Tuning.from_toml(DOCS / "tune" / f"{name}.toml",
                                       EXPERIMENTS)
        assert not set(tuning.seeds) & set(tuning.report_seeds) and tuning.study == name
    goal = tune.Tuning.from_toml(DOCS / "tune" / "goal.toml", EXPERIMENTS)
    assert goal.experiment.name == "svic_goal" and goal.config({}).include_cart_position
