"""The explicit-model learner (`rl.model_control.learner.ModelControl`): a seed's trials alone
and in a batch, its arguments, and Barto's task."""

import numpy as np
import pytest

from model_control_settings import BARTO, SHORT
from rl.model_control import ModelControl, ModelControlConfig
from tasks import cartpole_logic as logic


@pytest.mark.parametrize("config", [
    SHORT, ModelControlConfig(controller="lookahead", horizon=3, time_limit=6.0, max_trials=3,
                              refit_interval=7)], ids=["lqr-barto", "lookahead-chapter"])
def test_a_seeds_trials_are_the_same_alone_and_in_a_batch(config):
    batch = ModelControl(config, [5, 8, 2000])
    batch.run()
    alone = ModelControl(config, [8])           # seed 8 fails during its warm-up
    alone.run()
    assert [r for r in batch.records if r.seed == 8] == alone.records
    assert np.array_equal(batch.models[1], alone.models[0])
    assert np.array_equal(batch.value[1], alone.value[0])
    assert len(alone.records) >= 2


def test_bad_learner_arguments_are_refused():
    with pytest.raises(TypeError, match="config"):
        ModelControl({"ridge": 1.0})
    with pytest.raises(ValueError, match="seeds"):
        ModelControl(SHORT, [1, 1])


def test_barto_task_balances_within_a_few_trials():
    config = ModelControlConfig(**BARTO, time_limit=5000 * logic.CONTROL_TIMESTEP,
                                max_trials=10, warmup_transitions=5, refit_interval=50)
    learner = ModelControl(config, [0, 1, 2])
    rows = learner.run()
    assert all(row["balanced_trial"] is not None and row["failures"] <= 3 for row in rows)
    assert (learner.unsolved == 0).all()
