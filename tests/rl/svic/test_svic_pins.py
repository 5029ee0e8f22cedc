"""SVIC's trials pinned bit for bit: every record and the final CMAC weights of small runs
(one per option), and checkpoints on disk that keep loading and resuming to the same trials.

The pins in data/svic_pins.json and the checkpoints beside them were written by the learner
as it stood when they were added; a change to them is a change of SVIC's behaviour or of its
checkpoint format, never a side effect.
"""

import hashlib
import json
import pathlib
import shutil

import numpy as np
import pytest

from rl.common.io import load_bundle
from rl.svic import SVIC, SVICConfig, cmac_weights

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"
SHORT = dict(max_trials=8, time_limit=5.0)
# name: (SVICConfig fields, seeds, backend)
CASES = {
    "chapter": (SHORT, (0, 1, 2), "batch"),
    "trace_decay": ({**SHORT, "trace": 0.8, "exploration_decay": 100.0}, (0,), "batch"),
    "return_steps": ({**SHORT, "return_steps": 4}, (0,), "batch"),
    "dyna": ({**SHORT, "replay_size": 200, "planning_updates": 2}, (0,), "batch"),
    "staged": ({**SHORT, "multiresolution": "staged", "level_steps": 300}, (0,), "batch"),
    "cart_position": ({**SHORT, "include_cart_position": True, "track_limit": 2.4,
                       "resolution": (3, 3, 3, 3)}, (0,), "batch"),
    "environments": (SHORT, (1,), "environments"),
    "euler": ({**SHORT, "integrator": "euler"}, (0,), "batch"),
}
# checkpoints saved after CHECKPOINT_TICKS ticks of these cases
CHECKPOINTS = ("trace_decay", "dyna")
CHECKPOINT_TICKS = 300


def learner(name):
    fields, seeds, backend = CASES[name]
    return SVIC(SVICConfig(**fields), seeds, backend=backend)


def outcome(run):
    """What a finished run pins: its records, ticks and the sha256 of its weights."""
    weights = np.ascontiguousarray(cmac_weights(run.cmac), dtype=np.float64)
    return {"records": [r.as_dict() for r in run.records], "ticks": run.ticks,
            "weights_sha256": hashlib.sha256(weights.tobytes()).hexdigest()}


def pins():
    return json.loads((DATA / "svic_pins.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", sorted(CASES))
def test_trials_and_weights_match_the_pins(name):
    run = learner(name)
    run.run()
    assert outcome(run) == pins()[name]


@pytest.mark.parametrize("name", CHECKPOINTS)
def test_a_stored_checkpoint_loads_and_resumes_to_the_pins(tmp_path, name):
    for path in DATA.glob(f"svic_checkpoint_{name}.*"):
        shutil.copy(path, tmp_path / path.name)
    fields, seeds, _ = CASES[name]
    run = SVIC.load(tmp_path / f"svic_checkpoint_{name}", config=SVICConfig(**fields),
                    seeds=seeds)
    assert run.ticks == CHECKPOINT_TICKS
    run.run()
    assert outcome(run) == pins()[name]


@pytest.mark.parametrize("name", CHECKPOINTS)
def test_a_checkpoint_saved_now_holds_what_the_stored_one_does(tmp_path, name):
    run = learner(name)
    while run.ticks < CHECKPOINT_TICKS:
        run.step()
    metadata, arrays = load_bundle(run.save(tmp_path / "now"))
    stored_metadata, stored = load_bundle(DATA / f"svic_checkpoint_{name}")
    assert metadata == stored_metadata
    assert sorted(arrays) == sorted(stored)
    for key, value in stored.items():
        assert arrays[key].dtype == value.dtype and arrays[key].shape == value.shape, key
        np.testing.assert_array_equal(arrays[key], value, err_msg=key)

