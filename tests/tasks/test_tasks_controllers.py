"""The hand-written cart-pole controllers (`tasks.controllers`): BangBang balances from
hard starts and keeps the cart near the centre; both refuse what is not an observation."""

import numpy as np
import pytest

import tasks
from tasks.controllers import BangBang, RandomActions


def _run(policy, seconds, seed=0, start=None):
    env = tasks.load("cartpole", "balance", {"random": seed, "time_limit": seconds})
    timestep = env.reset()
    if start is not None:
        with env.physics.reset_context():
            env.physics.data.qpos[:], env.physics.data.qvel[:] = start
        timestep = env.step(2)
    steps, peak = 0, 0.0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
        peak = max(peak, abs(float(timestep.observation["cart_position"])))
    return timestep, peak


@pytest.mark.parametrize("start", [None, ([0.0, 0.15], [0.0, 0.0]), ([1.5, 0.0], [0.0, 0.0]),
                                   ([0.0, 0.05], [2.0, 0.0])])
def test_bang_bang_balances_and_keeps_the_cart_near_the_centre(start):
    timestep, peak = _run(BangBang(), 20.0, start=start)
    assert timestep.discount == 1.0         # truncated at the limit, not failed
    assert peak < 2.0


def test_bang_bang_pushes_toward_the_lean_and_rests_inside_the_deadband():
    policy = BangBang()
    lean = {"state": np.array([0.05, 0.0, 0.0]), "cart_position": np.float64(0.0)}
    assert policy(lean) == 0
    assert policy({**lean, "state": -lean["state"]}) == 1
    assert policy({**lean, "state": np.zeros(3)}) == 2


def test_random_actions_follow_their_seed():
    observation = {"state": np.zeros(3), "cart_position": 0.0}
    a, b = RandomActions(5), RandomActions(5)
    assert [a(observation) for _ in range(50)] == [b(observation) for _ in range(50)]
    assert set(a(observation) for _ in range(200)) == {0, 1, 2}


@pytest.mark.parametrize("kwargs, error", [
    ({"deadband": -1.0}, ValueError), ({"velocity_gain": "1"}, TypeError),
    ({"position_gain": float("nan")}, ValueError)])
def test_bang_bang_rejects_bad_gains(kwargs, error):
    with pytest.raises(error, match=next(iter(kwargs))):
        BangBang(**kwargs)


@pytest.mark.parametrize("observation, error", [
    ({"state": np.zeros(2), "cart_position": 0.0}, ValueError),
    ([0.0, 0.0, 0.0], TypeError), ({"state": np.zeros(3)}, TypeError)])
def test_controllers_reject_what_is_not_a_cart_pole_observation(observation, error):
    with pytest.raises(error, match="state"):
        BangBang()(observation)
