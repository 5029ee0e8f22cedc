"""The SVIC learner end to end (`rl.svic.learner.SVIC`): a seed's trials alone, in any batch
and on dm_control, balance and time limits, the options and the tasks."""

import dataclasses
import json

import numpy as np
import pytest

import tasks
from svic_configs import POLE_C_BOXES
from rl.svic import SVIC, SVICConfig


# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def _own(records, seed):
    return [r for r in records if r.seed == seed]


def test_n_step_seeds_are_the_same_alone_in_a_batch_and_on_dm_control():
    config = dataclasses.replace(SMALL, return_steps=4)
    alone = SVIC(config, [7])
    alone.run()
    for learner in (SVIC(config, [3, 7]), SVIC(config, [7], backend="environments")):
        learner.run()
        assert _own(learner.records, 7) == alone.records
        np.testing.assert_array_equal(learner.cmac.weights[learner.seeds.index(7)],
                                      alone.cmac.weights[0])
    one_step = SVIC(SMALL, [7])
    one_step.run()
    assert alone.records != one_step.records and any(r.failed for r in alone.records)


def test_a_seed_gives_the_same_trials_alone_in_any_batch_and_on_dm_control():
    alone = SVIC(SMALL, [7])
    alone.run()
    batch = SVIC(SMALL, [3, 7, 11], nthread=2)
    batch.run()
    other = SVIC(SMALL, [7, 5], nthread=1)
    other.run()
    single_env = SVIC(SMALL, [7], backend="environments")
    single_env.run()
    several_envs = SVIC(SMALL, [7, 5], backend="environments")
    several_envs.run()
    assert several_envs.records == other.records
    reference = _own(alone.records, 7)
    assert len(reference) == SMALL.max_trials or reference[-1].balanced
    assert any(r.failed for r in reference) and all(r.greedy_steps > 0 for r in reference)
    for learner in (batch, other, single_env):
        assert _own(learner.records, 7) == reference
    row = batch.seeds.index(7)
    np.testing.assert_array_equal(batch.cmac.weights[row], alone.cmac.weights[0])
    np.testing.assert_array_equal(single_env.cmac.weights[0], alone.cmac.weights[0])
    assert batch.clipped[row] == alone.clipped[0]
    # and the records are complete and consistent
    for record in reference:
        assert record.failed != record.balanced
        assert record.balanced == (record.steps == 100)
        assert record.peak_speed >= 0 and record.final_position >= 0
    assert json.loads(json.dumps([r.as_dict() for r in reference]))


def test_a_time_limit_is_not_a_failure_and_balancing_stops_a_seed():
    config = SVICConfig(time_limit=0.2, max_trials=20)
    learner = SVIC(config, [0, 1])
    records = list(learner.train())
    assert records == learner.records
    for seed, summary in zip(learner.seeds, learner.summary()):
        own = _own(records, seed)
        # 0.2 s = 10 steps: the first trial already lasts the time limit
        assert own[0].balanced and not own[0].failed and own[0].steps == 10
        assert summary["failures"] == 0 and summary["balanced_trial"] == 1
        assert len(own) == (summary["greedy_balanced_trial"] or config.max_trials)


def test_options_run_and_differ_from_the_chapters_rule():
    base = SVIC(SMALL, [2])
    base.run()
    for change in ({"trace": 0.8}, {"exploration_decay": 100.0},
                   {"exploration_decay": 3.0, "decay_unit": "trials"},
                   {"include_cart_position": True, "resolution": (4, 4, 4, 2)},
                   {"collision_free": True, "num_partitions": 1},
                   {"replay_size": 50, "replay_updates": 2},
                   {"replay_size": 50, "replay_updates": 0, "planning_updates": 2}):
        learner = SVIC(SVICConfig(**{**SMALL.to_dict(), **change}), [2])
        learner.run()
        assert learner.records and learner.records != base.records, change


def test_multiresolution_cmacs_learn_in_place_of_vanilla(tmp_path):
    for kind in ("staged", "parallel"):
        config = SVICConfig(**{**SMALL.to_dict(), "multiresolution": kind, "num_levels": 2,
                               "resolution": (2, 2, 2), "level_steps": 200})
        learner = SVIC(config, [2, 3])
        for _ in range(300):
            learner.step()
        path = learner.save(tmp_path / kind)
        resumed = SVIC.load(path)
        learner.run(), resumed.run()
        assert resumed.records == learner.records and len(learner.records) >= 2
        assert learner.policy(1)(tasks.load("cartpole", "balance").reset().observation) in (0, 1, 2)
    with pytest.raises(ValueError, match="vanilla"):
        SVICConfig(multiresolution="staged", trace=0.5)




def test_angle_edges_reach_the_learner_its_policy_and_its_json():
    config = dataclasses.replace(POLE_C_BOXES, time_limit=2.0, max_trials=4,
                                 greedy_probability=1.0, trace=0.9, target="sarsa")
    assert "angle_edges" not in SVICConfig().to_dict()
    assert SVICConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    warped = SVIC(config, [1, 4])
    warped.run()
    even = SVIC(dataclasses.replace(config, angle_edges=()), [1, 4])
    even.run()
    assert warped.records != even.records
    alone = SVIC(config, [4])
    alone.run()
    assert _own(warped.records, 4) == alone.records


def test_barto_task_two_pushes_of_ten_newtons():
    """SVIC on Barto's task: one CMAC per push, the same trials on either backend,
    and the 1983 Euler integration on the batch only."""
    config = SVICConfig(num_actions=2, force=10.0, track_limit=2.4, max_trials=3,
                        time_limit=2.0, include_cart_position=True, resolution=(3, 3, 3, 3))
    learner = SVIC(config, [4])
    assert learner.cmac.predict(np.zeros((1, 4))).shape == (1, 2)
    learner.run()
    twin = SVIC(config, [4], backend="environments")
    twin.run()
    assert twin.records == learner.records and len(learner.records) == 3
    env = tasks.load("cartpole", "balance", {**config.task_kwargs(), "random": 0})
    assert env.action_spec().num_values == 2 and env.task.config.force == 10.0
    euler = SVICConfig(**{**config.to_dict(), "integrator": "euler"})
    by_euler = SVIC(euler, [4])
    by_euler.run()
    assert [r.steps for r in by_euler.records] != [r.steps for r in learner.records]
    with pytest.raises(ValueError, match="integrator"):
        SVIC(euler, [4], backend="environments")
    with pytest.raises(ValueError, match="integrator"):
        SVICConfig(integrator="leapfrog")
    with pytest.raises(ValueError, match="num_actions"):
        SVICConfig(num_actions=1)


SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def test_without_learning_every_target_takes_the_same_actions():
    """β = 0: the weights stay, so each target's trials show that it draws the same
    rows of the exploration stream in the same order."""
    runs = {}
    for target in ("max", "sarsa", "expected_sarsa"):
        learner = SVIC(dataclasses.replace(SMALL, learning_rate=0.0, target=target), [2, 4])
        learner.run()
        runs[target] = learner.records
    assert runs["max"] == runs["sarsa"] == runs["expected_sarsa"]
    assert len(runs["max"]) == 2 * SMALL.max_trials


@pytest.mark.parametrize("change", [
    {"target": "sarsa", "trace": 0.8},
    {"target": "max", "trace": 0.8, "replacing_traces": True},
    {"target": "expected_sarsa", "return_steps": 4},
    {"target": "sarsa", "return_steps": 3, "exploration_decay": 3.0, "decay_unit": "trials"},
])
def test_a_seed_gives_the_same_trials_alone_in_a_batch_and_on_dm_control(change):
    config = dataclasses.replace(SMALL, **change)
    alone = SVIC(config, [7])
    alone.run()
    for learner in (SVIC(config, [3, 7, 11]), SVIC(config, [7], backend="environments")):
        learner.run()
        assert _own(learner.records, 7) == alone.records
        np.testing.assert_array_equal(learner.cmac.weights[learner.seeds.index(7)],
                                      alone.cmac.weights[0])
    figure_1_3 = SVIC(dataclasses.replace(config, target="max", trace=0.0,
                                          replacing_traces=False), [7])
    figure_1_3.run()
    assert figure_1_3.records != alone.records and any(r.failed for r in alone.records)
