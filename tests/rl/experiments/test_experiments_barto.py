"""The ASE/ACE-beside-SVIC comparison, run small, with its real learners and outputs."""

import csv
import json
import pathlib
import sys

import numpy as np
import pytest

from rl.experiments import barto, model_control, summary
from rl.model_control import ModelControlConfig
from rl.svic import SVICConfig, presets

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"


def test_small_run_on_both_integrations_writes_everything(tmp_path):
    config = barto.BartoConfig(seeds=2, first_seed=5, max_trials=3, integrators="rk4,euler",
                               learners="ase_ace,svic,svic_x", workers=1)
    results = barto.run(config)
    learners = barto.LEARNERS[:3]
    assert [(r["learner"], r["integrator"]) for r in results["runs"]] == [
        (learner, integrator) for integrator in ("rk4", "euler") for learner in learners]
    for entry in results["runs"]:
        assert sorted({t[0] for t in entry["trials"]}) == [5, 6]
        assert len(entry["trials"]) == 6 and all(t[3] for t in entry["trials"])  # 3 failures
        assert list(entry["balance"]["failures"]) == [3, 3]
        assert entry["balance"]["median"] == np.inf and entry["balance"]["share"] == 0
        assert entry["steps"] == sum(t[2] for t in entry["trials"])
        assert entry["cpu_s"] > 0 and entry["balance"]["max"] == np.inf
    rk4, euler = results["runs"][0], results["runs"][3]
    assert rk4["trials"] != euler["trials"]
    out = barto.write(results, tmp_path)
    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 36 and {row["integrator"] for row in rows} == {"rk4", "euler"}
    for name in ("ecdf.png", "curve.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    rows = summary.read(out)
    assert len(rows) == 6 and all(r["seeds"] == 2 and r["trials"] == 3 for r in rows)
    assert "ASE/ACE" in rows[0]["claim"] and "79" in rows[0]["reference"]
    assert rows[0]["verdict"] == "does not hold" and "ASE/ACE on the same seeds" in rows[1]["reference"]
    assert rows[1]["verdict"] == "as ASE/ACE"   # neither balanced a seed
    report = (out / "report.md").read_text()
    assert "How much the integration matters" in report and "no learner balances" in report
    assert barto.run(config)["runs"][0]["trials"] == rk4["trials"]


def test_failures_and_curves_by_hand():
    trials = [barto.Trial(*t) for t in [(0, 1, 10, True), (0, 2, 100_000, False),
                                        (1, 1, 30, True), (1, 2, 40_000, True),
                                        (1, 3, 20, True)]]
    balance = barto.stats(trials, [0, 1], 100_000)
    assert list(balance["failures"]) == [1, 3] and list(balance["balanced"]) == [True, False]
    chapter = barto.stats(trials, [0, 1], 30_000)
    assert list(chapter["failures"]) == [1, 1] and chapter["share"] == 1.0
    curve = barto.steps_until_failure(trials, [0, 1], 4, 100_000)
    np.testing.assert_array_equal(curve[0], [10, 100_000, 100_000, 100_000])
    np.testing.assert_array_equal(curve[1][:3], [30, 40_000, 20])
    assert np.isnan(curve[1][3])


def test_learners_run_barto_task():
    assert barto.BartoConfig(learners="svic_x, ase_ace").learner_list == [
        "ASE/ACE", "SVIC (θ, θ̇, ẋ, x)"]
    config = barto.BartoConfig()
    assert config.learner_list == list(barto.LEARNERS)
    for learner in barto.LEARNERS[1:3]:
        svic = config.learner_config(learner, "euler")
        assert isinstance(svic, SVICConfig) and svic.integrator == "euler"
        assert (svic.track_limit, svic.force, svic.num_actions, svic.time_limit) == (
            2.4, 10.0, 2, 2000.0)
        assert svic.max_trials == 100 and not svic.greedy_trials
    lqr = config.learner_config(barto.MODEL_LQR, "euler")
    assert isinstance(lqr, ModelControlConfig) and lqr.controller == "lqr"
    assert (lqr.track_limit, lqr.force, lqr.num_actions, lqr.time_limit, lqr.integrator) == (
        2.4, 10.0, 2, 2000.0, "euler")
    ase = config.learner_config("ASE/ACE", "rk4")
    assert ase.task_kwargs()["track_limit"] == 2.4 and ase.balance_steps == 100_000


@pytest.mark.parametrize("kwargs, match", [({"integrators": "rk4,rk45"}, "integrators"),
                                           ({"integrators": ""}, "integrators"),
                                           ({"seeds": 0}, "seeds"),
                                           ({"learners": "svic,sarsa"}, "learners"),
                                           ({"workers": 0}, "workers")])
def test_config_validates(kwargs, match):
    with pytest.raises(ValueError, match=match):
        barto.BartoConfig(**kwargs)


def test_script_help_and_bad_flags(tmp_path):
    sys.path.insert(0, str(SCRIPTS))
    import barto as script
    from script_helpers import run_main

    result = run_main(script.main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout
    result = run_main(script.main, ["--out", str(tmp_path / "x"), "--integrators", "rk45"])
    assert result.returncode == 2 and "integrators" in result.stderr.strip().splitlines()[-1]
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_reproduce_runs_the_comparison_on_report_seeds():
    sys.path.insert(0, str(SCRIPTS))
    import reproduce

    config = reproduce.SVIC_SIZES[barto]
    assert config.seeds >= 8 and config.integrator_list == ["rk4"]
    assert not set(config.seed_list) & set(range(2000, 2064))    # the tuning seeds
    assert "barto" in reproduce.EXPERIMENTS


def _preset_folder(monkeypatch, tmp_path, settings):
    """`rl.svic.presets` reading a folder holding only a "barto" preset of `settings`."""
    (tmp_path / "barto.json").write_text(json.dumps({
        "description": "Barto's task, learning trial", "settings": settings,
        "provenance": {"study": "barto", "judgement": "learning", "tuning_seeds": [3300, 3301],
                       "trials": 2, "date": "2026-01-01T00:00:00+00:00"},
        "report": {"seeds": [0, 1]}}))
    monkeypatch.setattr(presets, "FOLDER", tmp_path)
    presets.presets.cache_clear()
    monkeypatch.setattr(presets, "presets", presets.presets)


def test_svic_with_x_runs_the_barto_preset_where_it_exists(monkeypatch, tmp_path):
    without = barto.BartoConfig(learners="svic_x")
    if not barto.tuned_svic():
        assert without.learner_config(barto.LEARNERS[2], "rk4") == SVICConfig(
            **barto.SVIC_SETTINGS[barto.LEARNERS[2]], max_trials=100)
        assert "no tuned preset `barto`" in barto.learner_notes(without)
    _preset_folder(monkeypatch, tmp_path, {"learning_rate": 0.03, "include_cart_position": True,
                                           "resolution": [3, 3, 1, 3], "greedy_trials": True,
                                           "max_trials": 60})
    try:
        assert barto.tuned_svic()
        svic = barto.BartoConfig(max_trials=40).learner_config(barto.LEARNERS[2], "euler")
        assert (svic.learning_rate, svic.resolution, svic.max_trials) == (0.03, (3, 3, 1, 3), 40)
        assert (svic.track_limit, svic.num_actions, svic.integrator) == (2.4, 2, "euler")
        assert not svic.greedy_trials           # judged by its learning trial, as ASE/ACE
        assert "tuned preset `barto`" in barto.learner_notes(without)
    finally:
        presets.presets.cache_clear()


def test_the_model_lqr_runs_beside_the_others(monkeypatch, tmp_path):
    # trials of 1 s, so that a balancing seed ends soon
    monkeypatch.setitem(model_control.TASKS, "barto", {**model_control.TASKS["barto"],
                                                       "time_limit": 1.0})
    config = barto.BartoConfig(seeds=2, max_trials=2, learners="lqr,ase_ace", workers=1)
    results = barto.run(config)
    assert [r["learner"] for r in results["runs"]] == ["ASE/ACE", barto.MODEL_LQR]
    lqr = results["runs"][1]
    assert sorted({t.seed for t in lqr["trials"]}) == [0, 1] and lqr["cpu_s"] > 0
    report = (barto.write(results, tmp_path) / "report.md").read_text()
    assert "model + LQR" in report and "| most |" in report
