"""dm_env cart-pole environments behind `CartPoleBatch`'s interface
(`tasks.environment_batch.EnvironmentBatch`): member for member the batch it stands in for."""

import numpy as np
import pytest

import tasks
from tasks.cartpole_batch import CartPoleBatch
from tasks.environment_batch import EnvironmentBatch

SEED = 5


def twins(batch_size=4, task="balance", **task_kwargs):
    sim = CartPoleBatch(task, batch_size, random=SEED, **task_kwargs)
    envs = EnvironmentBatch(tasks.load("cartpole", task, {**task_kwargs, "random": s})
                            for s in sim.seeds)
    return sim, envs


def assert_same(ours, theirs):
    for name in ("step_type", "reward", "discount", "failed", "truncated", "steps"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(theirs, name), err_msg=name)
    for name in ("state", "cart_position"):
        np.testing.assert_array_equal(ours.observation[name], theirs.observation[name])


@pytest.mark.parametrize("task_kwargs", [{}, {"time_limit": 0.5}, {"track_limit": 0.3}])
def test_steps_like_the_batch_it_stands_in_for(task_kwargs):
    sim, envs = twins(**task_kwargs)
    assert envs.batch_size == sim.batch_size == 4
    assert_same(envs.reset(), sim.reset())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(300):
        actions = rng.integers(0, 3, 4)
        step = envs.step(actions)
        assert_same(step, sim.step(actions))
        ended += int((step.failed | step.truncated).sum())
        for i in range(4):
            ours, theirs = envs.member_state(i), sim.member_state(i)
            np.testing.assert_array_equal(ours.qpos, theirs.qpos)
            np.testing.assert_array_equal(ours.qvel, theirs.qvel)
            assert (ours.force, ours.steps) == (theirs.force, theirs.steps)
    assert ended > 4                          # trials ended and members reset on their own


def test_frozen_members_stand_still_and_reset_thaws_them():
    sim, envs = twins()
    envs.reset(), sim.reset()
    actions = np.zeros(4, int)
    for _ in range(3):
        envs.step(actions), sim.step(actions)
    envs.freeze([1, 3]), sim.freeze([1, 3])
    np.testing.assert_array_equal(envs.frozen, [False, True, False, True])
    before = envs.member_state(1)
    for _ in range(5):
        assert_same(envs.step(actions), sim.step(actions))
    assert envs.member_state(1).steps == before.steps
    np.testing.assert_array_equal(envs.member_state(1).qpos, before.qpos)
    envs.unfreeze([1]), sim.unfreeze([1])
    assert_same(envs.step(actions), sim.step(actions))
    assert_same(envs.reset([3]), sim.reset([3]))
    assert not envs.frozen.any() and not sim.frozen.any()
    assert_same(envs.step(actions), sim.step(actions))


def test_member_random_is_the_environments_own_stream():
    sim = CartPoleBatch("balance", 2, random=SEED)
    environments = [tasks.load("cartpole", "balance", {"random": s}) for s in sim.seeds]
    envs = EnvironmentBatch(environments)
    envs.reset(), sim.reset()
    for i, env in enumerate(environments):
        assert envs.member_random(i) is env.task.random
        np.testing.assert_array_equal(envs.member_random(i).get_state()[1],
                                      sim.member_random(i).get_state()[1])
