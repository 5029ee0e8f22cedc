"""`tasks.live_rollout.play`: a controller's trials played into a real live view, step for
step those of a plain environment."""

import numpy as np
import pytest

import tasks
from live_helpers import free_port
from tasks.controllers import BangBang, RandomActions
from tasks.live_rollout import play
from tasks.live_view import LiveView


def replay(policy, steps, seed=0):
    """The trials begun and the last state of `steps` steps on a plain environment."""
    env = tasks.load("cartpole", "balance", {"random": seed})
    timestep, trials = env.reset(), 1
    for _ in range(steps):
        if timestep.last():
            timestep, trials = env.reset(), trials + 1
        timestep = env.step(policy(timestep.observation))
    return trials, env.physics.data.qpos.copy()


def test_play_restarts_trials_and_shows_every_step():
    steps = 400
    trials, qpos = replay(RandomActions(0), steps)
    assert trials > 2                       # random actions fail within a second or two
    with LiveView(port=free_port()) as view:
        assert play(RandomActions(0), view, task_kwargs={"random": 0}, speed=1000,
                    steps=steps) == trials
        np.testing.assert_array_equal(view.data.qpos, qpos)
        assert play(BangBang(), view, task_kwargs={"random": 0}, speed=1000, steps=100) == 1


@pytest.mark.parametrize("kwargs, error", [({"speed": 0}, ValueError),
                                           ({"speed": float("nan")}, ValueError),
                                           ({"steps": -1}, ValueError)])
def test_play_checks_its_arguments(kwargs, error):
    with pytest.raises(error):
        play(BangBang(), None, **kwargs)
