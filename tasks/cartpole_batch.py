"""B cart-poles stepped at once on a thread pool, twins of the dm_control tasks.

    sim = CartPoleBatch("balance", batch_size=256, random=0)
    timestep = sim.reset()                  # every member FIRST
    timestep = sim.step(actions)            # actions (B,) in {0, 1, 2}
    timestep.failed, timestep.truncated     # (B,) bool: why each LAST member ended
    sim.freeze(ids)                         # members ids stop (no physics time)
    first = sim.reset(ids)                  # members ids start anew (and thaw)

Member i is `tasks.load("cartpole", task, task_kwargs={"random": sim.seeds[i],
...})` with the same options: fed the same actions it gives the same
observations, rewards, discounts and step types, bit for bit. As in dm_env, a
member whose last step was LAST resets on the next `step` and returns FIRST,
ignoring its action; FIRST members report reward 0 and discount 1. A frozen
member (`freeze`) is not stepped: its entries of the time step stay as they
were until `unfreeze` or `reset`. Each member draws its initial angles from its
own `numpy.random.RandomState`. Physics runs on `mujoco.batch.Batch` (the
model's RK4), or with `integrator="euler"` by the 1983 explicit Euler step of
the published equations (`tasks.cartpole_equations`, no `tasks.load` twin);
the task logic is `tasks.cartpole_logic`'s, shared with the dm_control tasks.
`get_state` / `set_state` carry everything a batch needs to continue exactly;
`member_state(i)` reads one member's state, to watch it.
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
from tasks import cartpole_equations as equations
from tasks import cartpole_logic as logic

_FIRST, _MID, _LAST = (np.int8(t.value) for t in dm_env.StepType)
INTEGRATORS = ("rk4", "euler")


class BatchTimeStep(typing.NamedTuple):
    """A `dm_env.TimeStep` over B members: each field has a leading axis of B.

    Attributes:
      step_type: (B,) int8 `dm_env.StepType` values.
      reward: (B,) float64, 0 where FIRST.
      discount: (B,) float64, 1 where FIRST.
      observation: OrderedDict of `state` (B, 3) and `cart_position` (B,).
      failed: (B,) bool, true where this step failed the trial (|θ| ≥ θ_fail,
        the track's end, divergence): LAST with discount 0. A goal reached is
        LAST with discount 0 but not failed.
      truncated: (B,) bool, true where the time limit ended the trial: LAST
        with discount 1.
      steps: (B,) int64, the steps the member's current trial has taken (0 at
        FIRST).
    """

    step_type: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    observation: collections.OrderedDict
    failed: np.ndarray
    truncated: np.ndarray
    steps: np.ndarray

    def first(self):
        return self.step_type == _FIRST

    def mid(self):
        return self.step_type == _MID

    def last(self):
        return self.step_type == _LAST


class MemberState(typing.NamedTuple):
    """One member's cart-pole now: qpos (x, θ) and qvel (ẋ, θ̇), float64 (2,) copies,
    the force on the cart in its last step [N] and the steps of its current trial."""

    qpos: np.ndarray
    qvel: np.ndarray
    force: float
    steps: int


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
      time_limit, failure_angle_degrees, track_limit, force, num_actions: the
        task options, as for `tasks.load("cartpole", task, task_kwargs=...)`.
      integrator: "rk4", MuJoCo's integration of the model (the tasks'), or
        "euler", Barto et al.'s explicit Euler step of the equations of motion
        (`tasks.cartpole_equations.euler_step`), one per model timestep.
      control_timestep: seconds each action is held, a multiple of the model's
        0.02 s timestep.
      nthread: threads stepping the physics (0 for one per CPU); results do
        not depend on it. The default, 1, suits a sweep or a study that runs
        one job per core, where a second thread competes with the other job;
        pass 2 (or 0) for a lone run on idle cores (`scripts/benchmark.py --only
        cartpole` times the batch on 2 threads).
    """

    def __init__(self, task="balance", batch_size=1, *, random=None,
                 time_limit=logic.TIME_LIMIT,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
                 force=logic.FORCE, num_actions=logic.NUM_ACTIONS, integrator="rk4",
                 control_timestep=logic.CONTROL_TIMESTEP, nthread=1):
        self.config = logic.TaskConfig(task=task, time_limit=time_limit,
                                       failure_angle_degrees=failure_angle_degrees,
                                       track_limit=track_limit, force=force,
                                       num_actions=num_actions)
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        self.integrator = integrator
        self.batch_size = checks.check_count("batch_size", batch_size, 1)
        nthread = checks.check_count("nthread", nthread, 0)
        control_timestep = checks.positive_number("control_timestep", control_timestep)
        self._randoms, self.seeds = _member_randoms(random, self.batch_size)

        self.model = cartpole.compiled_model()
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
        self._frozen = np.zeros(self.batch_size, bool)
        # each member's entries of the last time step, kept while it is frozen
        self._last_type = np.full(self.batch_size, _FIRST)
        self._last_reward = np.zeros(self.batch_size)
        self._last_discount = np.ones(self.batch_size)
        self._last_failed = np.zeros(self.batch_size, bool)
        self._last_truncated = np.zeros(self.batch_size, bool)
        self._goal = self.config.task == "goal"

    def control_timestep(self):
        """Seconds between actions, as dm_control's `Environment.control_timestep()`."""
        return self.model.opt.timestep * self._n_sub_steps

    @property
    def nthread(self):
        return self._batch.nthread

    def reset(self, ids=None):
        """Starts a new episode in every member, or in members `ids` only.

        Reset members are thawed (see `freeze`).

        Args:
          ids: None for every member, or distinct member indices (a sequence or
            an int array).

        Returns:
          an all-FIRST `BatchTimeStep` over every member, or over `ids` only
          (leading axis len(ids), in the order given).

        Raises:
          ValueError, TypeError: for bad ids; no member changes then.
        """
        index = None if ids is None else self._ids(ids)
        self._reset(index)
        members = slice(None) if index is None else index
        self._needs_reset[members] = False
        self._frozen[members] = False
        self._last_type[members] = _FIRST
        self._last_reward[members] = 0.0
        self._last_discount[members] = 1.0
        self._last_failed[members] = False
        self._last_truncated[members] = False
        size = self.batch_size if index is None else index.size
        return BatchTimeStep(np.full(size, _FIRST), np.zeros(size), np.ones(size),
                             logic.observation(self._qpos[members], self._qvel[members]),
                             np.zeros(size, bool), np.zeros(size, bool),
                             np.zeros(size, np.int64))

    @property
    def frozen(self):
        """(B,) bool, read-only: the members `freeze` stopped."""
        view = self._frozen.view()
        view.flags.writeable = False
        return view

    def freeze(self, ids):
        """Stops members `ids`: `step` neither moves nor resets them, so they cost
        no physics time, and their entries of its time step keep the values of
        their last step. `unfreeze` continues them where they were; `reset`
        starts them anew."""
        self._frozen[self._ids(ids)] = True

    def unfreeze(self, ids):
        """Lets frozen members `ids` step again from where they stopped."""
        self._frozen[self._ids(ids)] = False

    def member_state(self, i):
        """Member i's `MemberState`: a few copied numbers, cheap enough for every step."""
        i = checks.check_count("i", i, 0, self.batch_size - 1)
        return MemberState(self._qpos[i].copy(), self._qvel[i].copy(),
                           float(self._ctrl[i, 0]), int(self._steps[i]))

    def member_random(self, i):
        """Member i's RandomState, the one its resets draw their starts from."""
        return self._randoms[checks.check_count("i", i, 0, self.batch_size - 1)]

    def _ids(self, ids):
        """Checked member indices: distinct integers in [0, B), int64 (n,)."""
        return checks.check_indices("ids", ids, self.batch_size)

    def step(self, actions):
        """Applies actions u (B,) in {0, 1, 2} for one control period.

        Members that ended on the previous step (or never started) reset instead
        and return FIRST; their actions are validated but ignored, as are those
        of frozen members, whose entries keep their last values.

        Raises:
          ValueError: for actions of another shape, type or value; no member moves.
        """
        forces = logic.forces(actions, self.config.force, (self.batch_size,),
                              self.config.num_actions)
        frozen = self._frozen
        any_frozen = bool(frozen.any())
        resetting = self._needs_reset & ~frozen if any_frozen else self._needs_reset
        stepping = ~(resetting | frozen)
        partial = any_frozen or bool(resetting.any())
        ids = np.flatnonzero(stepping) if partial else None

        diverged = False
        if ids is None or ids.size:
            self._ctrl[:, 0] = forces
            np.copyto(self._state_before, self._batch.state)
            if self.integrator == "rk4":
                warnings_before = self._warning_counts.copy()
                self._batch.step(ids, nstep=self._n_sub_steps)
                diverged = (self._warning_counts > warnings_before).any(axis=1)
            else:
                diverged = self._euler_step(slice(None) if ids is None else ids, forces)
            if diverged.any():
                # as tasks.cartpole.Physics: the state before the divergent step
                self._batch.state[diverged] = self._state_before[diverged]

        reward, ended = logic.outcome(self.config, self._qpos, self._qvel, diverged)
        failed = logic.failed(self.config, self._qpos, diverged) if self._goal else ended
        self._steps += stepping
        truncated = stepping & (self._steps >= self._step_limit)
        ended &= stepping
        last = ended | truncated
        failed = failed & stepping & ~truncated
        discount = np.where(ended & ~truncated, 0.0, 1.0)
        step_type = np.where(resetting, _FIRST, np.where(last, _LAST, _MID))
        if partial:
            reward[resetting] = 0.0
            if resetting.any():
                self._reset(np.flatnonzero(resetting))
            if any_frozen:
                for value, kept in ((step_type, self._last_type), (reward, self._last_reward),
                                    (discount, self._last_discount),
                                    (failed, self._last_failed),
                                    (truncated, self._last_truncated)):
                    value[frozen] = kept[frozen]
                last = np.where(frozen, self._needs_reset, last)
        self._last_type, self._last_reward, self._last_discount = step_type, reward, discount
        self._last_failed, self._last_truncated = failed, truncated
        self._needs_reset = last
        return BatchTimeStep(step_type, reward, discount,
                             logic.observation(self._qpos, self._qvel),
                             failed, truncated, self._steps.copy())

    def _euler_step(self, rows, forces):
        """Advances members `rows` by explicit Euler; returns (B,) bool, where a
        state became non-finite (divergence)."""
        qpos, qvel = self._qpos[rows], self._qvel[rows]
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(self._n_sub_steps):
                qpos, qvel = equations.euler_step(qpos, qvel, forces[rows],
                                                  self.model.opt.timestep)
        self._qpos[rows], self._qvel[rows] = qpos, qvel
        diverged = np.zeros(self.batch_size, bool)
        diverged[rows] = ~(np.isfinite(qpos).all(axis=-1) & np.isfinite(qvel).all(axis=-1))
        return diverged

    def _reset(self, ids):
        """Resets members `ids` (None for all) to θ uniform in ±0.1°, the rest zero."""
        members = range(self.batch_size) if ids is None else ids
        angles = [logic.initial_angle(self._randoms[i]) for i in members]
        index = slice(None) if ids is None else ids
        self._batch.state[index] = self._reset_state
        self._qpos[index, 1] = angles
        self._steps[index] = 0

    # -- checkpoints -----------------------------------------------------------

    _STATE_FIELDS = ("physics", "steps", "needs_reset", "frozen", "last_type", "last_reward",
                     "last_discount", "last_failed", "last_truncated", "random_keys",
                     "random_pos", "random_has_gauss", "random_gauss")

    def get_state(self):
        """Everything the batch needs to continue exactly, as a dict of arrays
        (physics rows, step counts, flags and each member's RandomState); no
        object arrays, so it saves without pickle. See `set_state`."""
        randoms = [r.get_state(legacy=False) for r in self._randoms]
        return {
            "physics": self._batch.state.copy(), "steps": self._steps.copy(),
            "needs_reset": self._needs_reset.copy(), "frozen": self._frozen.copy(),
            "last_type": self._last_type.copy(), "last_reward": self._last_reward.copy(),
            "last_discount": self._last_discount.copy(),
            "last_failed": self._last_failed.copy(),
            "last_truncated": self._last_truncated.copy(),
            "random_keys": np.stack([r["state"]["key"] for r in randoms]).astype(np.uint32),
            "random_pos": np.array([r["state"]["pos"] for r in randoms], np.int64),
            "random_has_gauss": np.array([r["has_gauss"] for r in randoms], np.int64),
            "random_gauss": np.array([r["gauss"] for r in randoms], np.float64),
        }

    def set_state(self, state):
        """Restores what `get_state` returned (of a batch of this size and model).

        Raises:
          ValueError: naming the field, for a missing or extra field or one of
            another shape or dtype; nothing is changed then.
        """
        if not isinstance(state, dict) or set(state) != set(self._STATE_FIELDS):
            got = sorted(state) if isinstance(state, dict) else type(state).__name__
            raise ValueError(f"state must hold fields {sorted(self._STATE_FIELDS)}, got {got}")
        expected = self.get_state()
        arrays = {}
        for name, like in expected.items():
            value = np.asarray(state[name])
            if value.shape != like.shape or (value.dtype.kind != like.dtype.kind):
                raise ValueError(
                    f"state field {name!r} must be {like.dtype} of shape {like.shape}, "
                    f"got {value.dtype} of shape {value.shape}")
            if value.dtype.kind == "f" and name != "random_gauss" and not np.isfinite(value).all():
                raise ValueError(f"state field {name!r} holds NaN or infinite values")
            arrays[name] = value.astype(like.dtype)
        if (arrays["random_pos"] < 0).any() or (arrays["random_pos"] > 624).any():
            raise ValueError("state field 'random_pos' must lie in [0, 624]")
        if not np.isin(arrays["last_type"], (_FIRST, _MID, _LAST)).all():
            raise ValueError("state field 'last_type' must hold dm_env.StepType values")
        if (arrays["steps"] < 0).any():
            raise ValueError("state field 'steps' must be >= 0")
        self._batch.state[:] = arrays["physics"]
        self._steps[:] = arrays["steps"]
        self._needs_reset = arrays["needs_reset"].copy()
        self._frozen[:] = arrays["frozen"]
        self._last_type, self._last_reward = arrays["last_type"], arrays["last_reward"]
        self._last_discount, self._last_failed = arrays["last_discount"], arrays["last_failed"]
        self._last_truncated = arrays["last_truncated"]
        for i, random in enumerate(self._randoms):
            random.set_state({"bit_generator": "MT19937",
                              "state": {"key": arrays["random_keys"][i],
                                        "pos": int(arrays["random_pos"][i])},
                              "has_gauss": int(arrays["random_has_gauss"][i]),
                              "gauss": float(arrays["random_gauss"][i])})
