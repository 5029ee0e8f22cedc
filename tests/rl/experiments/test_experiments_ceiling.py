"""The ceiling for judgement (a) (`rl.experiments.ceiling`, scripts/ceiling.py): the
exploration rule, the intervals, and the experiment and its script at a tiny size."""

import csv
import json
import math
import pathlib
import sys

import numpy as np
import pytest

from rl.experiments import ceiling, summary


def test_exploration_replaces_actions_at_the_stated_rate_from_a_seeded_stream():
    chosen = np.arange(60_000) % 3

    def taken(seed, xi=0.85):
        draws = np.random.default_rng(seed).random((chosen.size, 2))
        return ceiling.explored_actions(chosen, xi, draws, 3), draws

    actions, draws = taken(7)
    assert np.array_equal(actions, taken(7)[0])
    replaced = draws[:, 0] > 0.85
    assert replaced.mean() == pytest.approx(0.15, abs=0.005)
    assert np.array_equal(actions[~replaced], chosen[~replaced])
    assert np.array_equal(actions[replaced], np.floor(draws[replaced, 1] * 3).astype(int))
    assert (actions != chosen).mean() == pytest.approx(0.10, abs=0.005)
    assert np.array_equal(taken(7, xi=1.0)[0], chosen)


def test_wilson_interval():
    low, high = ceiling.wilson_interval(0, 64)
    assert low == 0 and high == pytest.approx(1.96**2 / (64 + 1.96**2), rel=1e-3)
    low, high = ceiling.wilson_interval(32, 64)
    assert low + high == pytest.approx(1.0) and low == pytest.approx(0.381, abs=1e-3)


@pytest.mark.parametrize("count", [0, 1, 3, 10, 57])
def test_poisson_interval_is_garwoods_chi_square_interval(count):
    import scipy.stats
    low = 0.0 if count == 0 else scipy.stats.chi2.ppf(0.025, 2 * count) / 2
    high = scipy.stats.chi2.ppf(0.975, 2 * count + 2) / 2
    assert ceiling.poisson_interval(count, 4.0) == pytest.approx((low / 4, high / 4),
                                                                 rel=1e-12)


def test_run_and_write_at_a_tiny_size(tmp_path):
    config = ceiling.CeilingConfig(seeds=2, time_limit=0.39, expectimax_depth=2,
                                   survival_depth=1, table_angle_points=31,
                                   table_rate_points=61, table_steps=20)
    calls = []
    results = ceiling.run(config, progress=calls.append)
    assert len(calls) == 20 + 4 * 2 * 20
    assert results["best"] in ceiling.CONTROLLERS
    ceiling.write(results, tmp_path)
    with open(tmp_path / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 4 * 2 and {r["steps"] for r in rows} == {"20"}
    text = (tmp_path / "report.md").read_text()
    assert "## A ceiling for judgement (a)" in text
    rows = summary.read(tmp_path)
    assert len(rows) == 1 + 4 and rows[0]["seeds"] == 0 and rows[0]["trials"] is None
    assert all(r["seeds"] == 2 and r["trials"] == 1 for r in rows[1:])
    assert "the ceiling" in rows[1]["reference"]
    assert "| lqr | ξ = 0.85 | 2/2 | **100%** |" in text
    assert f"**{results['table']['ceiling']:.1%}**" in text
    assert (tmp_path / "survival.png").stat().st_size > 0
    with open(tmp_path / "ceiling.csv") as f:
        curve = list(csv.DictReader(f))
    assert curve[0] == {"seconds": "0.0", "survival": "1.0"} and len(curve) == 1


@pytest.mark.parametrize("field, value", [
    ("seeds", 0), ("greedy_probability", 1.5), ("time_limit", 0.0), ("force", -20.0),
    ("num_actions", 4), ("track_limit", 0.0), ("controllers", "lqr,oracle"),
    ("controllers", ""), ("lqr_deadband", -1.0), ("expectimax_depth", 9),
    ("expectimax_failure_cost", math.inf), ("survival_depth", 0),
    ("table_angle_points", 60), ("table_steps", 0), ("exploration_off", "yes")])
def test_bad_config_fields_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ceiling.CeilingConfig(**{field: value})


def test_the_script_writes_a_run_directory_and_names_a_bad_flag(tmp_path):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "scripts"))
    import ceiling as script
    from script_helpers import run_main

    tiny = ["--seeds", "2", "--time-limit", "0.2", "--controllers", "lqr",
            "--table-angle-points", "31", "--table-rate-points", "61", "--table-steps", "5"]
    done = run_main(script.main, ["--out", str(tmp_path / "run"), *tiny])
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "run" / "config.json").read_text())["controllers"] == "lqr"
    assert "## A ceiling for judgement (a)" in (tmp_path / "run" / "report.md").read_text()
    bad = run_main(script.main, ["--out", str(tmp_path / "bad"), "--greedy-probability", "2"])
    assert bad.returncode == 2 and "--greedy-probability" in bad.stderr
    assert not (tmp_path / "bad").exists()
