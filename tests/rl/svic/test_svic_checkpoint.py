"""SVIC's checkpoints (`rl.svic.checkpoint`): exact resumes, within a judgement too, of
every option and target, refusals of what does not fit, and a killed run."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from rl.common.io import save_bundle
from rl.svic import SVIC, SVICConfig


# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


@pytest.mark.parametrize("change", [
    {"trace": 0.5}, {"return_steps": 4}, {"greedy_starts": 3}, {"mirror": True},
    {"replay_size": 30, "replay_updates": 2}, {"replay_size": 30, "planning_updates": 1},
    {"target": "sarsa"}, {"target": "sarsa", "trace": 0.5},
    {"target": "sarsa", "trace": 0.5, "replacing_traces": True},
    {"target": "sarsa", "return_steps": 4},
    {"target": "expected_sarsa", "replay_size": 30, "replay_updates": 2},
    {"target": "expected_sarsa", "replay_size": 30, "planning_updates": 1},
    {"target": "sarsa", "multiresolution": "staged", "num_levels": 2, "level_steps": 100},
])
def test_checkpoint_resumes_exactly(tmp_path, change):
    config = SVICConfig(time_limit=2.0, max_trials=6, **change)
    whole = SVIC(config, [1, 2])
    whole.run()
    part = SVIC(config, [1, 2])
    for _ in range(150):
        part.step()
    path = part.save(tmp_path / "ckpt")
    resumed = SVIC.load(path, config=config, seeds=[1, 2], nthread=1)
    assert resumed.records == part.records and resumed.ticks == 150
    resumed.run()
    assert resumed.records == whole.records
    if config.multiresolution is None:
        np.testing.assert_array_equal(resumed.cmac.weights, whole.cmac.weights)
    else:
        np.testing.assert_array_equal(resumed.cmac.levels[1].weights, whole.cmac.levels[1].weights)


def test_a_checkpoint_within_a_judgement_resumes_exactly(tmp_path):
    # seed 0 is 115 ticks in with one of its 3 greedy trials over, the others going
    config = SVICConfig(time_limit=2.0, max_trials=6, greedy_starts=3, mirror=True)
    whole = SVIC(config, [0, 7])
    whole.run()
    part = SVIC(config, [0, 7])
    for _ in range(115):
        part.step()
    ended = part.judgement.ended.reshape(2, 3)[0]
    assert part.live_state(0).greedy and ended.any() and not ended.all()
    resumed = SVIC.load(part.save(tmp_path / "ckpt"), config=config, seeds=[0, 7])
    for got, expected in zip(resumed.live_state(0), part.live_state(0)):
        np.testing.assert_array_equal(got, expected)
    resumed.run()
    assert resumed.records == whole.records
    np.testing.assert_array_equal(resumed.cmac.weights, whole.cmac.weights)


def test_mismatched_or_corrupted_checkpoints_are_refused(tmp_path):
    learner = SVIC(SMALL, [1, 2])
    for _ in range(20):
        learner.step()
    path = learner.save(tmp_path / "ckpt")
    with pytest.raises(ValueError, match="'config'.*learning_rate"):
        SVIC.load(path, config=SVICConfig(**{**SMALL.to_dict(), "learning_rate": 0.2}))
    with pytest.raises(ValueError, match="'seeds'"):
        SVIC.load(path, seeds=[1, 3])
    metadata = json.loads(path.read_text())
    for field, value in (("generators", metadata["generators"][:1]), ("ticks", -1),
                         ("records", [{"seed": 1}]), ("kind", "CMAC")):
        bad = tmp_path / f"bad_{field}.json"
        bad.write_text(json.dumps({**metadata, field: value}))
        with pytest.raises(ValueError, match=f"'{field}'"):
            SVIC.load(bad)
    arrays = dict(np.load(path.with_name(metadata["arrays"]["file"])))
    for field, value in (("hashes", arrays["hashes"] + np.uint64(1)),
                         ("weights", arrays["weights"][:1]),
                         ("phase", np.full_like(arrays["phase"], 7))):
        bad, _ = save_bundle(tmp_path / f"bad_{field}", {k: v for k, v in metadata.items()
                                                      if k != "arrays"},
                          {**arrays, field: value})
        with pytest.raises(ValueError, match=f"'{field}'"):
            SVIC.load(bad)
    npz = path.with_name(metadata["arrays"]["file"])
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(ValueError, match="ckpt"):
        SVIC.load(path)


def test_a_killed_run_resumes_to_the_same_results(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(_KILLED_RUN)
    env = {**os.environ, "PYTHONHASHSEED": "0"}

    def run(directory, kill_at=None):
        """The script to its end, or SIGKILLed once it has emitted `kill_at` records
        (it waits there, so the kill lands before its end on any machine)."""
        command = [sys.executable, str(script), str(directory)]
        if kill_at is None:
            assert subprocess.run(command, env=env, timeout=300).returncode == 0
            return
        with subprocess.Popen(command + [str(kill_at)], env=env, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) as process:
            assert process.stdout.readline() == "waiting\n"
            os.kill(process.pid, signal.SIGKILL)
            assert process.wait(timeout=60) == -signal.SIGKILL

    whole, killed = tmp_path / "whole", tmp_path / "killed"
    run(whole)
    run(killed, kill_at=37)     # of 60 records, past a few checkpoints
    assert not (killed / "results.json").exists()
    completed = json.loads((killed / "ckpt.json").read_text())["records"]
    assert 0 < len(completed) < 37
    run(killed)
    results = json.loads((killed / "results.json").read_text())
    assert results == json.loads((whole / "results.json").read_text())
    assert completed == results["records"][:len(completed)]


_KILLED_RUN = '''
import json, pathlib, sys
from rl.common.io import write_json_atomic
from rl.svic import SVIC, SVICConfig

directory = pathlib.Path(sys.argv[1])
kill_at = int(sys.argv[2]) if len(sys.argv) > 2 else None
config = SVICConfig(time_limit=3.0, max_trials=15, stop_when_balanced=False)
checkpoint = directory / "ckpt"
if (directory / "ckpt.json").exists():
    learner = SVIC.load(checkpoint, config=config, seeds=range(4))
else:
    learner = SVIC(config, range(4))
for count, record in enumerate(learner.train(checkpoint=checkpoint, checkpoint_every=100), 1):
    if count == kill_at:
        print("waiting", flush=True)
        sys.stdin.read()        # until the test kills this process
write_json_atomic(directory / "results.json",
                  {"records": [r.as_dict() for r in learner.records],
                   "weights": learner.cmac.weights.tolist()})
'''


def test_a_sarsa_checkpoint_keeps_the_next_action_and_checks_it(tmp_path):
    learner = SVIC(SVICConfig(time_limit=2.0, target="sarsa"), [1, 2])
    for _ in range(20):
        learner.step()
    path = learner.save(tmp_path / "ckpt")
    metadata = json.loads(path.read_text())
    arrays = dict(np.load(path.with_name(metadata["arrays"]["file"])))
    assert {"next_action", "next_greedy"} <= set(arrays)
    bad, _ = save_bundle(tmp_path / "bad", {k: v for k, v in metadata.items() if k != "arrays"},
                         {**arrays, "next_action": np.full_like(arrays["next_action"], 3)})
    with pytest.raises(ValueError, match="'next_action'"):
        SVIC.load(bad)
    figure_1_3 = SVIC(SVICConfig(time_limit=2.0), [1])
    figure_1_3.step()
    path = figure_1_3.save(tmp_path / "max")
    metadata = json.loads(path.read_text())
    assert "next_action" not in np.load(path.with_name(metadata["arrays"]["file"]))
