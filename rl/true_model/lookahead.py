"""Cart-pole controllers that know the true model: the LQR of the exact linearisation
and an expectimax lookahead on the equations of motion.

    controller = Expectimax(depth=4)              # ξ = 0.85: 15% of actions random
    actions = controller(states)                  # states (B, 4) = (x, θ, ẋ, θ̇)

The model is `tasks.cartpole_equations` (Florian's corrected equations), advanced
by one RK4 step of 0.02 s per control period, as MuJoCo integrates
models/cartpole.xml (`step`; the two agree to ~1e-7 per period). Each controller
maps states (B, 4) to actions (B,) in {0, 1, 2} (+F, −F, none; {0, 1} with two
actions), vectorised over the batch:

- `LQRSign`: bang-bang by the sign of the LQR force u = −K s (none within a
  deadband where a third action exists);
- `Expectimax`: a depth-n search over every action sequence, each action
  replaced, with probability 1 − ξ, by a uniform one of the K (the learners'
  exploration), so a node's value is ξ · max_a V(a) + (1 − ξ) · mean_a V(a);
  a failed state is worth −failure_cost, a leaf −s'ᵀ P s' (the LQR cost-to-go)
  or another terminal cost, such as `rl.true_model.survival.SurvivalTable`'s chance of
  failing later. At depth 1 it picks the action whose next state costs least.
"""

import math

import numpy as np
import scipy.linalg

from tasks import cartpole_equations as equations
from tasks import cartpole_logic as logic
from tasks import checks

TIMESTEP = logic.CONTROL_TIMESTEP
# the LQR's weights on (x, θ, ẋ, θ̇), each in units of a failure-sized excursion:
# the pole matters; the cart a little, so the Riccati equation has a solution
# (its weights only pull the cart back; the trials fail on the angle alone)
ANGLE_SCALE = math.radians(logic.FAILURE_ANGLE_DEGREES)
STATE_WEIGHTS = (1e-4, 1.0 / ANGLE_SCALE**2, 1e-4, 0.1 / ANGLE_SCALE**2)
FORCE_WEIGHT = 1.0 / logic.FORCE**2


def derivative(states, forces):
    """ṡ of states (..., 4) = (x, θ, ẋ, θ̇) under forces F (...) [N]."""
    qpos, qvel = states[..., :2], states[..., 2:]
    return np.concatenate([qvel, equations.accelerations(qpos, qvel, forces)], axis=-1)


def step(states, forces, timestep=TIMESTEP):
    """States (..., 4) one RK4 step of `timestep` seconds later, F held constant."""
    states = np.asarray(states, dtype=np.float64)
    batch = np.broadcast_shapes(states.shape[:-1], np.shape(forces))
    states = np.broadcast_to(states, batch + (4,))
    k1 = derivative(states, forces)
    k2 = derivative(states + timestep / 2 * k1, forces)
    k3 = derivative(states + timestep / 2 * k2, forces)
    k4 = derivative(states + timestep * k3, forces)
    return states + timestep / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def linearisation(timestep=TIMESTEP, delta=1e-6):
    """(A, B) of s' ≈ A s + B F, the step map's Jacobians at the upright rest state,
    by central differences (frictionless: μc sgn ẋ has no derivative at rest)."""
    def frictionless(states, forces):
        qpos, qvel = states[..., :2], states[..., 2:]
        acc = equations.accelerations(qpos, qvel, forces, cart_friction=0.0)
        return np.concatenate([qvel, acc], axis=-1)

    def advance(state, force):
        k1 = frictionless(state, force)
        k2 = frictionless(state + timestep / 2 * k1, force)
        k3 = frictionless(state + timestep / 2 * k2, force)
        k4 = frictionless(state + timestep * k3, force)
        return state + timestep / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    eye = np.eye(4) * delta
    a = np.stack([(advance(e, 0.0) - advance(-e, 0.0)) / (2 * delta) for e in eye], axis=1)
    b = (advance(np.zeros(4), delta) - advance(np.zeros(4), -delta)) / (2 * delta)
    return a, b[:, None]


def lqr(state_weights=STATE_WEIGHTS, force_weight=FORCE_WEIGHT, timestep=TIMESTEP):
    """The discrete LQR of the exact linearisation: (K (4,), P (4, 4)), u = −K s
    minimising Σ sᵀ Q s + R u² with Q = diag(state_weights), R = force_weight;
    P is the cost-to-go sᵀ P s."""
    weights = checks.check_real_array("state_weights", state_weights)
    if weights.shape != (4,) or not (weights > 0).all():
        raise ValueError(f"state_weights must be 4 positive numbers, got {state_weights!r}")
    r = checks.positive_number("force_weight", force_weight)
    a, b = linearisation(timestep)
    p = scipy.linalg.solve_discrete_are(a, b, np.diag(weights), np.array([[r]]))
    gain = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)[0]
    return gain, p


def _check_states(states):
    states = checks.check_real_array("states", states)
    if states.ndim != 2 or states.shape[1] != 4:
        raise ValueError(f"states must have shape (B, 4) = (x, θ, ẋ, θ̇), got {states.shape}")
    return states


class _Controller:
    """What the controllers share: the task's forces and its failure rule."""

    def __init__(self, force=logic.FORCE, num_actions=logic.NUM_ACTIONS,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, track_limit=None):
        self.task = logic.TaskConfig(force=force, num_actions=num_actions,
                                     failure_angle_degrees=failure_angle_degrees,
                                     track_limit=track_limit)
        self.forces = self.task.force * logic.ACTION_DIRECTIONS[:self.task.num_actions]
        weights = STATE_WEIGHTS
        if track_limit is not None:     # the cart's terms as much as the pole's
            weights = (1 / self.task.track_limit**2, weights[1], 1 / self.task.track_limit**2,
                       weights[3])
        force_weight = FORCE_WEIGHT * (logic.FORCE / self.task.force)**2
        self.gain, self.cost_to_go = lqr(weights, force_weight)

    @property
    def num_actions(self):
        return self.task.num_actions

    def failed(self, states):
        return logic.failed(self.task, states[..., :2])

    def cost(self, states):
        """sᵀ P s, the LQR cost-to-go."""
        return np.einsum("...i,ij,...j->...", states, self.cost_to_go, states)


class LQRSign(_Controller):
    """Bang-bang by the sign of the LQR force u = −K s: +F where u > deadband·F,
    −F where u < −deadband·F, none in between (with three actions)."""

    def __init__(self, deadband=0.0, **task):
        super().__init__(**task)
        self.deadband = checks.nonnegative_number("deadband", deadband)

    def __call__(self, states):
        u = -_check_states(states) @ self.gain / self.task.force
        actions = np.where(u > 0, 0, 1)
        if self.num_actions == 3:
            actions = np.where(np.abs(u) <= self.deadband, 2, actions)
        return actions


class Expectimax(_Controller):
    """A depth-n search under exploration: V(s) = −failure_cost where s failed, else
    ξ · max_a V(s_a) + (1 − ξ) · mean_a V(s_a) over its successors s_a, and
    −terminal(s) at depth n; the action taken is argmax_a V(s_a) at the root.
    At depth 1 it takes the action whose next state costs least.

    Args:
      depth: n, the lookahead in control periods (K^n leaves per state).
      greedy_probability: ξ, the chance that the chosen action is taken (1 for a
        search that expects no exploration).
      terminal: None for the LQR cost-to-go sᵀ P s, or a callable on states
        (..., 4) giving a cost (...) in the units of failure_cost, such as a
        `rl.true_model.survival.SurvivalTable` (the chance of failing later; failure_cost 1).
      failure_cost: the cost of a failed state.
    """

    def __init__(self, depth=4, greedy_probability=0.85, terminal=None, failure_cost=1e3,
                 **task):
        super().__init__(**task)
        self.depth = checks.check_count("depth", depth, 1, 12)
        xi = greedy_probability
        if not checks.is_real(xi) or not 0 <= xi <= 1:
            raise ValueError(f"greedy_probability ξ must be in [0, 1], got {xi!r}")
        self.greedy_probability = float(xi)
        if terminal is not None and not callable(terminal):
            raise TypeError(f"terminal must be None or a callable on states, got {terminal!r}")
        self.terminal = self.cost if terminal is None else terminal
        self.failure_cost = checks.positive_number("failure_cost", failure_cost)

    def action_values(self, states):
        """V(s_a) of each action at the root, (B, K)."""
        states = _check_states(states)
        k, xi = self.num_actions, self.greedy_probability
        levels = []                     # failed flags of each level, (B, K^j)
        frontier = states[:, None, :]
        for _ in range(self.depth):
            frontier = step(frontier[:, :, None, :], self.forces[None, None, :])
            frontier = frontier.reshape(states.shape[0], -1, 4)
            failed = self.failed(frontier)
            if levels:
                failed |= np.repeat(levels[-1], k, axis=1)
            levels.append(failed)
        values = np.where(levels[-1], -self.failure_cost, -self.terminal(frontier))
        for failed in reversed(levels[:-1]):
            children = values.reshape(states.shape[0], -1, k)
            backed = xi * children.max(axis=2) + (1 - xi) * children.mean(axis=2)
            values = np.where(failed, -self.failure_cost, backed)
        return values

    def __call__(self, states):
        return np.argmax(self.action_values(states), axis=1)
