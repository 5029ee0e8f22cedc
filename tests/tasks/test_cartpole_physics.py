"""The MuJoCo cart-pole against the published equations of motion.

The reference integrates Barto, Sutton & Anderson's (1983) equations with
gravity's sign as Florian (2007) corrected it, by RK4 with 500 steps per 0.02 s
control period, independently of MuJoCo. MuJoCo runs the model as the tasks do:
RK4, one 0.02 s step per period.

MuJoCo's `frictionloss` is a constraint: a dry friction whose force stays within
±μc and is exactly ∓μc once the cart slides, but which near ẋ = 0 holds the cart
like static friction where the reference's μc·sgn(ẋ) chatters. So the dry
friction is checked three ways: off, at the integration tolerance; on while the
cart slides through the whole period, at the same tolerance; and on from rest,
within the bound a friction force anywhere in [-μc, μc] allows (`_friction_bound`).
"""

import math

import mujoco
import numpy as np
import pytest

import tasks
from tasks.cartpole import get_model_and_assets

M, m, l, g = 1.0, 0.1, 0.5, 9.8      # cart, pole, half-length, gravity
MU_C, MU_P = 0.0005, 0.000002        # cart dry, pole viscous friction
T = 0.02                             # control period

# tolerances over one period for (x, θ, ẋ, θ̇): about two to three times the largest
# errors of RK4 in one 0.02 s step (measured values in models/cartpole.xml)
ATOL = np.array([4e-8, 3e-7, 4e-7, 3e-6])


def _derivative(s, force, mu_c):
    """ṡ for s = (x, θ, ẋ, θ̇) (leading axis), Florian's corrected equations."""
    x, theta, x_dot, theta_dot = s
    sin, cos = np.sin(theta), np.cos(theta)
    friction = mu_c * np.sign(x_dot)
    theta_acc = ((g * sin + cos * (-force - m * l * theta_dot**2 * sin + friction) / (M + m)
                  - MU_P * theta_dot / (m * l))
                 / (l * (4 / 3 - m * cos**2 / (M + m))))
    x_acc = (force + m * l * (theta_dot**2 * sin - theta_acc * cos) - friction) / (M + m)
    return np.stack([x_dot, theta_dot, x_acc, theta_acc])


def _reference(s, force, mu_c, steps=500):
    """s after one control period of constant `force`, by fine-step RK4."""
    h = T / steps
    for _ in range(steps):
        k1 = _derivative(s, force, mu_c)
        k2 = _derivative(s + h / 2 * k1, force, mu_c)
        k3 = _derivative(s + h / 2 * k2, force, mu_c)
        k4 = _derivative(s + h * k3, force, mu_c)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def _friction_bound():
    """The state error that a dry-friction force differing by up to 2μc for one
    period can cause: δq̇ ≤ 2μc T |M(q)⁻¹ e_x|, δq ≤ δq̇ T, with M(q) the
    cart-pole's mass matrix at its smallest determinant, a factor 1.5 for the
    second-order effects, and the integration tolerance."""
    inertia = 4 / 3 * m * l**2                         # the pole's about the hinge
    det = (M + m) * inertia - (m * l)**2
    velocity = 2 * MU_C * T * np.array([inertia / det, m * l / det])
    return 1.5 * np.concatenate([velocity * T, velocity]) + ATOL


def _model(friction=True):
    model = mujoco.MjModel.from_xml_string(*get_model_and_assets())
    if not friction:
        model.dof_frictionloss[:] = 0
    return model


def _mujoco(model, states, forces, n_sub_steps=1):
    """MuJoCo's state after one control period from each column of `states`."""
    data = mujoco.MjData(model)
    out = np.empty_like(states)
    for i in range(states.shape[1]):
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = states[:2, i], states[2:, i]
        data.ctrl[0] = forces[i]
        mujoco.mj_step(model, data, n_sub_steps)
        out[:2, i], out[2:, i] = data.qpos, data.qvel
    return out


def _random_states(rng, n, min_cart_speed=0.0):
    x_dot = rng.uniform(min_cart_speed, 2.0, n) * rng.choice([-1.0, 1.0], n)
    return np.stack([rng.uniform(-2, 2, n), rng.uniform(-np.pi, np.pi, n), x_dot,
                     rng.uniform(-4, 4, n)])


def _assert_within(actual, expected, atol):
    error = np.abs(actual - expected).max(axis=1)
    assert (error <= atol).all(), f"max errors (x, θ, ẋ, θ̇) {error} exceed {atol}"


def test_model_has_barto_parameters():
    model = _model()
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and model.opt.timestep == 0.02
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -9.8])
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    slider, hinge = model.joint("slider"), model.joint("hinge")
    assert slider.type == mujoco.mjtJoint.mjJNT_SLIDE and not slider.limited
    assert hinge.type == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_array_equal(model.dof_frictionloss, [MU_C, 0])
    np.testing.assert_array_equal(model.dof_damping, [0, MU_P])
    np.testing.assert_array_equal(model.dof_armature, [0, 0])
    np.testing.assert_allclose(model.body("cart").mass, M)
    np.testing.assert_allclose(model.body("pole").mass, m)
    np.testing.assert_allclose(model.body("pole").ipos, [0, 0, l])
    # a uniform rod of length 2l: m (2l)² / 12 about its centre, across the hinge
    np.testing.assert_allclose(model.body("pole").inertia[1], m * (2 * l)**2 / 12)
    actuator = model.actuator("force")
    assert actuator.trnid[0] == slider.id and actuator.gear[0] == 1
    assert not actuator.ctrllimited


def test_mass_matrix_and_angle_convention():
    """M(q) = [[M+m, m l cos θ], [m l cos θ, 4/3 m l²]]; θ > 0 tilts the pole toward +x."""
    model = _model()
    data = mujoco.MjData(model)
    for theta in np.linspace(-3, 3, 13):
        data.qpos[:] = 0.7, theta
        mujoco.mj_forward(model, data)
        dense = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, dense)
        np.testing.assert_allclose(dense, [[M + m, m * l * np.cos(theta)],
                                           [m * l * np.cos(theta), 4 / 3 * m * l**2]],
                                   rtol=1e-12)
        np.testing.assert_allclose(data.body("pole").xipos[0] - data.body("cart").xpos[0],
                                   l * np.sin(theta), atol=1e-12)


def test_one_period_without_dry_friction():
    rng = np.random.default_rng(0)
    states = _random_states(rng, 300)
    forces = rng.choice([20.0, -20.0, 0.0], 300)
    _assert_within(_mujoco(_model(friction=False), states, forces),
                   _reference(states, forces, mu_c=0.0), ATOL)


def test_one_period_with_dry_friction_while_sliding():
    """|ẋ| ≥ 1 m/s: the bang-bang force changes ẋ by under 0.5 m/s in a period,
    so the cart never stops and MuJoCo's friction is exactly -μc sgn(ẋ)."""
    rng = np.random.default_rng(1)
    states = _random_states(rng, 300, min_cart_speed=1.0)
    forces = rng.choice([20.0, -20.0, 0.0], 300)
    _assert_within(_mujoco(_model(), states, forces),
                   _reference(states, forces, mu_c=MU_C), ATOL)


def test_one_period_with_dry_friction_from_rest():
    rng = np.random.default_rng(2)
    states = _random_states(rng, 300)
    states[2] = np.where(np.arange(300) % 2, 0.0, rng.uniform(-0.05, 0.05, 300))
    forces = rng.choice([20.0, -20.0, 0.0], 300)
    actual = _mujoco(_model(), states, forces)
    _assert_within(actual, _reference(states, forces, mu_c=MU_C), _friction_bound())
    # the bound is not vacuous: friction changes these velocities by a fair part of it
    effect = np.abs(_reference(states, forces, MU_C) - _reference(states, forces, 0.0))
    assert (effect.max(axis=1)[2:] > 0.2 * _friction_bound()[2:]).all()


@pytest.mark.parametrize("friction", [False, True])
def test_bang_bang_near_upright(friction):
    """Three seconds of the chapter's trials under noisy bang-bang balancing.

    Upright is unstable (|θ| grows as e^{4t}), so two integrations of the same
    open-loop actions drift apart from any difference; each period is compared
    from the state MuJoCo reached instead.
    """
    env = tasks.load("cartpole", "balance", task_kwargs={"random": 3})
    if not friction:
        env.physics.model.dof_frictionloss[:] = 0
    rng = np.random.default_rng(3)
    starts, ends, forces = [], [], []
    time_step = env.reset()
    for _ in range(150):
        theta, theta_dot, _ = time_step.observation["state"]
        action = 0 if theta + 0.3 * theta_dot > 0 else 1    # push under the pole
        if rng.random() < 0.3:
            action = rng.integers(3)
        physics = env.physics
        starts.append([physics.cart_position(), physics.pole_angle(),
                       physics.cart_velocity(), physics.pole_angular_velocity()])
        forces.append(20.0 * [1.0, -1.0, 0.0][action])
        time_step = env.step(action)
        ends.append([physics.cart_position(), physics.pole_angle(),
                     physics.cart_velocity(), physics.pole_angular_velocity()])
        assert not time_step.last(), "the trial failed: pick another seed"
    starts, ends = np.array(starts).T, np.array(ends).T
    assert np.abs(starts[1]).max() < math.radians(12)
    reference = _reference(starts, np.array(forces), mu_c=MU_C if friction else 0.0)
    _assert_within(ends, reference, _friction_bound() if friction else ATOL)
