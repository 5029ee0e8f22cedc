"""A `ModelControl` run saved and resumed (`rl.model_control.checkpoint`): bit-identical
continuation, and a checkpoint of another run refused."""

import numpy as np
import pytest

from model_control_settings import SHORT
from rl.model_control import ModelControl, ModelControlConfig


def test_a_resumed_run_continues_bit_identically(tmp_path):
    config = ModelControlConfig(**{**SHORT.to_dict(), "max_trials": 3})
    whole = ModelControl(config, [8, 4])
    whole.run()
    part = ModelControl(config, [8, 4])
    while part.ticks < 150:
        part.step()
    assert 0 < part.fits.sum() and not part.done
    path = part.save(tmp_path / "checkpoint")
    resumed = ModelControl.load(path, config=config, seeds=[8, 4])
    assert resumed.ticks == 150 and resumed.records == part.records
    resumed.run()
    assert resumed.records == whole.records
    for name in ModelControl.STATE:
        assert np.array_equal(getattr(resumed, name), getattr(whole, name)), name


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    learner = ModelControl(SHORT, [1])
    path = learner.save(tmp_path / "checkpoint")
    with pytest.raises(ValueError, match="config"):
        ModelControl.load(path, config=ModelControlConfig())
    with pytest.raises(ValueError, match="seeds"):
        ModelControl.load(path, seeds=[2])
