"""A controller on the cart-pole in real time, every step shown on a `LiveView`.

    with LiveView() as view:
        play(BangBang(), view)                 # until interrupted
        play(policy, view, speed=4, steps=500) # four times real time, 500 steps

Trials restart when one ends, as in learning; the environment is
`tasks.load("cartpole", task, task_kwargs)`.
"""

import time

import tasks
from tasks import checks
from tasks.live_view import caption

_MAX_LAG = 0.25     # s behind schedule after which the schedule restarts (no burst)


def play(policy, view, task="balance", task_kwargs=None, speed=1.0, steps=None):
    """Runs `policy` (observation -> action) at `speed` times real time (0.02 s of
    simulated time per step), showing each step with its trial, time in the trial,
    θ and force. Runs `steps` steps, or until interrupted when None.

    Returns:
      the number of trials begun.
    """
    speed = checks.positive_number("speed", speed)
    if steps is not None:
        steps = checks.check_count("steps", steps, 0)
    if not callable(policy):
        raise TypeError(f"policy must be callable on observations, got {policy!r}")
    env = tasks.load("cartpole", task, task_kwargs)
    physics = env.physics
    period = env.control_timestep() / speed
    timestep, trial, in_trial, taken = env.reset(), 1, 0, 0
    start = time.monotonic()
    while steps is None or taken < steps:
        if timestep.last():
            timestep, trial, in_trial = env.reset(), trial + 1, 0
        timestep = env.step(policy(timestep.observation))
        taken, in_trial = taken + 1, in_trial + 1
        view.show(physics.data.qpos, physics.data.qvel,
                  caption(f"trial {trial}", in_trial * env.control_timestep(),
                          physics.pole_angle(), physics.data.ctrl[0]))
        lag = time.monotonic() - (start + taken * period)
        if lag < 0:
            time.sleep(-lag)
        elif lag > _MAX_LAG:
            start = time.monotonic() - taken * period
    return trial
