"""Figure 1-4 over many seeds (`rl.experiments.figure_1_4`, scripts/figure_1_4.py): small
real runs, the tuned rows beside the chapter's, the learner's overrides."""

import csv
import dataclasses
import importlib
import pathlib
import sys

import pytest

from rl.experiments import common, figure_1_4, summary
from rl.svic import SVICConfig

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"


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
    rows = summary.read(out)                    # the schema, checked
    assert len(rows) == 4 and all(r["seeds"] == 3 and r["trials"] == 4 for r in rows)
    assert "unbounded, (a)" in rows[0]["claim"] and "38" in rows[0]["reference"]
    assert rows[0]["verdict"] == results["runs"][0]["stats"]["learning"]["verdict"]
    again = figure_1_4.run(dataclasses.replace(config, workers=2))    # the runs side by side
    assert [r["records"] for r in again["runs"]] == [r["records"] for r in results["runs"]]
    assert again["value"]["seed"] == results["value"]["seed"]
    assert (again["value"]["value"] == results["value"]["value"]).all()


def test_the_script_s_help_and_bad_flags(tmp_path):
    sys.path.insert(0, str(SCRIPTS))
    from script_helpers import run_main

    main = importlib.import_module("figure_1_4").main
    result = run_main(main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout
    result = run_main(main, ["--out", str(tmp_path / "x"), "--seeds", "0"])
    assert result.returncode == 2 and "seeds" in result.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()


def test_learner_overrides_are_checked():
    with pytest.raises(ValueError, match="unknown SVICConfig fields"):
        figure_1_4.Figure14Config(learner='{"nope": 1}')
    assert figure_1_4.Figure14Config(learner='{"trace": 0.8}').svic_config().trace == 0.8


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
