"""SVIC's memory-based options (`rl.svic.memory`): the n-step queue, replay and Dyna's model."""

import dataclasses

import numpy as np
import pytest

from rl.svic import SVIC, SVICConfig
from rl.svic.memory import ReplayMemory, ReturnQueue


# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def test_n_step_updates_wait_for_n_steps_of_a_trial():
    config = SVICConfig(return_steps=5, initial_value=-0.5, greedy_trials=False)
    learner = SVIC(config, [3])
    start = learner.cmac.weights.copy()
    for _ in range(4):
        learner.step()
    np.testing.assert_array_equal(learner.cmac.weights, start)
    learner.step()      # the fifth: (x_0, k_0) moves toward γ^5 · (-0.5)
    assert (learner.cmac.weights != start).sum() == config.num_partitions
    one_step = SVIC(dataclasses.replace(config, return_steps=1), [3])
    one_step.step()
    assert (one_step.cmac.weights != start).sum() == config.num_partitions


def test_dynas_model_learns_the_dynamics():
    config = SVICConfig(**{**SMALL.to_dict(), "replay_size": 100, "planning_updates": 1})
    learner = SVIC(config, [5])
    learner.run()
    model = learner.model()[0]                   # (K, d+1, d)
    # near upright over 0.02 s: θ' − θ ≈ 0.02 θ̇, and pushing +F speeds the cart up
    np.testing.assert_allclose(model[:, 1, 0], 0.02, rtol=0.2)
    assert model[0, 3, 2] > 0.3 > -0.3 > model[1, 3, 2]
    with pytest.raises(ValueError, match="Dyna"):
        SVICConfig(planning_updates=1)


def test_n_step_returns_of_on_policy_targets_are_not_cut():
    queue = ReturnQueue(3, 1, 1, cut=False)
    for j, reward in enumerate((1.0, 2.0, 3.0)):
        queue.push(np.array([0]), np.array([[float(j)]]), np.array([0]), np.array([reward]),
                   np.array([0.5]), np.array([False]))     # exploratory: no cut all the same
    targets = []
    queue.update(np.array([True]), np.array([False]), np.array([[9.0]]),
                 lambda x: np.stack([x[:, 0], -x[:, 0]], axis=1),
                 lambda x, k, target, active: targets.append(target.copy()),
                 lambda q: q[:, 0] + 10.0)
    np.testing.assert_allclose(targets, [[1.0 + 0.5 * 2.0 + 0.25 * 3.0 + 0.125 * 19.0]])


def test_replay_memory_is_a_ring_of_each_seed_s_last_transitions():
    memory = ReplayMemory(3, 2, 1, [np.random.default_rng(s) for s in (0, 1)])
    for t in range(4):
        value = np.array([[float(t)], [10.0 + t]])
        memory.remember(np.array([0]) if t == 3 else np.array([0, 1]), value,
                        np.array([t % 3, 1]), -value[:, 0], np.full(2, 0.99), value + 0.5)
    np.testing.assert_array_equal(memory.count, [4, 3])
    np.testing.assert_array_equal(memory.x[0, :, 0], [3.0, 1.0, 2.0])   # t = 3 overwrote t = 0
    np.testing.assert_array_equal(memory.x[1, :, 0], [10.0, 11.0, 12.0])
    np.testing.assert_array_equal(memory.next[0, :, 0], memory.x[0, :, 0] + 0.5)
    np.testing.assert_array_equal(memory.action[0], [0, 1, 2])
    seen = set()
    for _ in range(200):
        slot, draw = memory.sample(np.array([True, True]))
        assert ((0 <= slot) & (slot < 3)).all() and ((0 <= draw) & (draw < 1)).all()
        seen.add(int(slot[0]))
    assert seen == {0, 1, 2}


def test_replay_calls_the_update_on_remembered_transitions():
    memory = ReplayMemory(2, 1, 1, [np.random.default_rng(0)])
    memory.remember(np.array([0]), np.array([[0.5]]), np.array([2]), np.array([-1.0]),
                    np.array([0.0]), np.array([[0.7]]))
    calls = []
    memory.replay(3, np.array([True]), lambda *args: calls.append(args))
    assert len(calls) == 3
    x, k, r, discount, x_next, active = calls[0]
    assert (x[0, 0], k[0], r[0], discount[0], x_next[0, 0]) == (0.5, 2, -1.0, 0.0, 0.7)
    assert active[0]
