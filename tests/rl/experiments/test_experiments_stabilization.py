"""SVI's policy stabilization, one configuration on many seeds
(`rl.experiments.stabilization`): what `measure` reports and a sweep job's rows."""

import numpy as np
import pytest

from rl.experiments import stabilization, taxicab
from rl.tabular.svi import SVI, SVIConfig


def test_measure_reports_each_run_s_stable_and_final_policies():
    config = stabilization.StabilizationConfig(steps=1500, window=100)
    env, plan = taxicab.solved(config.discount)
    learner = SVI(env.transitions, env.rewards, env.available, greedy_probability=0.85,
                  seed=[0, 1], config=SVIConfig(discount=0.4, learning_rate=0.1))
    chunks = []
    out = stabilization.measure(learner, plan.policy, config.steps, config.window,
                                progress=chunks.append)
    assert sum(chunks) == 1500 and len(chunks) == 2          # CHUNK iterations at a time
    assert set(out) == {"stabilized", "time", "stable_policy", "stable_optimal",
                        "final_policy", "final_optimal"}
    np.testing.assert_array_equal(out["final_policy"], learner.policy)
    np.testing.assert_array_equal(out["final_optimal"],
                                  np.all(learner.policy == plan.policy, axis=-1))
    assert not np.any(out["stable_optimal"] & ~out["stabilized"])


def test_a_seed_s_row_does_not_depend_on_the_others_in_its_batch():
    config = stabilization.StabilizationConfig(steps=1000, window=100)
    batch = stabilization.run_seeds(config, [4, 9])
    assert [row["seed"] for row in batch] == [4, 9]
    assert stabilization.run_seeds(config, [9])[0] == batch[1]
    assert all(row["time"] is None or 0 <= row["time"] <= 1000 for row in batch)
    with pytest.raises(TypeError, match="config must be a StabilizationConfig"):
        stabilization.run_seeds({"steps": 10}, [0])
    with pytest.raises(ValueError, match="window"):
        stabilization.StabilizationConfig(window=0)
