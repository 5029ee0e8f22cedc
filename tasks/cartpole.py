"""The Barto-Sutton-Anderson (1983) cart-pole as dm_control tasks with bang-bang control.

    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})

Actions are `DiscreteArray(3)`: 0 = +F (the chapter's "impulse left"), 1 = -F
("impulse right"), 2 = no force, with F = 20 N held for the 0.02 s control
period. Observations are `state` = (θ, θ̇, ẋ), the chapter's state vector, and
`cart_position` = x. Trials start with θ uniform in ±0.1° and the rest at zero
and fail at |θ| ≥ 12°; rewards and constants are in `tasks.cartpole_logic`,
whose functions this module and the batched simulator share.

Every factory takes `time_limit` (s), `random` (a seed or a RandomState),
`failure_angle_degrees`, `track_limit` (m, None for an unbounded track; Barto's
is 2.4), `force` (N) and `num_actions` (3, or 2 without "no force") as task_kwargs, and `environment_kwargs` for
`dm_control.rl.control.Environment` (control_timestep defaults to 0.02 s).
Divergent physics ends the episode as a failure instead of raising.

With `visualize_reward` (`tasks.load(..., visualize_reward=True)`), the cart and
pole are coloured by `tasks.cartpole_logic.failure_margin` m ∈ [0, 1], blended
linearly from their default colours at failure (m = 0) to the highlight (green)
upright at the centre (m = 1), and the goal pad turns green on the step that
reaches the goal. dm_control's own colouring shows the reward clipped to [0, 1],
which for these rewards (≤ 0 but the goal's) never changes.
"""

import copy
import functools
import importlib.resources
import operator

from dm_control import mujoco
import mujoco as mj
from dm_control.mujoco import wrapper
from dm_control.mujoco.wrapper.mjbindings import enums
from dm_control.rl import control
from dm_control.utils import containers
from dm_env import specs
import numpy as np

from tasks import cartpole_logic as logic
from tasks import checks
from tasks import gl

SUITE = containers.TaggedTasks()
_RK4 = mj.mjtIntegrator.mjINT_RK4.value
_mj_step, _mj_step1 = mj.mj_step, mj.mj_step1


@functools.cache
def _model_xml():
    return (importlib.resources.files("tasks.models") / "cartpole.xml").read_text()


def get_model_and_assets():
    """Returns the model's MJCF string and its (empty) dict of assets."""
    return _model_xml(), {}


@functools.cache
def _compiled():
    return mj.MjModel.from_xml_string(*get_model_and_assets())


def compiled_model():
    """A `mujoco.MjModel` of the cart-pole, the caller's own: a copy of the MJCF compiled
    once per process (compiling takes about 85 ms, a copy about 3 ms; the copy is the
    same model, bit for bit, and changing it changes no other)."""
    return copy.copy(_compiled())


def new_physics():
    """A `Physics` of the cart-pole on its own `compiled_model()`."""
    return Physics.from_model(wrapper.MjModel(compiled_model()))


@SUITE.add("chapter")
def balance(time_limit=logic.TIME_LIMIT, random=None,
            failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
            force=logic.FORCE, num_actions=logic.NUM_ACTIONS, environment_kwargs=None):
    """Balancing with failure-only reinforcement: 0 each step, -1 on failure."""
    return _environment("balance", time_limit, random, failure_angle_degrees,
                        track_limit, force, num_actions, environment_kwargs)


@SUITE.add("barto")
def barto(time_limit=logic.BARTO_TIME_LIMIT, random=None,
          failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES,
          track_limit=logic.BARTO_TRACK_LIMIT, force=logic.BARTO_FORCE,
          num_actions=2, environment_kwargs=None):
    """Barto et al.'s (1983) task: `balance` on a ±2.4 m track with two actions,
    ±10 N, for 2000 s (the reference program's balance, 100,000 steps)."""
    return _environment("balance", time_limit, random, failure_angle_degrees,
                        track_limit, force, num_actions, environment_kwargs)


@SUITE.add("chapter")
def balance_continuous(time_limit=logic.TIME_LIMIT, random=None,
                       failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES,
                       track_limit=None, force=logic.FORCE,
                       num_actions=logic.NUM_ACTIONS, environment_kwargs=None):
    """Balancing with reinforcement -|θ|/θ_fail each step and -1 on failure."""
    return _environment("balance_continuous", time_limit, random, failure_angle_degrees,
                        track_limit, force, num_actions, environment_kwargs)


@SUITE.add("chapter")
def goal(time_limit=logic.TIME_LIMIT, random=None,
         failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None,
         force=logic.FORCE, num_actions=logic.NUM_ACTIONS, environment_kwargs=None):
    """Reaching x = 1 m balanced and slow: -0.001 each step, +10 at the goal, -1 on failure."""
    return _environment("goal", time_limit, random, failure_angle_degrees,
                        track_limit, force, num_actions, environment_kwargs)


def _environment_kwargs(environment_kwargs):
    """`environment_kwargs` with control_timestep 0.02 s unless the timing is given."""
    if environment_kwargs is None:
        environment_kwargs = {}
    if not isinstance(environment_kwargs, dict):
        raise TypeError(f"environment_kwargs must be a dict or None, got {environment_kwargs!r}")
    environment_kwargs = dict(environment_kwargs)
    # dm_control checks that control_timestep is a multiple of the physics'
    # timestep, but takes a bool, a NaN or a negative n_sub_steps
    if "control_timestep" in environment_kwargs:
        environment_kwargs["control_timestep"] = checks.positive_number(
            "control_timestep", environment_kwargs["control_timestep"])
    if "n_sub_steps" in environment_kwargs:
        environment_kwargs["n_sub_steps"] = checks.check_count(
            "n_sub_steps", environment_kwargs["n_sub_steps"], 1)
    if "control_timestep" not in environment_kwargs and "n_sub_steps" not in environment_kwargs:
        environment_kwargs["control_timestep"] = logic.CONTROL_TIMESTEP
    return environment_kwargs


def _environment(task, time_limit, random, failure_angle_degrees, track_limit, force,
                 num_actions, environment_kwargs):
    config = logic.TaskConfig(task=task, time_limit=time_limit,
                              failure_angle_degrees=failure_angle_degrees,
                              track_limit=track_limit, force=force, num_actions=num_actions)
    environment_kwargs = _environment_kwargs(environment_kwargs)
    physics = new_physics()
    return control.Environment(physics, CartPoleTask(config, random=random),
                               time_limit=config.time_limit, **environment_kwargs)


class Physics(mujoco.Physics):
    """The cart-pole's physics, with accessors named after the problem.

    A step whose state diverges (dm_control's `PhysicsError`) does not raise: the
    state before it is restored and `diverged()` is true until the next reset.
    """

    _diverged = False
    _raw = None             # (the data it was taken from, MjModel, MjData, MjOption)

    def pole_angle(self):
        """θ in radians, 0 upright, positive toward +x."""
        return self.data.qpos[1]

    def pole_angular_velocity(self):
        """θ̇ in rad/s."""
        return self.data.qvel[1]

    def cart_position(self):
        """x in metres."""
        return self.data.qpos[0]

    def cart_velocity(self):
        """ẋ in m/s."""
        return self.data.qvel[0]

    def diverged(self):
        """Whether a step of this episode diverged."""
        return self._diverged

    def step(self, nstep=1):
        """dm_control's step; one that raises MuJoCo's warnings is undone instead.

        For an RK4 model stepped as dm_control's environments do (`legacy_step`:
        mj_step, then mj_step1) with warnings raising, the same MuJoCo calls are
        made here, with dm_control's check (a warning counter that grew) inlined:
        the same states, for about a third of the environment step's time
        (`scripts/benchmarks/cartpole.py`).
        """
        raw = self._raw
        if raw is None or raw[0] is not self._data:     # new, or reloaded
            model = self._data.model.ptr
            raw = self._raw = (self._data, model, self._data.ptr, model.opt)
        _, model, data, options = raw
        qpos, qvel, time = data.qpos.copy(), data.qvel.copy(), data.time
        if not (self.legacy_step and self._warnings_cause_exception
                and options.integrator == _RK4):
            try:
                super().step(nstep)
            except control.PhysicsError:
                self._undo(qpos, qvel, time)
            return
        before = self._warnings.tolist()
        _mj_step(model, data, nstep)
        _mj_step1(model, data)
        if any(map(operator.gt, self._warnings.tolist(), before)):   # a PhysicsError
            self._undo(qpos, qvel, time)

    def _undo(self, qpos, qvel, time):
        self.data.qpos[:], self.data.qvel[:], self.data.time = qpos, qvel, time
        self._diverged = True

    def reset(self, keyframe_id=None):
        self._diverged = False
        super().reset(keyframe_id)

    def render(self, *args, scene_callback=None, **kwargs):
        """dm_control's `render`, with the infinite floor drawn around the camera,
        and shadows only on a GPU (`render_flag_overrides={"shadow": True}` forces them).

        MuJoCo centres an infinite plane on the camera of the scene's previous
        frame; dm_control draws each frame in a new scene, whose floor would
        end 100 m (the far plane) from x = 0. This moves it, as MuJoCo would,
        by whole texture periods, so that the checkers stay put. A shadow costs
        a whole extra pass on a software rasteriser (see `tasks.rendering`).
        """
        gl.require()

        def callback(physics, scene):
            _centre_floor(physics, scene)
            scene.flags[enums.mjtRndFlag.mjRND_SHADOW] = not gl.software(physics)
            if scene_callback is not None:
                scene_callback(physics, scene)

        return super().render(*args, scene_callback=callback, **kwargs)


def _centre_floor(physics, scene):
    """Puts the floor's scene geom under the scene's camera, as MuJoCo's
    `mjv_updateScene` does with the camera of the previous frame."""
    floor = physics.model.geom("floor")
    origin = physics.data.geom_xpos[floor.id, :2]
    head = (scene.camera[0].pos[:2] + scene.camera[1].pos[:2]) / 2
    # MuJoCo's increment for a textured infinite plane: 4 / texrepeat
    period = 4 / physics.model.mat_texrepeat[floor.matid[0]]
    for geom in scene.geoms[:scene.ngeom]:
        if geom.objtype == enums.mjtObj.mjOBJ_GEOM and geom.objid == floor.id:
            geom.pos[:2] = origin + period * np.round((head - origin) / period)


class CartPoleTask(control.Task):
    """A cart-pole task: bang-bang actions, the chapter's state, `config`'s reward.

    It implements `dm_control.rl.control.Task` itself, with the `random` and
    `visualize_reward` that `dm_control.suite.base.Task` adds, rather than subclass
    that: importing `dm_control.suite` loads every suite domain (and SciPy), 0.6 s of
    CPU on every start of a process that only wants the cart-pole.
    """

    def __init__(self, config, random=None):
        """Initializes the task.

        Args:
          config: a `tasks.cartpole_logic.TaskConfig`.
          random: None, an integer seed or a `numpy.random.RandomState`; every
            random draw of the task comes from it.
        """
        if not isinstance(config, logic.TaskConfig):
            raise TypeError(f"config must be a tasks.cartpole_logic.TaskConfig, got {config!r}")
        self.config = config
        self._random = logic.random_state(random)
        self._visualize_reward = False
        self._reward, self._ended = 0.0, False

    @property
    def random(self):
        """The task's `numpy.random.RandomState`: every random draw comes from it."""
        return self._random

    @property
    def visualize_reward(self):
        """Whether the cart, pole and goal pad colours show the failure margin."""
        return self._visualize_reward

    @visualize_reward.setter
    def visualize_reward(self, value):
        if not isinstance(value, bool):
            raise ValueError(f"visualize_reward must be a bool, got {value!r}")
        self._visualize_reward = value

    def action_spec(self, physics):
        """`DiscreteArray(3)`: 0 = +F, 1 = -F, 2 = no force (`DiscreteArray(2)`
        without it)."""
        return specs.DiscreteArray(self.config.num_actions, name="action")

    def initialize_episode(self, physics):
        """θ uniform in ±0.1° from `self.random`; x, ẋ and θ̇ zero."""
        physics.data.qpos[1] = logic.initial_angle(self.random)
        self.after_step(physics)        # the start's reward and ending, as suite tasks do
        if self.visualize_reward:
            _set_margin_colors(physics, self.config, reached_goal=False)

    def before_step(self, action, physics):
        """Holds the action's force on the cart; an invalid action raises ValueError."""
        physics.data.ctrl[0] = logic.forces(action, self.config.force,
                                            num_actions=self.config.num_actions)

    def after_step(self, physics):
        reward, ended = logic.outcome(self.config, physics.data.qpos, physics.data.qvel,
                                      physics.diverged())
        self._reward, self._ended = float(reward), bool(ended)
        if self.visualize_reward:       # instead of dm_control suite's clipped-reward colours
            _set_margin_colors(physics, self.config,
                               reached_goal=self._reward == logic.GOAL_REWARD)

    def get_observation(self, physics):
        return logic.observation(physics.data.qpos, physics.data.qvel)

    def get_reward(self, physics):
        return self._reward

    def get_termination(self, physics):
        return 0.0 if self._ended else None


def _set_margin_colors(physics, config, reached_goal):
    """Blends the cart ("self") and pole ("effector") materials from `_default` to
    `_highlight` by the failure margin, and the goal pad ("target") by whether the
    goal was reached: the materials dm_control's reward colouring uses."""
    colors = physics.named.model.mat_rgba
    margin = float(logic.failure_margin(config, physics.data.qpos))
    if physics.diverged():
        margin = 0.0
    for material, blend in (("self", margin), ("effector", margin),
                            ("target", float(reached_goal))):
        colors[material] = (blend * colors[material + "_highlight"]
                            + (1.0 - blend) * colors[material + "_default"])
