"""SVIC's greedy policy (`rl.svic.policy.GreedyPolicy`) on dm_control environments."""

import dataclasses

import numpy as np
import pytest

import tasks
from rl.svic import SVIC, SVICConfig, seed_streams, unfold_actions


def _own(records, seed):
    return [r for r in records if r.seed == seed]


@pytest.mark.parametrize("mirror", [False, True])
def test_the_greedy_policy_drives_a_dm_control_environment(mirror):
    # a layout whose greedy trials all fail within 20 s: the last one ran on the final weights
    config = SVICConfig(time_limit=20.0, max_trials=5, resolution=(4, 4, 4), mirror=mirror)
    learner = SVIC(config, [9])
    learner.run()
    last = learner.records[-1]
    assert last.greedy_steps > 0
    policy = learner.policy(0)
    # the greedy trials ran on the member seeded with the seed's second stream:
    # the same environment, reset as often, starts the last one from its state
    env = tasks.load("cartpole", "balance",
                     task_kwargs={**config.task_kwargs(), "random": seed_streams(9)[1]})
    for _ in range(sum(r.greedy_steps >= 0 for r in learner.records)):
        timestep = env.reset()
    steps = 0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
    assert steps == last.greedy_steps
    assert policy(timestep) in (0, 1, 2)


def test_a_mirrored_learner_acts_alike_from_either_side():
    config = SVICConfig(time_limit=2.0, max_trials=6, mirror=True, include_cart_position=True,
                        track_limit=2.4, resolution=(3, 3, 3, 3), offsets="asymmetric")
    alone = SVIC(config, [5])
    alone.run()
    batch = SVIC(config, [2, 5])
    batch.run()
    on_dm_control = SVIC(config, [5], backend="environments")
    on_dm_control.run()
    assert _own(batch.records, 5) == alone.records == on_dm_control.records
    np.testing.assert_array_equal(batch.cmac.weights[1], alone.cmac.weights[0])
    unfolded = SVIC(dataclasses.replace(config, mirror=False), [5])
    unfolded.run()
    assert unfolded.records != alone.records
    policy = alone.policy(0)
    states = np.random.default_rng(0).uniform(-1, 1, (200, 4)) * [0.2, 2.0, 3.0, 2.4]
    acted = set()
    for state in states:
        right = policy({"state": state[:3], "cart_position": state[3]})
        left = policy({"state": -state[:3], "cart_position": -state[3]})
        assert left == unfold_actions(right, True)
        acted.add(right)
    assert len(acted) > 1
