"""The cart-pole's published equations of motion, and the 1983 explicit Euler step.

Barto, Sutton & Anderson (1983), with the sign of g as Florian (2007) corrected
it; θ is 0 upright and positive toward +x, F the force on the cart along +x:

    θ̈ = [ g sin θ + cos θ · (−F − m l θ̇² sin θ + μc sgn ẋ)/(M + m) − μp θ̇/(m l) ]
         / ( l · [4/3 − m cos² θ/(M + m)] )
    ẍ = [ F + m l (θ̇² sin θ − θ̈ cos θ) − μc sgn ẋ ] / (M + m)

Their simulation, and Sutton & Anderson's reference program (pole.c, which
drops the two friction terms), advanced the state by explicit Euler with
τ = 0.02 s: x += τ ẋ, ẋ += τ ẍ, θ += τ θ̇, θ̇ += τ θ̈, every derivative taken
at the old state. MuJoCo's "Euler" is semi-implicit (positions move with the
new velocities), so this module, not a model option, gives the 1983 variant
(`tasks.cartpole_batch.CartPoleBatch(integrator="euler")`). The constants are
models/cartpole.xml's; tests/test_cartpole_equations.py checks the
accelerations against MuJoCo's.
"""

import numpy as np

CART_MASS = 1.0           # M [kg]
POLE_MASS = 0.1           # m [kg]
HALF_LENGTH = 0.5         # l [m]
GRAVITY = 9.8             # g [m/s²]
CART_FRICTION = 0.0005    # μc [N]
POLE_FRICTION = 0.000002  # μp [N m s]


def accelerations(qpos, qvel, force, cart_friction=CART_FRICTION,
                  pole_friction=POLE_FRICTION):
    """(ẍ, θ̈) of the equations above for qpos (..., 2) = (x, θ), qvel (..., 2) =
    (ẋ, θ̇), force F (...) and frictions μc, μp, as a float64 array (..., 2)."""
    qpos, qvel = np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64)
    theta, x_dot, theta_dot = qpos[..., 1], qvel[..., 0], qvel[..., 1]
    total = CART_MASS + POLE_MASS
    sin, cos = np.sin(theta), np.cos(theta)
    friction = cart_friction * np.sign(x_dot)
    theta_acc = ((GRAVITY * sin
                  + cos * (-force - POLE_MASS * HALF_LENGTH * theta_dot**2 * sin + friction)
                  / total
                  - pole_friction * theta_dot / (POLE_MASS * HALF_LENGTH))
                 / (HALF_LENGTH * (4 / 3 - POLE_MASS * cos**2 / total)))
    x_acc = (force + POLE_MASS * HALF_LENGTH * (theta_dot**2 * sin - theta_acc * cos)
             - friction) / total
    return np.stack([x_acc, theta_acc], axis=-1)


def euler_step(qpos, qvel, force, timestep, **friction):
    """One explicit Euler step of `timestep` seconds: returns (qpos', qvel'),
    q' = q + τ q̇ and q̇' = q̇ + τ q̈(q, q̇, F), new float64 arrays (..., 2);
    `friction` as for `accelerations`."""
    qpos, qvel = np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64)
    return qpos + timestep * qvel, qvel + timestep * accelerations(qpos, qvel, force, **friction)
