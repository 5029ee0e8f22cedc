"""The lab's tasks as Gymnasium environments, registered when `tasks` is imported.

    import gymnasium
    import tasks

    env = gymnasium.make("tasks/CartPoleBalance-v0", render_mode="rgb_array")
    observation, info = env.reset(seed=0)

`IDS` maps every `(domain, task)` of `tasks.ALL_TASKS` to its id. Gymnasium is
the `gym` extra; without it `import tasks` registers nothing.

Cart-pole ids (`CartPoleEnv`): `Discrete(3)` actions as in `tasks.cartpole`; the
observation is a `Dict` of float32 `Box`es, `state` (3,) = (θ, θ̇, ẋ) and
`cart_position` (1,) = x (a scalar in the dm_control observation), which
stable-baselines3's `MultiInputPolicy` takes as it is; with `observation="box"`
it is one float32 `Box` (4,) = (θ, θ̇, ẋ, x), as Gymnasium's own `CartPole-v1`
gives, for `MlpPolicy` and any library that takes only a `Box`:

    env = gymnasium.make("tasks/CartPoleBarto-v0", observation="box")

The task ends episodes:
terminated on failure or at the goal, truncated at `time_limit` seconds, so the
ids register no `max_episode_steps`. `render_fps` is 50, one frame per 0.02 s
control step. `gymnasium.make_vec(id, num_envs)` builds their vector entry point,
`tasks.gym_vector.CartPoleVectorEnv`: one batched simulator, bit-identical to
`SyncVectorEnv` over the single ids.

Tabular ids (`TabularEnv`): `Discrete` states and actions, and the mask of the
actions available in the new state as `info["action_mask"]` (int8, Gymnasium's
convention: `env.action_space.sample(mask=info["action_mask"])`; `action_masks()`
for sb3-contrib's MaskablePPO). An unavailable action raises ValueError. The MDP
is continuing; `gymnasium.make(id, max_episode_steps=N)` truncates it.

`reset(seed=s)` seeds the task as `tasks.load(..., task_kwargs={"random": s})`
does, so both give the same episodes; an unseeded first reset draws a seed from
the operating system.
"""

import gymnasium
from gymnasium import error, spaces
import numpy as np

import tasks
from tasks import cartpole_logic as logic
from tasks import checks

IDS = {
    ("cartpole", "balance"): "tasks/CartPoleBalance-v0",
    ("cartpole", "balance_continuous"): "tasks/CartPoleBalanceContinuous-v0",
    ("cartpole", "goal"): "tasks/CartPoleGoal-v0",
    ("cartpole", "barto"): "tasks/CartPoleBarto-v0",
    ("howard", "taxicab"): "tasks/HowardTaxicab-v0",
    ("howard", "two_state"): "tasks/HowardTwoState-v0",
}


def register():
    """Registers every id of `IDS` that Gymnasium does not know yet."""
    for (domain, task), env_id in IDS.items():
        if env_id in gymnasium.registry:
            continue
        if domain == "cartpole":
            kwargs = {"task": task, "time_limit": logic.TIME_LIMIT,
                      "failure_angle_degrees": logic.FAILURE_ANGLE_DEGREES,
                      "track_limit": None, "force": logic.FORCE}
            if task == "barto":     # Barto et al.'s settings; two actions (the factory's)
                kwargs.update(time_limit=logic.BARTO_TIME_LIMIT,
                              track_limit=logic.BARTO_TRACK_LIMIT, force=logic.BARTO_FORCE)
            gymnasium.register(env_id, entry_point="tasks.gym:CartPoleEnv",
                               vector_entry_point="tasks.gym_vector:CartPoleVectorEnv",
                               kwargs=kwargs)
        else:
            gymnasium.register(env_id, entry_point="tasks.gym:TabularEnv",
                               kwargs={"task": task})


# The observations a cart-pole id gives (`observation=`): the dm_control observation's
# entries as a Dict, or them concatenated in this order into one Box.
OBSERVATIONS = ("dict", "box")
OBSERVATION_SHAPES = {"state": (3,), "cart_position": (1,)}


def observation_space(observation):
    """The single cart-pole's observation space for `observation` ("dict" or "box")."""
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
    boxes = {name: spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
             for name, shape in OBSERVATION_SHAPES.items()}
    if observation == "dict":
        return spaces.Dict(boxes)
    return spaces.Box(-np.inf, np.inf, shape=(sum(s[0] for s in OBSERVATION_SHAPES.values()),),
                      dtype=np.float32)


def as_observation(values, observation):
    """A dm_control observation (one environment's, or a batch's with a leading axis) as
    float32 arrays of the single id's shapes: a dict for "dict", else one array (..., 4)."""
    parts = {name: np.asarray(values[name], np.float32).reshape(-1, *shape)
             for name, shape in OBSERVATION_SHAPES.items()}
    if observation == "dict":       # in the order of the Dict space's keys (sorted)
        return dict(sorted(parts.items()))
    return np.concatenate(list(parts.values()), axis=-1)


def _check_options(options):
    if options is not None and (not isinstance(options, dict) or options):
        raise ValueError(f"reset takes no options, got {options!r}")


class CartPoleEnv(gymnasium.Env):
    """A cart-pole task of `tasks.cartpole` as a Gymnasium environment.

    Args:
      task: "balance", "balance_continuous", "goal" or "barto" (`Discrete(2)`).
      time_limit, failure_angle_degrees, track_limit, force: the task's settings
        (`tasks.cartpole_logic.TaskConfig`).
      render_mode: None or "rgb_array" (uint8 frames of `height` × `width`).
      width, height: frame size in pixels, at most the model's off-screen buffer.
      camera_id: the camera's name or index ("tracking" follows the cart).
      visualize_reward: colour the cart and pole by the margin to failure.
      observation: "dict" (`state` and `cart_position`) or "box" (one (4,) array).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1 / logic.CONTROL_TIMESTEP)}

    def __init__(self, task="balance", time_limit=logic.TIME_LIMIT,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
                 force=logic.FORCE, render_mode=None, width=320, height=240,
                 camera_id="tracking", visualize_reward=False, observation="dict"):
        self.observation_space = observation_space(observation)
        self._observation_kind = observation
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self._env = tasks.load(
            "cartpole", task, visualize_reward=visualize_reward,
            task_kwargs={"time_limit": time_limit, "track_limit": track_limit, "force": force,
                         "failure_angle_degrees": failure_angle_degrees})
        model = self._env.physics.model
        self._width = checks.check_count("width", width, 1, model.vis.global_.offwidth)
        self._height = checks.check_count("height", height, 1, model.vis.global_.offheight)
        cameras = [model.camera(i).name for i in range(model.ncam)]
        if camera_id not in cameras and not (
                checks.is_integer(camera_id) and -1 <= camera_id < model.ncam):
            raise ValueError(f"camera_id must be one of {cameras} or an index in "
                             f"[-1, {model.ncam}), got {camera_id!r}")
        self._camera_id = camera_id
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(self._env.action_spec().num_values)
        self._ended = True

    @property
    def dm_env(self):
        """The dm_control environment underneath (its `physics`, `task`)."""
        return self._env

    def _observation(self, timestep):
        batch = as_observation(timestep.observation, self._observation_kind)
        if self._observation_kind == "dict":
            return {name: value[0] for name, value in batch.items()}
        return batch[0]

    def reset(self, *, seed=None, options=None):
        _check_options(options)
        if seed is not None:
            checks.check_count("seed", seed, 0, 2**32 - 1)     # a RandomState's seed
        super().reset(seed=seed)
        if seed is not None:
            self._env.task.random.seed(seed)
        self._ended = False
        return self._observation(self._env.reset()), {}

    def step(self, action):
        """One 0.02 s control step; an invalid action raises ValueError and changes nothing."""
        if self._ended:
            raise error.ResetNeeded("call reset() first: the episode has not begun or has ended")
        timestep = self._env.step(action)
        terminated = timestep.last() and timestep.discount == 0
        truncated = timestep.last() and not terminated
        self._ended = timestep.last()
        return self._observation(timestep), float(timestep.reward), terminated, truncated, {}

    def render(self):
        """A (height, width, 3) uint8 frame for render_mode "rgb_array", else None."""
        if self.render_mode is None:
            return None
        return self._env.physics.render(self._height, self._width, camera_id=self._camera_id)

    def close(self):
        self._env.physics.free()


class TabularEnv(gymnasium.Env):
    """A tabular task of `tasks.howard` as a Gymnasium environment.

    Observations are state indices and actions action indices; `info["action_mask"]`
    marks the actions available in the new state. An unavailable action raises
    ValueError naming the available ones and leaves the state and the episode as
    they were, as `tasks.tabular.TabularMDP` does.

    Args:
      task: "taxicab" or "two_state".
    """

    metadata = {"render_modes": []}

    def __init__(self, task="taxicab"):
        self._task = task
        self._env = tasks.load("howard", task, task_kwargs={"random": self.np_random})
        self.observation_space = spaces.Discrete(self._env.num_states)
        self.action_space = spaces.Discrete(self._env.num_actions)
        self._started = False

    @property
    def dm_env(self):
        """The `tasks.tabular.TabularMDP` underneath (its transitions, rewards, names)."""
        return self._env

    def action_masks(self):
        """The actions available in the current state, as booleans: the method
        sb3-contrib's MaskablePPO asks for."""
        return self._env.available[self._env.state]

    def _info(self):
        return {"action_mask": self.action_masks().astype(np.int8)}

    def reset(self, *, seed=None, options=None):
        _check_options(options)
        if seed is not None:
            checks.check_count("seed", seed, 0)
        super().reset(seed=seed)
        if seed is not None:        # the MDP draws from the newly seeded np_random
            self._env = tasks.load("howard", self._task, task_kwargs={"random": self.np_random})
        self._started = True
        return int(self._env.reset().observation["state"]), self._info()

    def step(self, action):
        """One transition; never terminated or truncated (the MDP is continuing)."""
        if not self._started:
            raise error.ResetNeeded("call reset() before step()")
        timestep = self._env.step(action)
        return int(timestep.observation["state"]), float(timestep.reward), False, False, self._info()
