"""The cart-pole dm_control tasks: specs, actions, episodes, rewards, options."""

import inspect
import math
import os
import subprocess
import sys
import textwrap

from absl.testing import absltest
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_env import specs, test_utils
import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest
import shimmy

import tasks
from tasks.cartpole import get_model_and_assets

DEG = math.pi / 180
TASK_NAMES = ("balance", "balance_continuous", "goal")


def _state(physics):
    return (physics.data.qpos.copy(), physics.data.qvel.copy(), physics.data.time)


def _run_until_last(env, action, limit=1000):
    steps = [env.reset()]
    while not steps[-1].last():
        steps.append(env.step(action))
        assert len(steps) < limit
    return steps


class _EnvironmentContract(test_utils.EnvironmentTestMixin):
    """dm_env's contract, with actions that end episodes by failure."""

    task_name = None

    def make_object_under_test(self):
        return tasks.load("cartpole", self.task_name, task_kwargs={"random": 0})

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(150):
            yield rng.choice([0, 0, 1, 2])      # biased pushes fail within a second

    def test_action_sequence_reaches_failure(self):
        self.reset_environment()
        lasts = [self.step_environment(action) for action in self.make_action_sequence()]
        lasts = [step for step in lasts if step.last()]
        self.assertGreater(len(lasts), 1)
        for step in lasts:
            self.assertEqual(step.discount, 0.0)
            self.assertEqual(step.reward, -1.0)


class BalanceContractTest(_EnvironmentContract, absltest.TestCase):
    task_name = "balance"


class BalanceContinuousContractTest(_EnvironmentContract, absltest.TestCase):
    task_name = "balance_continuous"


class GoalContractTest(_EnvironmentContract, absltest.TestCase):
    task_name = "goal"


@pytest.mark.parametrize("task_name", TASK_NAMES)
def test_specs(task_name):
    env = tasks.load("cartpole", task_name)
    assert env.action_spec() == specs.DiscreteArray(3, name="action")
    observation_spec = env.observation_spec()
    assert list(observation_spec) == ["state", "cart_position"]
    assert observation_spec["state"].shape == (3,)
    assert observation_spec["cart_position"].shape == ()
    assert all(spec.dtype == np.float64 for spec in observation_spec.values())
    assert env.control_timestep() == pytest.approx(0.02)


def test_suite_lists_the_three_tasks():
    assert ({name for domain, name in tasks.ALL_TASKS if domain == "cartpole"}
            == {*TASK_NAMES, "barto"})


def test_episode_starts_near_upright_from_the_tasks_random():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 7})
    twin = tasks.load("cartpole", "balance", task_kwargs={"random": np.random.RandomState(7)})
    other = tasks.load("cartpole", "balance", task_kwargs={"random": 8})
    angles = []
    for _ in range(50):
        first, twin_first, other_first = env.reset(), twin.reset(), other.reset()
        state = first.observation["state"]
        assert abs(state[0]) <= 0.1 * DEG
        assert state[1] == state[2] == first.observation["cart_position"] == 0.0
        np.testing.assert_array_equal(state, twin_first.observation["state"])
        angles.append((state[0], other_first.observation["state"][0]))
    angles = np.array(angles)
    assert len(set(angles[:, 0])) == 50 and not np.array_equal(angles[:, 0], angles[:, 1])


@pytest.mark.parametrize("action, sign", [(0, 1.0), (1, -1.0), (2, 0.0)])
def test_actions_hold_bang_bang_forces(action, sign):
    for force in (20.0, 5.0):
        env = tasks.load("cartpole", "balance", task_kwargs={"random": 0, "force": force})
        env.reset()
        step = env.step(action)
        assert env.physics.data.ctrl[0] == sign * force
        # cart and pole start at rest: ẋ ≈ F T / (M + m (1 - 3/4)) to first order
        x_dot = step.observation["state"][2]
        np.testing.assert_allclose(x_dot, sign * force * 0.02 / (1.0 + 0.1 / 4), rtol=0.02,
                                   atol=1e-5)


@pytest.mark.parametrize("action", [3, -1, 0.5, np.nan, np.array([0]), np.array([[1]]),
                                    "1", None, True])
def test_invalid_actions_raise_before_the_physics_moves(action):
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    env.reset()
    env.step(0)
    before = _state(env.physics)
    with pytest.raises(ValueError, match="actions must"):
        env.step(action)
    after = _state(env.physics)
    np.testing.assert_array_equal(before[0], after[0])
    np.testing.assert_array_equal(before[1], after[1])
    assert before[2] == after[2]


def test_integral_float_and_numpy_actions_are_accepted():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    env.reset()
    for action in (np.int64(0), 1.0, np.float32(2), np.array(1, np.uint8)):
        assert env.step(action).mid()


@pytest.mark.parametrize("failure_angle", [12.0, 6.0])
def test_balance_fails_at_the_failure_angle(failure_angle):
    env = tasks.load("cartpole", "balance",
                     task_kwargs={"random": 0, "failure_angle_degrees": failure_angle})
    steps = _run_until_last(env, action=1)
    angles = np.array([abs(step.observation["state"][0]) for step in steps])
    assert (angles[:-1] < failure_angle * DEG).all() and angles[-1] >= failure_angle * DEG
    assert [step.reward for step in steps[1:-1]] == [0.0] * (len(steps) - 2)
    assert steps[-1].reward == -1.0 and steps[-1].discount == 0.0
    assert all(step.discount == 1.0 for step in steps[1:-1])


def test_balance_continuous_reward_is_proportional_to_the_angle():
    env = tasks.load("cartpole", "balance_continuous", task_kwargs={"random": 0})
    steps = _run_until_last(env, action=0)
    for step in steps[1:-1]:
        assert step.reward == pytest.approx(-abs(step.observation["state"][0]) / (12 * DEG))
        assert -1.0 < step.reward <= 0.0
    assert steps[-1].reward == -1.0 and steps[-1].discount == 0.0


def test_goal_rewards_each_step_and_reaching_the_goal():
    env = tasks.load("cartpole", "goal", task_kwargs={"random": 0})
    env.reset()
    assert env.step(2).reward == -0.001
    for cart_position, ends in ((1.05, True), (1.2, False)):
        env.reset()
        env.physics.data.qpos[:] = cart_position, 0.0
        step = env.step(2)
        if ends:
            assert step.last() and step.reward == 10.0 and step.discount == 0.0
        else:
            assert step.mid() and step.reward == -0.001


def test_time_limit_truncates_with_discount_one():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0, "time_limit": 0.1})
    steps = _run_until_last(env, action=2)
    assert len(steps) == 6      # FIRST and five 0.02 s steps
    assert steps[-1].discount == 1.0 and steps[-1].reward == 0.0
    assert abs(steps[-1].observation["state"][0]) < 12 * DEG


@pytest.mark.parametrize("task_name", TASK_NAMES)
def test_defaults_are_the_chapters(task_name):
    parameters = inspect.signature(getattr(tasks.cartpole, task_name)).parameters
    defaults = {name: parameter.default for name, parameter in parameters.items()}
    assert defaults == {"time_limit": 600.0, "random": None, "failure_angle_degrees": 12.0,
                        "track_limit": None, "force": 20.0, "num_actions": 3,
                        "environment_kwargs": None}


def test_track_limit_fails_at_barto_track_end():
    kwargs = {"random": 0, "failure_angle_degrees": 90.0}
    unbounded = _run_until_last(tasks.load("cartpole", "balance", task_kwargs=kwargs), 0)
    bounded = _run_until_last(
        tasks.load("cartpole", "balance", task_kwargs={**kwargs, "track_limit": 0.5}), 0)
    assert len(bounded) < len(unbounded)
    assert bounded[-1].observation["cart_position"] >= 0.5
    assert abs(bounded[-1].observation["state"][0]) < 90 * DEG
    assert bounded[-1].reward == -1.0 and bounded[-1].discount == 0.0


def _blend(colours, material, weight):
    return (weight * colours[material + "_highlight"]
            + (1 - weight) * colours[material + "_default"])


@pytest.mark.parametrize("track_limit", [None, 0.1])     # 0.1 m: x fails first
def test_visualize_reward_colours_the_cart_and_pole_by_the_margin_to_failure(track_limit):
    env = tasks.load("cartpole", "balance", visualize_reward=True,
                     task_kwargs={"random": 0, "track_limit": track_limit})
    assert env.task.visualize_reward is True
    colours = env.physics.named.model.mat_rgba
    reds, margins = [], []
    step = env.reset()
    while True:
        # the margin from the state, independently of tasks.cartpole_logic
        x, theta = env.physics.cart_position(), env.physics.pole_angle()
        closeness = abs(theta) / (12 * DEG)
        if track_limit is not None:
            closeness = max(closeness, abs(x) / track_limit)
        margin = 0.0 if step.last() else 1 - closeness
        for material in ("self", "effector"):
            np.testing.assert_allclose(colours[material], _blend(colours, material, margin),
                                       atol=1e-6)
        np.testing.assert_array_equal(colours["target"], colours["target_default"])
        reds.append(colours["self"][0])
        margins.append(margin)
        if step.last():
            break
        step = env.step(0)
    # from nearly the highlight (green) upright to the default colour at failure
    assert margins[0] > 0.99 and margins[-1] == 0.0 and len(reds) > 5
    assert reds[0] < 0.01 and reds[-1] == colours["self_default"][0]
    assert (np.diff(reds) >= -1e-6).all()           # reddens as the pole falls


def test_visualize_reward_shows_the_goal_on_the_pad():
    env = tasks.load("cartpole", "goal", task_kwargs={"random": 0}, visualize_reward=True)
    env.reset()
    colours = env.physics.named.model.mat_rgba
    np.testing.assert_array_equal(colours["target"], colours["target_default"])
    env.physics.data.qpos[:] = 1.0, 0.0                 # at the goal, upright
    assert env.step(2).reward == 10.0
    for material in ("self", "effector", "target"):
        np.testing.assert_array_equal(colours[material], colours[material + "_highlight"])


def test_colours_stay_the_models_without_visualize_reward():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    assert env.task.visualize_reward is False
    model_colours = env.physics.named.model.mat_rgba.copy()
    _run_until_last(env, action=0)
    np.testing.assert_array_equal(env.physics.named.model.mat_rgba, model_colours)


@pytest.mark.parametrize("domain, task, value, error", [
    ("cartpole", "balance", 1, TypeError), ("cartpole", "balance", "yes", TypeError),
    ("cartpole", "balance", None, TypeError), ("howard", "taxicab", True, ValueError)])
def test_visualize_reward_is_validated(domain, task, value, error):
    with pytest.raises(error, match="visualize_reward"):
        tasks.load(domain, task, visualize_reward=value)
    assert tasks.load("howard", "taxicab", visualize_reward=False).reset().first()


def test_physics_accessors():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    env.reset()
    step = env.step(0)
    physics = env.physics
    np.testing.assert_array_equal(
        step.observation["state"],
        [physics.pole_angle(), physics.pole_angular_velocity(), physics.cart_velocity()])
    assert step.observation["cart_position"] == physics.cart_position()
    assert physics.cart_velocity() > 0 and physics.pole_angle() < 0      # pushed toward +x


def test_divergent_physics_ends_the_episode_as_a_failure():
    # a plain dm_control Physics raises on this force, MuJoCo's bad-control warning
    plain = dm_mujoco.Physics.from_xml_string(*get_model_and_assets())
    plain.data.ctrl[0] = 1e12
    with pytest.raises(control.PhysicsError):
        plain.step(2)

    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0, "force": 1e12})
    env.reset()
    assert env.step(2).mid() and not env.physics.diverged()
    before = _state(env.physics)
    step = env.step(0)
    assert step.last() and step.discount == 0.0 and step.reward == -1.0
    assert env.physics.diverged()
    np.testing.assert_array_equal(env.physics.data.qpos, before[0])    # the last valid state
    np.testing.assert_array_equal(step.observation["state"][0], before[0][1])
    assert env.step(2).first() and not env.physics.diverged()


def test_divergent_velocity_ends_the_episode_as_a_failure():
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    env.reset()
    env.physics.data.qvel[1] = 1e11          # beyond MuJoCo's bound: it would reset
    step = env.step(2)
    assert step.last() and step.discount == 0.0 and step.reward == -1.0
    assert step.observation["state"][1] == 1e11


@pytest.mark.parametrize("kwargs, error, match", [
    ({"time_limit": -1}, ValueError, "time_limit"),
    ({"time_limit": True}, TypeError, "time_limit"),
    ({"time_limit": "600"}, TypeError, "time_limit"),
    ({"failure_angle_degrees": 0}, ValueError, "failure_angle_degrees"),
    ({"failure_angle_degrees": "12"}, TypeError, "failure_angle_degrees"),
    ({"track_limit": 0}, ValueError, "track_limit"),
    ({"track_limit": math.nan}, ValueError, "track_limit"),
    ({"force": -20}, ValueError, "force"),
    ({"force": math.nan}, ValueError, "force"),
    ({"force": True}, TypeError, "force"),
    ({"random": "seed"}, TypeError, "random"),
    ({"random": 0.5}, TypeError, "random"),
    ({"random": -1}, ValueError, "random"),
    ({"random": 2**32}, ValueError, "random"),
    ({"environment_kwargs": ["control_timestep", 0.02]}, TypeError, "environment_kwargs"),
    ({"environment_kwargs": {"control_timestep": 0.03}}, ValueError, "multiple"),
    ({"environment_kwargs": {"control_timestep": True}}, TypeError, "control_timestep"),
    ({"environment_kwargs": {"control_timestep": math.nan}}, ValueError, "control_timestep"),
    ({"environment_kwargs": {"control_timestep": -0.02}}, ValueError, "control_timestep"),
    ({"environment_kwargs": {"n_sub_steps": -1}}, ValueError, "n_sub_steps"),
    ({"environment_kwargs": {"n_sub_steps": 1.5}}, TypeError, "n_sub_steps"),
    ({"swing_up": True}, TypeError, "swing_up"),
])
def test_task_kwargs_are_validated(kwargs, error, match):
    environment_kwargs = kwargs.pop("environment_kwargs", None)
    with pytest.raises(error, match=match):
        tasks.load("cartpole", "balance", task_kwargs=kwargs,
                   environment_kwargs=environment_kwargs)


def test_environment_kwargs_set_the_control_period():
    env = tasks.load("cartpole", "balance", environment_kwargs={"n_sub_steps": 4})
    assert env.control_timestep() == pytest.approx(0.08)
    env = tasks.load("cartpole", "balance", environment_kwargs={"flat_observation": True})
    assert env.control_timestep() == pytest.approx(0.02)
    assert env.reset().observation["observations"].shape == (4,)


def test_same_seed_same_episodes():
    def rollout(seed):
        env = tasks.load("cartpole", "balance_continuous", task_kwargs={"random": seed})
        rng = np.random.default_rng(0)
        steps = [env.reset()] + [env.step(rng.integers(3)) for _ in range(200)]
        return [(s.step_type, s.reward, *s.observation["state"]) for s in steps]

    assert rollout(4) == rollout(4)
    assert rollout(4) != rollout(5)


@pytest.mark.filterwarnings("ignore:.*Box observation space m.* value is .*infinity")
@pytest.mark.parametrize("task_name", TASK_NAMES)
def test_gymnasium_through_shimmy(task_name):
    env = shimmy.DmControlCompatibilityV0(
        tasks.load("cartpole", task_name, task_kwargs={"random": 0, "time_limit": 1.0}))
    # What users rely on: three integer actions 0, 1, 2 (gymnasium 1.4 made the dtype part
    # of Discrete's equality, and shimmy builds the space with the spec's int32).
    space = env.action_space
    assert isinstance(space, gymnasium.spaces.Discrete)
    assert (space.n, space.start) == (3, 0)
    assert np.issubdtype(space.dtype, np.integer)
    assert all(space.contains(a) for a in (0, 1, 2)) and not space.contains(3)
    assert env.observation_space["state"].shape == (3,)
    assert env.observation_space["cart_position"].shape == ()
    check_env(env, skip_render_check=True)

    observation, _ = env.reset(seed=1)
    assert observation in env.observation_space
    terminated = truncated = False
    while not (terminated or truncated):
        observation, reward, terminated, truncated, info = env.step(0)
    assert terminated and reward == -1.0 and info["timestep.discount"] == 0.0
    observation, _ = env.reset(seed=1)
    for _ in range(50):                  # 1 s of balancing: truncated
        theta, theta_dot, _ = observation["state"]
        action = 0 if theta + 0.3 * theta_dot > 0 else 1
        observation, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert truncated and not terminated


def test_tracking_camera_follows_the_cart_and_renders_640x480():
    """Renders in a fresh interpreter: the GL backend is chosen at import."""
    script = textwrap.dedent("""
        import numpy as np, tasks
        env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
        env.reset()
        physics = env.physics
        cart, floor, front, back = (physics.model.geom(name).id
                                    for name in ("cart", "floor", "rail_front", "rail_back"))
        # beyond the far plane (100 m) from x = 0, and as far as a balanced cart
        # gets in 600 s
        for x in (0.0, 50.0, -300.0, 4e5 + 0.37):
            physics.data.qpos[0] = x
            physics.forward()
            np.testing.assert_allclose(physics.named.data.cam_xpos["tracking", "x"], x)
            geoms = []                                              # the caller's callback runs
            ids = physics.render(480, 640, camera_id="tracking", segmentation=True,
                                 scene_callback=lambda physics, scene: geoms.append(scene.ngeom))
            ids = ids[..., 0]
            assert ids.shape == (480, 640) and geoms == [physics.model.ngeom], geoms
            rows, cols = np.nonzero(ids == cart)
            assert 200 < cols.mean() < 440 and rows.size > 1000, (x, rows.size)
            assert (ids[240:] == floor).mean() > 0.9, x             # the floor below
            for rail in (front, back):                              # rails edge to edge
                cols = np.nonzero(ids == rail)[1]
                assert cols.min() == 0 and cols.max() == 639, (x, rail)
    """)
    environment = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-c", script], env=environment,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr[-2000:]
