"""dm_env cart-pole environments behind `CartPoleBatch`'s interface, one per member.

    sim = EnvironmentBatch(tasks.load("cartpole", "balance", {"random": s}) for s in seeds)
    timestep = sim.reset()                  # a `BatchTimeStep`, as CartPoleBatch's

What runs on a `CartPoleBatch` runs on it unchanged, member by member through the
dm_control tasks themselves (or wrappers of them, recording the states, say).
"""

import dm_env
import numpy as np

from tasks import cartpole_logic as logic
from tasks.cartpole_batch import BatchTimeStep, MemberState

_FIRST = np.int8(dm_env.StepType.FIRST.value)


class EnvironmentBatch:
    """dm_env environments behind `CartPoleBatch`'s interface (reset, step, freeze,
    unfreeze, frozen, member_state, member_random, batch_size): one
    `tasks.load("cartpole", ...)` per member."""

    def __init__(self, environments):
        self._envs = list(environments)
        self.batch_size = len(self._envs)
        self._frozen = np.zeros(self.batch_size, bool)
        self._needs_reset = np.ones(self.batch_size, bool)
        self._steps = np.zeros(self.batch_size, np.int64)
        # members never reset (frozen from the start) report FIRST, as CartPoleBatch's
        self._last = [(_FIRST, 0.0, 1.0, {name: spec.generate_value() for name, spec
                                          in env.observation_spec().items()}, False, False)
                      for env in self._envs]

    @property
    def frozen(self):
        return self._frozen.copy()

    def freeze(self, ids):
        self._frozen[np.asarray(ids, dtype=np.int64)] = True

    def unfreeze(self, ids):
        self._frozen[np.asarray(ids, dtype=np.int64)] = False

    def _entry(self, i, step):
        env = self._envs[i]
        failed = bool(step.last() and step.discount == 0.0 and logic.failed(
            env.task.config, env.physics.data.qpos, env.physics.diverged()))
        truncated = bool(step.last() and step.discount == 1.0)
        reward = 0.0 if step.first() else float(step.reward)
        discount = 1.0 if step.first() else float(step.discount)
        self._last[i] = (np.int8(step.step_type.value), reward, discount, step.observation,
                         failed, truncated)
        self._needs_reset[i] = step.last()

    def _gather(self, members):
        entries = [self._last[i] for i in members]
        return BatchTimeStep(
            np.array([e[0] for e in entries], np.int8), np.array([e[1] for e in entries]),
            np.array([e[2] for e in entries]),
            {"state": np.stack([e[3]["state"] for e in entries]),
             "cart_position": np.array([e[3]["cart_position"] for e in entries])},
            np.array([e[4] for e in entries]), np.array([e[5] for e in entries]),
            self._steps[members].copy())

    def reset(self, ids=None):
        members = range(self.batch_size) if ids is None else list(ids)
        for i in members:
            self._entry(i, self._envs[i].reset())
            self._steps[i] = 0
            self._frozen[i] = False
        return self._gather(list(members))

    def member_state(self, i):
        data = self._envs[i].physics.data
        return MemberState(data.qpos.copy(), data.qvel.copy(), float(data.ctrl[0]),
                           int(self._steps[i]))

    def member_random(self, i):
        return self._envs[i].task.random

    def step(self, actions):
        for i in range(self.batch_size):
            if self._frozen[i]:
                continue
            if self._needs_reset[i]:
                self._entry(i, self._envs[i].reset())
                self._steps[i] = 0
            else:
                self._entry(i, self._envs[i].step(int(actions[i])))
                self._steps[i] += 1
        return self._gather(range(self.batch_size))
