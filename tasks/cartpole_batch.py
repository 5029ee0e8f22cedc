"""B cart-poles stepped at once on a thread pool, twins of the dm_control tasks.

    sim = CartPoleBatch("balance", batch_size=256, random=0)
    timestep = sim.reset()                  # every member FIRST
    timestep = sim.step(actions)            # actions (B,) in {0, 1, 2}

Member i is `tasks.load("cartpole", task, task_kwargs={"random": sim.seeds[i],
...})` with the same options: fed the same actions it gives the same
observations, rewards, discounts and step types, bit for bit. As in dm_env, a
member whose last step was LAST resets on the next `step` and returns FIRST,
ignoring its action; FIRST members report reward 0 and discount 1. Each member
draws its initial angles from its own `numpy.random.RandomState`. Physics runs
on `mujoco.batch.Batch`; the task logic is `tasks.cartpole_logic`'s, shared
with the dm_control tasks.
"""

import collections
import math
import numbers
import typing

import dm_env
from dm_control.rl import control
import mujoco
import mujoco.batch
import numpy as np

from tasks import cartpole, checks
from tasks import cartpole_logic as logic

_FIRST, _MID, _LAST = (np.int8(t.value) for t in dm_env.StepType)


class BatchTimeStep(typing.NamedTuple):
    """A `dm_env.TimeStep` over B members: each field has a leading axis of B.

    Attributes:
      step_type: (B,) int8 `dm_env.StepType` values.
      reward: (B,) float64, 0 where FIRST.
      discount: (B,) float64, 1 where FIRST.
      observation: OrderedDict of `state` (B, 3) and `cart_position` (B,).
    """

    step_type: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    observation: collections.OrderedDict

    def first(self):
        return self.step_type == _FIRST

    def mid(self):
        return self.step_type == _MID

    def last(self):
        return self.step_type == _LAST


def _member_randoms(random, batch_size):
    """One RandomState per member, and its integer seed (None where not known)."""
    if random is None or (isinstance(random, numbers.Integral) and not isinstance(random, bool)):
        if random is not None and random < 0:
            raise ValueError(f"random must be a non-negative seed, got {random!r}")
        seeds = tuple(int(seed) for seed in
                      np.random.SeedSequence(random).generate_state(batch_size))
        return [np.random.RandomState(seed) for seed in seeds], seeds
    if not isinstance(random, (list, tuple, np.ndarray)):
        raise TypeError(
            f"random must be None, an integer seed or a sequence of {batch_size} seeds "
            f"or RandomStates, got {random!r}")
    if len(random) != batch_size:
        raise ValueError(
            f"random must hold one seed or RandomState per member ({batch_size}), "
            f"got {len(random)}")
    randoms = [logic.random_state(r) for r in random]
    if len({id(r) for r in randoms}) != batch_size:
        raise ValueError("random must not give one RandomState to several members")
    seeds = tuple(None if isinstance(r, np.random.RandomState) or r is None else int(r)
                  for r in random)
    return randoms, seeds


class CartPoleBatch:
    """B cart-pole environments of one task, stepped together.

    Args:
      task: one of `tasks.cartpole_logic.TASKS`.
      batch_size: B, the number of members.
      random: None or an integer seed, from which `numpy.random.SeedSequence`
        derives the members' seeds (`seeds`); or a sequence of B integer seeds
        or RandomStates, one per member.
      time_limit, failure_angle_degrees, track_limit, force: the task options, as
        for `tasks.load("cartpole", task, task_kwargs=...)`.
      control_timestep: seconds each action is held, a multiple of the model's
        0.02 s timestep.
      nthread: threads stepping the physics; 0 for one per CPU.
    """

    def __init__(self, task="balance", batch_size=1, *, random=None,
                 time_limit=logic.TIME_LIMIT,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
                 force=logic.FORCE, control_timestep=logic.CONTROL_TIMESTEP, nthread=0):
        self.config = logic.TaskConfig(task=task, time_limit=time_limit,
                                       failure_angle_degrees=failure_angle_degrees,
                                       track_limit=track_limit, force=force)
        self.batch_size = checks.check_count("batch_size", batch_size, 1)
        nthread = checks.check_count("nthread", nthread, 0)
        control_timestep = checks.positive_number("control_timestep", control_timestep)
        self._randoms, self.seeds = _member_randoms(random, self.batch_size)

        self.model = mujoco.MjModel.from_xml_string(*cartpole.get_model_and_assets())
        timestep = self.model.opt.timestep
        self._n_sub_steps = control.compute_n_steps(control_timestep, timestep)
        # the step count at which dm_control's Environment truncates an episode
        self._step_limit = (math.inf if math.isinf(self.config.time_limit)
                            else self.config.time_limit / (timestep * self._n_sub_steps))

        self._batch = mujoco.batch.Batch(self.model, self.batch_size, nthread)
        # a simulation of a non-persistent batch is its integration-state row:
        # a member resets by taking the row that mj_resetData gives
        self._batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._reset_state = self._batch.state[0].copy()
        self._qpos = self._batch.bind("qpos")
        self._qvel = self._batch.bind("qvel")
        self._ctrl = self._batch.bind("ctrl")
        self._warning_counts = self._batch.warning[:, :, 1]
        self._state_before = np.empty_like(self._batch.state)
        self._steps = np.zeros(self.batch_size, np.int64)
        self._needs_reset = np.ones(self.batch_size, bool)

    def control_timestep(self):
        """Seconds between actions, as dm_control's `Environment.control_timestep()`."""
        return self.model.opt.timestep * self._n_sub_steps

    @property
    def nthread(self):
        return self._batch.nthread

    def reset(self):
        """Starts a new episode in every member; returns an all-FIRST `BatchTimeStep`."""
        self._reset(None)
        self._needs_reset[:] = False
        size = self.batch_size
        return BatchTimeStep(np.full(size, _FIRST), np.zeros(size), np.ones(size),
                             logic.observation(self._qpos, self._qvel))

    def step(self, actions):
        """Applies actions u (B,) in {0, 1, 2} for one control period.

        Members that ended on the previous step (or never started) reset instead
        and return FIRST; their actions are validated but ignored.

        Raises:
          ValueError: for actions of another shape, type or value; no member moves.
        """
        forces = logic.forces(actions, self.config.force, (self.batch_size,))
        resetting = self._needs_reset
        stepping = ~resetting
        any_resetting = bool(resetting.any())
        ids = np.flatnonzero(stepping) if any_resetting else None

        diverged = False
        if ids is None or ids.size:
            self._ctrl[stepping, 0] = forces[stepping]
            np.copyto(self._state_before, self._batch.state)
            warnings_before = self._warning_counts.copy()
            self._batch.step(ids, nstep=self._n_sub_steps)
            diverged = (self._warning_counts > warnings_before).any(axis=1)
            if diverged.any():
                # as tasks.cartpole.Physics: the state before the divergent step
                self._batch.state[diverged] = self._state_before[diverged]

        reward, ended = logic.outcome(self.config, self._qpos, self._qvel, diverged)
        self._steps += stepping
        truncated = stepping & (self._steps >= self._step_limit)
        ended &= stepping
        last = ended | truncated
        discount = np.where(ended & ~truncated, 0.0, 1.0)
        step_type = np.where(resetting, _FIRST, np.where(last, _LAST, _MID))
        if any_resetting:
            reward[resetting] = 0.0
            self._reset(np.flatnonzero(resetting))
        self._needs_reset = last
        return BatchTimeStep(step_type, reward, discount,
                             logic.observation(self._qpos, self._qvel))

    def _reset(self, ids):
        """Resets members `ids` (None for all) to θ uniform in ±0.1°, the rest zero."""
        members = range(self.batch_size) if ids is None else ids
        angles = [logic.initial_angle(self._randoms[i]) for i in members]
        index = slice(None) if ids is None else ids
        self._batch.state[index] = self._reset_state
        self._qpos[index, 1] = angles
        self._steps[index] = 0
