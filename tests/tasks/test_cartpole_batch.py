"""The batched cart-pole simulator against the dm_control tasks it twins."""

import math

import dm_env
import numpy as np
import pytest

import tasks
from tasks.cartpole_batch import CartPoleBatch

DEG = math.pi / 180

# Discrete-time LQR gains for the cart-pole linearised about upright, over
# (x - 1 m, θ, ẋ, θ̇) with Q = diag(1, 10, 1, 1), R = 0.001, at T = 0.02 s
GOAL_GAINS = np.array([-17.43, -175.0, -29.97, -46.77])


def _to_the_goal(observation, rng):
    """Bang-bang LQR toward x = 1 m: the sign of -K s where |K s| > 10 N, else no
    force; one action in ten at random."""
    state, x = observation["state"], observation["cart_position"]
    force = -(np.stack([x - 1, state[:, 0], state[:, 2], state[:, 1]], axis=-1) @ GOAL_GAINS)
    actions = np.where(np.abs(force) < 10, 2, np.where(force > 0, 0, 1))
    return np.where(rng.random(len(x)) < 0.1, rng.integers(0, 3, len(x)), actions)


def _random_pushes(observation, rng):
    return rng.choice([0, 0, 1, 1, 2], len(observation["cart_position"]))


def _compare(task_name, task_kwargs, policy=_random_pushes, batch_size=5, steps=250,
             nthread=2, seed=11):
    """Steps a batch and its members' dm_control twins on the same actions,
    asserting identical time steps; returns the LAST steps of the twins."""
    sim = CartPoleBatch(task_name, batch_size, random=seed, nthread=nthread, **task_kwargs)
    envs = [tasks.load("cartpole", task_name, task_kwargs={**task_kwargs, "random": s})
            for s in sim.seeds]
    rng = np.random.default_rng(seed)
    batch_step = sim.reset()
    for env in envs:
        env.reset()
    lasts = []
    for _ in range(steps):
        action = policy(batch_step.observation, rng)
        batch_step = sim.step(action)
        for i, env in enumerate(envs):
            step = env.step(action[i])
            assert batch_step.step_type[i] == step.step_type
            np.testing.assert_array_equal(batch_step.observation["state"][i],
                                          step.observation["state"])
            np.testing.assert_array_equal(batch_step.observation["cart_position"][i],
                                          step.observation["cart_position"])
            if step.first():
                assert batch_step.reward[i] == 0.0 and batch_step.discount[i] == 1.0
            else:
                assert batch_step.reward[i] == step.reward
                assert batch_step.discount[i] == step.discount
            if step.last():
                lasts.append(step)
    return lasts


def _counts(lasts):
    """The numbers of episodes that ended (discount 0) and were truncated."""
    ended = sum(step.discount == 0.0 for step in lasts)
    return ended, len(lasts) - ended


@pytest.mark.parametrize("task_name, task_kwargs", [
    ("balance", {}),
    ("balance_continuous", {"failure_angle_degrees": 20.0, "track_limit": 0.3}),
    ("goal", {}),
])
def test_members_match_dm_control_bit_for_bit(task_name, task_kwargs):
    lasts = _compare(task_name, task_kwargs)
    ended, truncated = _counts(lasts)
    assert ended > 20 and truncated == 0
    if "track_limit" in task_kwargs:
        assert any(abs(step.observation["state"][0]) < 20 * DEG for step in lasts)


def test_goal_reaching_matches_dm_control():
    lasts = _compare("goal", {}, policy=_to_the_goal, steps=400)
    assert sum(step.reward == 10.0 for step in lasts) >= 5


def test_time_limit_matches_dm_control():
    ended, truncated = _counts(_compare("balance", {"time_limit": 0.3}))
    assert ended > 5 and truncated > 5


def test_divergence_matches_dm_control():
    ended, _ = _counts(_compare("balance", {"force": 1e12}, steps=30))
    assert ended > 20


def test_thread_count_does_not_change_results():
    def run(nthread):
        sim = CartPoleBatch("balance_continuous", 16, random=2, nthread=nthread)
        actions = np.random.default_rng(0).integers(0, 3, (200, 16))
        steps = [sim.step(action) for action in actions]
        return np.stack([s.observation["state"] for s in steps]), np.stack(
            [s.reward for s in steps])

    for one, two in zip(run(1), run(2)):
        np.testing.assert_array_equal(one, two)


def test_finished_members_reset_individually():
    sim = CartPoleBatch("balance", 3, random=0, nthread=1)
    first = sim.reset()
    assert first.first().all() and (first.reward == 0).all() and (first.discount == 1).all()
    assert (np.abs(first.observation["state"][:, 0]) <= 0.1 * DEG).all()
    assert (first.observation["state"][:, 1:] == 0).all()
    assert (first.observation["cart_position"] == 0).all()
    # member 0 is pushed over, members 1 and 2 left alone
    step = sim.step(np.array([0, 2, 2]))
    while not step.last()[0]:
        assert step.mid().all()
        step = sim.step(np.array([0, 2, 2]))
    assert step.discount[0] == 0.0 and step.reward[0] == -1.0 and step.mid()[1:].all()
    previous = step.observation["state"][1:]
    step = sim.step(np.array([1, 2, 2]))
    np.testing.assert_array_equal(step.step_type, [dm_env.StepType.FIRST,
                                                   dm_env.StepType.MID, dm_env.StepType.MID])
    assert abs(step.observation["state"][0, 0]) <= 0.1 * DEG
    assert step.observation["cart_position"][0] == 0.0
    assert (np.abs(step.observation["state"][1:, 0]) > np.abs(previous[:, 0])).all()


def test_a_fresh_batch_starts_with_first():
    step = CartPoleBatch("goal", 4, random=0, nthread=1).step(np.zeros(4, int))
    assert step.first().all()


def test_members_have_their_own_random_streams():
    sim = CartPoleBatch("balance", 64, random=5, nthread=1)
    assert len(set(sim.seeds)) == 64
    assert CartPoleBatch("balance", 64, random=5, nthread=1).seeds == sim.seeds
    assert CartPoleBatch("balance", 64, random=6, nthread=1).seeds != sim.seeds
    angles = sim.reset().observation["state"][:, 0]
    assert len(set(angles)) == 64
    given = CartPoleBatch("balance", 3, random=[4, np.random.RandomState(4), 9], nthread=1)
    assert given.seeds == (4, None, 9)
    angles = given.reset().observation["state"][:, 0]
    assert angles[0] == angles[1] != angles[2]


@pytest.mark.parametrize("actions", [
    np.zeros(3, int), np.zeros((4, 1), int), 0, np.array([0, 1, 2, 3]),
    np.array([0, -1, 2, 1]), np.array([0.0, 1.5, 2.0, 1.0]), np.array([0, np.nan, 2, 1]),
    np.array(["0", "1", "2", "1"]), np.array([True, False, True, False])])
def test_invalid_actions_raise_and_move_nothing(actions):
    sim = CartPoleBatch("balance", 4, random=1, nthread=1)
    twin = CartPoleBatch("balance", 4, random=1, nthread=1)
    sim.reset(), twin.reset()
    sim.step(np.array([0, 1, 2, 0])), twin.step(np.array([0, 1, 2, 0]))
    with pytest.raises(ValueError, match="actions must"):
        sim.step(actions)
    valid = np.array([1, 1, 0, 2.0])
    np.testing.assert_array_equal(sim.step(valid).observation["state"],
                                  twin.step(valid).observation["state"])


@pytest.mark.parametrize("kwargs, error, match", [
    ({"batch_size": 0}, ValueError, "batch_size"),
    ({"batch_size": 2.0}, TypeError, "batch_size"),
    ({"nthread": -1}, ValueError, "nthread"),
    ({"task": "swingup"}, ValueError, "task"),
    ({"force": 0}, ValueError, "force"),
    ({"nthread": True}, TypeError, "nthread"),
    ({"time_limit": -1}, ValueError, "time_limit"),
    ({"force": math.nan}, ValueError, "force"),
    ({"track_limit": "2.4"}, TypeError, "track_limit"),
    ({"control_timestep": 0.03}, ValueError, "multiple"),
    ({"control_timestep": "0.02"}, TypeError, "control_timestep"),
    ({"control_timestep": True}, TypeError, "control_timestep"),
    ({"control_timestep": math.nan}, ValueError, "control_timestep"),
    ({"control_timestep": -0.02}, ValueError, "control_timestep"),
    ({"random": 1.5}, TypeError, "random"),
    ({"random": -1}, ValueError, "random"),
    ({"random": [1, 2**32, 3]}, ValueError, "random"),
    ({"random": [1, 2]}, ValueError, "random"),
    ({"random": [np.random.RandomState(0)] * 3}, ValueError, "random"),
    ({"random": [1, "2", 3]}, TypeError, "random"),
])
def test_constructor_validates(kwargs, error, match):
    kwargs = {"task": "balance", "batch_size": 3, **kwargs}
    with pytest.raises(error, match=match):
        CartPoleBatch(**kwargs)


def test_control_timestep_and_threads():
    sim = CartPoleBatch("balance", 2, control_timestep=0.04, nthread=1)
    assert sim.control_timestep() == pytest.approx(0.04) and sim.nthread == 1
    env = tasks.load("cartpole", "balance", environment_kwargs={"control_timestep": 0.04})
    assert env.control_timestep() == sim.control_timestep()


def test_failed_truncated_and_steps_flags():
    sim = CartPoleBatch("balance", 4, random=3, nthread=1, time_limit=0.4)
    sim.reset()
    pushes = np.array([0, 2, 0, 2])
    seen_failed = seen_truncated = False
    for n in range(1, 60):
        step = sim.step(pushes)
        np.testing.assert_array_equal(step.failed, step.last() & (step.discount == 0))
        np.testing.assert_array_equal(step.truncated, step.last() & (step.discount == 1))
        assert (step.steps[step.first()] == 0).all() and (step.steps <= 20).all()
        seen_failed |= step.failed.any()
        seen_truncated |= step.truncated.any()
        assert not (step.failed & step.truncated).any()
        if step.truncated.any():
            assert (step.steps[step.truncated] == 20).all()
    assert seen_failed and seen_truncated


def test_goal_reached_is_last_but_not_failed():
    sim = CartPoleBatch("goal", 6, random=11, nthread=1)
    rng = np.random.default_rng(0)
    step = sim.reset()
    reached = 0
    for _ in range(400):
        step = sim.step(_to_the_goal(step.observation, rng))
        goal = step.last() & (step.reward == 10.0)
        reached += goal.sum()
        assert not (step.failed & goal).any()
        np.testing.assert_array_equal(step.failed, step.last() & (step.reward == -1.0))
    assert reached >= 1


def test_frozen_members_stand_still_and_others_match_their_twins():
    sim = CartPoleBatch("balance", 4, random=8, nthread=2)
    twin = CartPoleBatch("balance", 4, random=8, nthread=1)
    sim.reset(), twin.reset()
    actions = np.random.default_rng(1).integers(0, 3, (120, 4))
    for action in actions[:10]:
        sim.step(action), twin.step(action)
    sim.freeze([1, 3])
    held = sim.step(actions[10])
    for action in actions[10:60]:
        step = sim.step(action)
        for name in ("step_type", "reward", "discount", "failed", "truncated", "steps"):
            np.testing.assert_array_equal(getattr(step, name)[[1, 3]],
                                          getattr(held, name)[[1, 3]])
        np.testing.assert_array_equal(step.observation["state"][[1, 3]],
                                      held.observation["state"][[1, 3]])
    assert sim.frozen.tolist() == [False, True, False, True]
    sim.unfreeze([1, 3])
    # a member continues where it stopped: it now lags its twin by 51 steps
    lagging = CartPoleBatch("balance", 4, random=8, nthread=1)
    lagging.reset()
    for action in actions[:10]:
        lagging.step(action)
    for i, action in enumerate(actions[60:110]):
        a = action.copy()
        step = sim.step(a)
        b = lagging.step(a)
        np.testing.assert_array_equal(step.observation["state"][[1, 3]],
                                      b.observation["state"][[1, 3]])


def test_reset_of_chosen_members():
    sim = CartPoleBatch("balance", 3, random=4, nthread=1)
    twin = CartPoleBatch("balance", 3, random=4, nthread=1)
    sim.reset(), twin.reset()
    for _ in range(5):
        sim.step(np.array([0, 1, 2]))
    sim.freeze([2])
    first = sim.reset([2, 0])
    assert first.first().all() and first.steps.tolist() == [0, 0]
    assert not sim.frozen.any()
    # the members' second episodes start from their streams' second angles
    np.testing.assert_array_equal(first.observation["state"][:, 0],
                                  twin.reset().observation["state"][[2, 0], 0])
    with pytest.raises(ValueError, match="ids"):
        sim.reset([0, 3])
    with pytest.raises(ValueError, match="distinct"):
        sim.freeze([1, 1])
    with pytest.raises(TypeError, match="ids"):
        sim.reset([0.5])


def test_state_round_trip_continues_bit_for_bit():
    actions = np.random.default_rng(2).integers(0, 3, (300, 5))
    sim = CartPoleBatch("balance", 5, random=9, nthread=1)
    sim.reset()
    for action in actions[:100]:
        sim.step(action)
    sim.freeze([4])
    state = sim.get_state()
    restored = CartPoleBatch("balance", 5, random=0, nthread=2)
    restored.set_state({name: value.copy() for name, value in state.items()})
    for action in actions[100:]:
        a, b = sim.step(action), restored.step(action)
        for one, two in zip(a, b):
            if isinstance(one, dict):
                for key in one:
                    np.testing.assert_array_equal(one[key], two[key])
            else:
                np.testing.assert_array_equal(one, two)
    bad = dict(state, steps=state["steps"][:3])
    with pytest.raises(ValueError, match="'steps'"):
        restored.set_state(bad)
    with pytest.raises(ValueError, match="fields"):
        restored.set_state({k: v for k, v in state.items() if k != "frozen"})


def test_default_is_one_thread():
    assert CartPoleBatch("balance", 2).nthread == 1
