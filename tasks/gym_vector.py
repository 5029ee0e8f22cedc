"""The cart-pole ids as native Gymnasium vector environments, on `CartPoleBatch`.

    import gymnasium
    import tasks

    envs = gymnasium.make_vec("tasks/CartPoleBalance-v0", num_envs=64)  # CartPoleVectorEnv
    observations, infos = envs.reset(seed=0)
    observations, rewards, terminations, truncations, infos = envs.step(
        envs.action_space.sample())

Every cart-pole id of `tasks.gym` registers `CartPoleVectorEnv` as its
`vector_entry_point`, so `make_vec` builds one batched simulator
(`tasks.cartpole_batch.CartPoleBatch`) instead of `num_envs` Python
environments. It returns what `gymnasium.vector.SyncVectorEnv` over the single
ids returns, bit for bit: the same observations, rewards, terminations,
truncations and infos, for the same seeds and actions, in each autoreset mode.

Autoreset modes (`metadata["autoreset_mode"]`, Gymnasium's semantics):

    NEXT_STEP   (the default, Gymnasium's) the step after a sub-environment's
                episode ended resets it: its action is ignored, it returns the
                first observation with reward 0, not terminated nor truncated.
    SAME_STEP   the step that ends an episode resets the sub-environment at once
                and returns the first observation of the next episode; the last
                one is in `info["final_obs"]` (an object array of observations,
                None where no episode ended; mask `info["_final_obs"]`),
                with `info["final_info"]` ({}: the single ids return no info)
                and its mask `info["_final_info"]`.
    DISABLED    a step with an ended sub-environment raises ResetNeeded; reset
                the ended ones with `reset(options={"reset_mask": mask})`.

`reset(seed=s)` seeds sub-environment i as the single id's `reset(seed=s + i)`;
a list gives one seed (or None) per sub-environment; None leaves the seeds as
they were (drawn from the operating system at construction). `reset(options=
{"reset_mask": mask})` resets only where the (num_envs,) bool mask is true, in
any mode, and returns the other sub-environments' last observations.
"""

import numpy as np
from gymnasium import error, spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tasks import cartpole, checks, rendering
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import CartPoleBatch
from tasks.gym import as_observation, observation_space

TASKS = tuple(cartpole.SUITE)       # balance, balance_continuous, goal, barto
_MAX_SEED = 2**32 - 1               # a RandomState's, as the single ids'


def cartpole_batch(batch_size, random, task="balance", time_limit=logic.TIME_LIMIT,
                   failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
                   force=logic.FORCE, nthread=1):
    """The `CartPoleBatch` of a cart-pole id's settings (`gymnasium.spec(id).kwargs`):
    "barto" is the balance task with two actions."""
    return CartPoleBatch("balance" if task == "barto" else task, batch_size, random=random,
                         time_limit=time_limit, failure_angle_degrees=failure_angle_degrees,
                         track_limit=track_limit, force=force,
                         num_actions=2 if task == "barto" else logic.NUM_ACTIONS,
                         nthread=nthread)


def _autoreset_mode(mode):
    try:
        return AutoresetMode(mode)
    except ValueError:
        allowed = [m.value for m in AutoresetMode]
        raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {allowed}, "
                         f"got {mode!r}") from None


class CartPoleVectorEnv(VectorEnv):
    """`num_envs` cart-poles of one task as a `gymnasium.vector.VectorEnv`.

    Args:
      num_envs: the number of sub-environments, an integer >= 1.
      task, time_limit, failure_angle_degrees, track_limit, force: as for
        `tasks.gym.CartPoleEnv` ("barto" has two actions).
      render_mode: None or "rgb_array": `render()` gives one (height, width, 3)
        uint8 frame per sub-environment, the single id's.
      width, height, camera_id: as for `tasks.gym.CartPoleEnv`.
      autoreset_mode: an `AutoresetMode` or its value ("NextStep", "SameStep",
        "Disabled").
      nthread: `CartPoleBatch`'s threads (results do not depend on it).
      visualize_reward: False only; the reward colours need the single ids
        (`vectorization_mode="sync"`).
      observation: "dict" or "box", as for `tasks.gym.CartPoleEnv`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1 / logic.CONTROL_TIMESTEP),
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs=1, task="balance", time_limit=logic.TIME_LIMIT,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
                 force=logic.FORCE, render_mode=None, width=320, height=240,
                 camera_id="tracking", autoreset_mode=AutoresetMode.NEXT_STEP, nthread=1,
                 visualize_reward=False, observation="dict"):
        self.num_envs = checks.check_count("num_envs", num_envs, 1)
        self.single_observation_space = observation_space(observation)
        self._observation_kind = observation
        if not isinstance(visualize_reward, bool):
            raise TypeError(f"visualize_reward must be a bool, got {visualize_reward!r}")
        if visualize_reward:
            raise ValueError("visualize_reward=True needs the single ids: make_vec(..., "
                             "vectorization_mode='sync')")
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self._frame_size = rendering.Renderer.check(width, height, camera_id)
        # one RandomState per sub-environment, reseeded by reset(seed=...)
        self._randoms = [np.random.RandomState() for _ in range(self.num_envs)]
        self._batch = cartpole_batch(self.num_envs, self._randoms, task, time_limit,
                                     failure_angle_degrees, track_limit, force, nthread)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = render_mode
        self.single_action_space = spaces.Discrete(self._batch.config.num_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._observations = None          # the last observations; None before reset
        self._ended = np.zeros(self.num_envs, bool)
        self._renderer = None

    @property
    def batch(self):
        """The `CartPoleBatch` underneath (its `member_state(i)`, `get_state()`)."""
        return self._batch

    def _batched(self, observation):
        """A `CartPoleBatch` observation as float32 arrays of the single ids' shapes."""
        return as_observation(observation, self._observation_kind)

    def _copy(self):
        if self._observation_kind == "box":
            return self._observations.copy()
        return {name: value.copy() for name, value in self._observations.items()}

    def _assign(self, ids, observation):
        """Sets the last observations of sub-environments `ids` to `observation`'s."""
        if self._observation_kind == "box":
            self._observations[ids] = observation
        else:
            for name, value in observation.items():
                self._observations[name][ids] = value

    def _member(self, i):
        """Sub-environment i's last observation, as the single id gives it."""
        if self._observation_kind == "box":
            return self._observations[i].copy()
        return {name: value[i].copy() for name, value in self._observations.items()}

    def _seeds(self, seed):
        """One seed (or None) per sub-environment, checked before anything changes."""
        if seed is None:
            return [None] * self.num_envs
        if checks.is_integer(seed):
            checks.check_count("seed", seed, 0, _MAX_SEED - self.num_envs + 1)
            return [int(seed) + i for i in range(self.num_envs)]
        if not isinstance(seed, (list, tuple)):
            raise TypeError(f"seed must be None, an integer or a list of {self.num_envs} "
                            f"seeds, got {seed!r}")
        if len(seed) != self.num_envs:
            raise ValueError(f"seed must hold one seed per sub-environment ({self.num_envs}), "
                             f"got {len(seed)}")
        return [None if s is None else checks.check_count("seed", s, 0, _MAX_SEED)
                for s in seed]

    def _reset_mask(self, options):
        """The sub-environments `options` resets: None for all, else a (num_envs,) bool array."""
        if options is None:
            return None
        if not isinstance(options, dict) or set(options) - {"reset_mask"}:
            raise ValueError(f"reset takes only the option 'reset_mask', got {options!r}")
        if "reset_mask" not in options:
            return None
        mask = options["reset_mask"]
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
            raise TypeError(f"options['reset_mask'] must be a numpy bool array, got {mask!r}")
        if mask.shape != (self.num_envs,):
            raise ValueError(f"options['reset_mask'] must have shape ({self.num_envs},), "
                             f"got {mask.shape}")
        if not mask.any():
            raise ValueError("options['reset_mask'] must be true for at least one "
                             "sub-environment")
        return mask.copy()

    def reset(self, *, seed=None, options=None):
        """Starts new episodes in every sub-environment, or where options["reset_mask"]
        is true; returns (observations, {})."""
        mask = self._reset_mask(options)
        seeds = self._seeds(seed)
        if mask is not None and self._observations is None:
            if not mask.all():
                raise error.ResetNeeded("the first reset must reset every sub-environment")
            mask = None
        super().reset(seed=seed if checks.is_integer(seed) else None)
        ids = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        for i in ids:
            if seeds[i] is not None:
                self._randoms[i].seed(seeds[i])
        first = self._batched(self._batch.reset(None if mask is None else ids).observation)
        if mask is None:
            self._observations = first
        else:
            self._assign(ids, first)
        self._ended[ids] = False
        return self._copy(), {}

    def step(self, actions):
        """One 0.02 s control step of every sub-environment, with actions (num_envs,)
        in [0, num_actions); bad actions raise ValueError and nothing moves."""
        if self._observations is None:
            raise error.ResetNeeded("call reset() before step()")
        if self.autoreset_mode is AutoresetMode.DISABLED and self._ended.any():
            raise error.ResetNeeded(
                f"sub-environments {np.flatnonzero(self._ended).tolist()} have ended and "
                "autoreset is disabled: reset(options={'reset_mask': ...}) them first")
        timestep = self._batch.step(actions)
        rewards = timestep.reward.copy()     # before a reset of the batch zeroes its entries
        last = timestep.last()
        terminations = last & (timestep.discount == 0.0)
        truncations = last & ~terminations
        self._observations = self._batched(timestep.observation)
        infos = {}
        if self.autoreset_mode is AutoresetMode.SAME_STEP and last.any():
            ids = np.flatnonzero(last)
            final = np.full(self.num_envs, None, dtype=object)
            for i in ids:
                final[i] = self._member(i)
            infos = {"final_obs": final, "_final_obs": last.copy(),
                     "final_info": {}, "_final_info": last.copy()}
            self._assign(ids, self._batched(self._batch.reset(ids).observation))
            last = np.zeros(self.num_envs, bool)
        self._ended = last
        return self._copy(), rewards, terminations, truncations, infos

    def render(self):
        """A tuple of one (height, width, 3) uint8 frame per sub-environment, the single
        ids' frames of the same states, for render_mode "rgb_array"; else None."""
        if self.render_mode is None:
            return None
        width, height, camera = self._frame_size
        if self._renderer is None:
            self._renderer = rendering.Renderer(width, height, camera)
        physics = self._renderer.physics
        frames = []
        for i in range(self.num_envs):
            state = self._batch.member_state(i)
            physics.data.qpos[:], physics.data.qvel[:] = state.qpos, state.qvel
            physics.forward()
            frames.append(physics.render(height, width, camera_id=camera))
        return tuple(frames)

    def close_extras(self, **kwargs):
        """Frees the GL context of `render`, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
