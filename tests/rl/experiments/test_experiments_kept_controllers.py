"""The kept controllers as learning goes on (`rl.experiments.kept_controllers`), at a tiny
size: its report and figure, and the tuned presets' snapshots against what a training run
keeps."""

import csv
import json

import pytest

from rl.experiments import kept_controllers, summary, training
from rl.svic import evaluation
from rl.svic.policy_files import KeptPolicies


def test_the_experiment_at_a_tiny_size_writes_its_report_and_figure(tmp_path):
    config = kept_controllers.KeptControllersConfig(
        seeds=3, max_trials=10, every=2, starts=4, eval_time_limit=2.0, time_limit=2.0)
    results = kept_controllers.run(config)
    out = kept_controllers.write(results, tmp_path)
    with open(out / "snapshots.csv") as f:
        snapshots = list(csv.DictReader(f))
    (entry,) = results["runs"]
    assert entry["name"] == kept_controllers.CHAPTER and entry["svic"].time_limit == 2.0
    balanced = [s for s, t in entry["first_balanced"].items() if t is not None]
    assert balanced and {int(s["seed"]) for s in snapshots} == set(balanced)
    assert {s["settings"] for s in snapshots} == {kept_controllers.CHAPTER}
    for seed in balanced:
        own = [s for s in snapshots if int(s["seed"]) == seed]
        offsets = [int(s["trials_after_balance"]) for s in own]
        assert offsets[0] == 0 and int(own[-1]["trial"]) == 10 and own[-1]["final"] == "1"
        assert all(o % 2 == 0 for o in offsets[:-1])
        assert all(0 <= float(s["share"]) <= 1 for s in own)
    report = (out / "report.md").read_text()
    assert "kept.png" in report and "Target" in report and "CPU time" in report
    assert (out / "kept.png").read_bytes()[:4] == b"\x89PNG"
    rows = summary.read(out)
    assert len(rows) == 2 and all(r["seeds"] == 3 and r["trials"] == 10 for r in rows)
    assert "kept (b" in rows[0]["claim"] and "final (after trial 10)" in rows[1]["claim"]
    assert "95%" in rows[0]["reference"] and rows[0]["verdict"] in ("met", "not met")
    assert entry["curve"][0]["trials_after_balance"] == 0
    assert entry["curve"][0]["seeds"] == len(balanced)
    for bad, field in (({"every": 0}, "every"), ({"starts": 0}, "starts"),
                       ({"eval_time_limit": float("inf")}, "eval_time_limit"),
                       ({"time_limit": 0.0}, "time_limit"),
                       ({"learner": '{"max_trials": 5}'}, "max_trials"),
                       ({"learner": '{"stop_when_balanced": true}'}, "stop_when_balanced"),
                       ({"tuned": "nope"}, "unknown SVIC preset 'nope'"),
                       ({"tuned": "barto"}, "not of the chapter's task"),
                       ({"tuned": "goal"}, "judged by 'learned'")):
        with pytest.raises(ValueError, match=field):
            kept_controllers.KeptControllersConfig(**bad)
    with pytest.raises(TypeError, match="tuned"):
        kept_controllers.KeptControllersConfig(tuned=3)


def test_tuned_presets_keep_what_a_training_run_keeps_under_their_own_judgement(tmp_path):
    """The track preset is snapshot at its first balanced judgement (b) of 40 greedy trials,
    chapter-a at its first learning trial that lasts (a): the policies `train_svic.py`'s run
    keeps in kept.json, run from the same unseen starts."""
    config = kept_controllers.KeptControllersConfig(
        seeds=3, max_trials=12, every=3, starts=6, eval_time_limit=2.0, time_limit=2.0,
        tuned="track,chapter-a")
    results = kept_controllers.run(config)
    runs = {entry["name"]: entry for entry in results["runs"]}
    assert list(runs) == [kept_controllers.CHAPTER, "tuned track", "tuned chapter-a"]
    assert [e["judgement"] for e in runs.values()] == ["greedy", "greedy", "learning"]
    assert runs["tuned track"]["svic"].greedy_starts == 40
    assert not runs["tuned chapter-a"]["svic"].greedy_trials
    for name in ("tuned track", "tuned chapter-a"):
        entry = runs[name]
        run_dir = tmp_path / entry["preset"]
        learner, log = training.start(run_dir, entry["svic"], results["seeds"])
        training.train(run_dir, learner, log)
        policies = KeptPolicies.load(run_dir / "kept").policy_set(entry["judgement"])
        assert policies.seeds, name
        kept = {s["seed"]: s for s in entry["snapshots"] if s["trials_after_balance"] == 0}
        assert sorted(kept) == sorted(policies.seeds)
        assert {s: t for s, t in entry["first_balanced"].items() if t is not None} == {
            s: KeptPolicies.load(run_dir / "kept").trial(entry["judgement"], s)
            for s in policies.seeds}
        shares = evaluation.evaluate(*policies, starts=config.starts,
                                     time_limit=config.eval_time_limit).share
        assert [kept[s]["share"] for s in policies.seeds] == shares.tolist(), name
    out = kept_controllers.write(results, tmp_path / "out")
    with open(out / "seeds.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["settings"] for r in rows] == [n for n in runs for _ in results["seeds"]]
    report = (out / "report.md").read_text()
    assert "### tuned chapter-a" in report and "Judged by (a)" in report
    assert "40 greedy trials in a row" in report
    assert set(json.loads((out / "learner.json").read_text())) == set(runs)
