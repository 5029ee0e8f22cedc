"""The ASE/ACE-beside-SVIC comparison, run small, with its real learners and outputs."""

import csv
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from rl.experiments import barto
from rl.svic import SVICConfig

SCRIPTS = pathlib.Path(__file__).resolve().parents[1] / "scripts"


def test_small_run_on_both_integrations_writes_everything(tmp_path):
    config = barto.BartoConfig(seeds=2, first_seed=5, max_trials=3, integrators="rk4,euler",
                               workers=1)
    results = barto.run(config)
    assert [(r["learner"], r["integrator"]) for r in results["runs"]] == [
        (learner, integrator) for integrator in ("rk4", "euler") for learner in barto.LEARNERS]
    for entry in results["runs"]:
        assert sorted({t[0] for t in entry["trials"]}) == [5, 6]
        assert len(entry["trials"]) == 6 and all(t[3] for t in entry["trials"])  # 3 failures
        assert list(entry["balance"]["failures"]) == [3, 3]
        assert entry["balance"]["median"] == np.inf and entry["balance"]["share"] == 0
        assert entry["steps"] == sum(t[2] for t in entry["trials"])
    rk4, euler = results["runs"][0], results["runs"][3]
    assert rk4["trials"] != euler["trials"]
    out = barto.write(results, tmp_path)
    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 36 and {row["integrator"] for row in rows} == {"rk4", "euler"}
    for name in ("ecdf.png", "curve.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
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
    for learner in barto.LEARNERS[1:]:
        svic = config.learner_config(learner, "euler")
        assert isinstance(svic, SVICConfig) and svic.integrator == "euler"
        assert (svic.track_limit, svic.force, svic.num_actions, svic.time_limit) == (
            2.4, 10.0, 2, 2000.0)
        assert svic.max_trials == 100 and not svic.greedy_trials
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
    script = str(SCRIPTS / "barto.py")
    result = subprocess.run([sys.executable, script, "--help"], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0 and "usage" in result.stdout
    result = subprocess.run([sys.executable, script, "--out", str(tmp_path / "x"),
                             "--integrators", "rk45"], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 2 and "integrators" in result.stderr.strip().splitlines()[-1]
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_reproduce_runs_the_comparison_on_report_seeds():
    sys.path.insert(0, str(SCRIPTS))
    import reproduce

    config = reproduce.SVIC_SIZES[barto]
    assert config.seeds >= 64 and config.integrator_list == ["rk4"]
    assert not set(config.seed_list) & set(range(2000, 2064))    # the tuning seeds
    assert "barto" in reproduce.EXPERIMENTS
