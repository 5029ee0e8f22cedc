"""The published equations of motion and the 1983 explicit Euler step, against MuJoCo
and against pole.c's arithmetic; Barto's task and the Euler batch."""

import math

import mujoco
import numpy as np
import pytest

import tasks
from tasks import cartpole_equations as equations
from tasks import cartpole_logic as logic
from tasks.cartpole import get_model_and_assets
from tasks.cartpole_batch import CartPoleBatch


def _pole_c_step(x, x_dot, theta, theta_dot, force):
    """Sutton & Anderson's cart_pole() (frictionless), transcribed."""
    total, polemass_length, length = 1.1, 0.05, 0.5
    cos, sin = math.cos(theta), math.sin(theta)
    temp = (force + polemass_length * theta_dot * theta_dot * sin) / total
    theta_acc = (9.8 * sin - cos * temp) / (length * (4 / 3 - 0.1 * cos * cos / total))
    x_acc = temp - polemass_length * theta_acc * cos / total
    return (x + 0.02 * x_dot, x_dot + 0.02 * x_acc, theta + 0.02 * theta_dot,
            theta_dot + 0.02 * theta_acc)


def test_accelerations_match_mujoco_while_the_cart_slides():
    """q̈ of the equations equals MuJoCo's at random states (|ẋ| ≥ 0.5 m/s, so the
    dry friction is -μc sgn ẋ), friction on and off."""
    rng = np.random.default_rng(0)
    for friction in (True, False):
        model = mujoco.MjModel.from_xml_string(*get_model_and_assets())
        if not friction:
            model.dof_frictionloss[:] = 0
            model.dof_damping[:] = 0
        data = mujoco.MjData(model)
        for _ in range(50):
            qpos = np.array([rng.uniform(-2, 2), rng.uniform(-1.5, 1.5)])
            qvel = np.array([rng.uniform(0.5, 3) * rng.choice([-1, 1]), rng.uniform(-4, 4)])
            force = rng.choice([10.0, -10.0, 0.0])
            data.qpos[:], data.qvel[:], data.ctrl[0] = qpos, qvel, force
            mujoco.mj_forward(model, data)
            frictions = {} if friction else {"cart_friction": 0.0, "pole_friction": 0.0}
            expected = equations.accelerations(qpos, qvel, force, **frictions)
            np.testing.assert_allclose(data.qacc, expected, rtol=1e-6, atol=1e-6)


def test_euler_step_is_pole_c_without_friction():
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, x_dot, theta, theta_dot = rng.uniform(-1, 1, 4)
        force = rng.choice([10.0, -10.0])
        qpos, qvel = equations.euler_step([x, theta], [x_dot, theta_dot], force, 0.02,
                                          cart_friction=0.0, pole_friction=0.0)
        expected = _pole_c_step(x, x_dot, theta, theta_dot, force)
        np.testing.assert_allclose([qpos[0], qvel[0], qpos[1], qvel[1]], expected,
                                   rtol=1e-12, atol=1e-15)


def test_euler_step_from_rest_by_hand():
    """From rest at θ = 0.1 rad, pushed +10 N: positions keep their old rates
    (explicit, not MuJoCo's semi-implicit Euler), rates gain τ q̈."""
    qpos, qvel = equations.euler_step([0.0, 0.1], [0.0, 0.0], 10.0, 0.02)
    acc = equations.accelerations([0.0, 0.1], [0.0, 0.0], 10.0)
    np.testing.assert_array_equal(qpos, [0.0, 0.1])
    np.testing.assert_allclose(qvel, 0.02 * acc, rtol=1e-15)
    # θ̈ = (g sin θ - cos θ (F - μc·0)/(M+m)) / (l (4/3 - m cos²θ/(M+m))), ẋ = 0 so sgn ẋ = 0
    cos, sin = math.cos(0.1), math.sin(0.1)
    theta_acc = (9.8 * sin - cos * 10 / 1.1) / (0.5 * (4 / 3 - 0.1 * cos**2 / 1.1))
    assert acc[1] == pytest.approx(theta_acc, rel=1e-12)


def test_euler_batch_steps_by_euler_and_keeps_the_task_logic():
    sim = CartPoleBatch("balance", 3, random=4, integrator="euler", force=10.0,
                        num_actions=2, track_limit=2.4)
    first = sim.reset()
    qpos = np.stack([first.observation["cart_position"], first.observation["state"][:, 0]], -1)
    qvel = np.stack([first.observation["state"][:, 2], first.observation["state"][:, 1]], -1)
    actions = np.array([0, 1, 0])
    for _ in range(5):
        step = sim.step(actions)
        qpos, qvel = equations.euler_step(qpos, qvel, np.array([10.0, -10.0, 10.0]), 0.02)
        np.testing.assert_array_equal(step.observation["cart_position"], qpos[:, 0])
        np.testing.assert_array_equal(step.observation["state"],
                                      np.stack([qpos[:, 1], qvel[:, 1], qvel[:, 0]], -1))
    # same seeds, same initial angles as the RK4 batch; the integrations then differ
    rk4 = CartPoleBatch("balance", 3, random=4, force=10.0, num_actions=2, track_limit=2.4)
    np.testing.assert_array_equal(rk4.reset().observation["state"], first.observation["state"])
    assert not np.array_equal(rk4.step(actions).observation["state"],
                              CartPoleBatch("balance", 3, random=4, integrator="euler")
                              .step(actions).observation["state"])
    while not step.last().all():          # constant pushes fail every member
        step = sim.step(actions)
        assert not step.truncated.any()
    assert step.failed.all() and (step.discount == 0).all()


def test_two_actions_and_the_integrator_are_checked():
    sim = CartPoleBatch("balance", 2, random=0, num_actions=2)
    with pytest.raises(ValueError, match=r"actions must be integers in \[0, 2\)"):
        sim.step(np.array([0, 2]))
    with pytest.raises(ValueError, match="integrator"):
        CartPoleBatch("balance", 2, integrator="rk45")
    with pytest.raises(ValueError, match="num_actions"):
        logic.TaskConfig(num_actions=4)
    with pytest.raises(TypeError, match="num_actions"):
        logic.TaskConfig(num_actions=2.0)


def test_barto_task_is_barto_and_twins_the_batch():
    env = tasks.load("cartpole", "barto", task_kwargs={"random": 5})
    config = env.task.config
    assert (config.track_limit, config.force, config.num_actions, config.failure_angle_degrees,
            config.task) == (2.4, 10.0, 2, 12.0, "balance")
    assert env.action_spec().num_values == 2
    assert round(config.time_limit / env.control_timestep()) == logic.BARTO_BALANCE_STEPS
    sim = CartPoleBatch("balance", 1, random=[5], time_limit=config.time_limit,
                        track_limit=2.4, force=10.0, num_actions=2)
    timestep, batch_step = env.reset(), sim.reset()
    rng = np.random.default_rng(5)
    while not timestep.last():
        action = int(rng.integers(2))
        timestep, batch_step = env.step(action), sim.step(np.array([action]))
        np.testing.assert_array_equal(batch_step.observation["state"][0],
                                      timestep.observation["state"])
    assert batch_step.failed[0] and timestep.discount == 0.0
    with pytest.raises(ValueError, match="actions"):
        env.reset()
        env.step(2)
