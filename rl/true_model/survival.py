"""The least chance of failing under exploration, by dynamic programming on the (θ, θ̇) plane.

On an unbounded track a trial fails on θ alone, and (θ, θ̇) evolve by themselves:
x does not enter the equations of motion and ẋ only through the cart's dry friction
μc sgn ẋ (0.0005 N beside forces of 10-20 N), which is left out here. So over every
controller whose chosen action is replaced, with probability 1 − ξ, by a uniform one
of the K (the learners' exploration), the least probability of failing within n
control periods from s = (θ, θ̇) is

    U_0(s) = 0,    U_n(s) = 1 where |θ| ≥ θ_fail, else
    U_n(s) = min_a [ ξ U_{n−1}(s_a) + (1 − ξ) · mean_i U_{n−1}(s_i) ],

s_a the state one RK4 step (`rl.true_model.lookahead.step`) after s under action a. The table
holds U_n on a grid over |θ| ≤ θ_fail and |θ̇| ≤ rate_limit, read between its nodes
by bilinear interpolation (θ̇ clipped to the grid), so it is exact up to the grid.

    table = SurvivalTable(greedy_probability=0.85).solve(steps=1000)
    table(states)                   # U at states (..., 4) = (x, θ, ẋ, θ̇)
    table.survival(30_000)          # 1 − U_n at rest, upright, beyond `steps` extrapolated

`survival(n)` for n past the steps solved extrapolates 1 − U_n at the upright rest
state by its hazard over the last tenth of them: far from the start, U_n grows by a
constant share of the survivors each step (a quasi-stationary rate).
"""

import math

import numpy as np

from rl.true_model import lookahead
from tasks import cartpole_logic as logic
from tasks import checks


class SurvivalTable:
    """U_n(θ, θ̇) of the module docstring, for one task and one ξ.

    Args:
      greedy_probability: ξ, the chance that the chosen action is taken.
      force, num_actions, failure_angle_degrees: the task's (`tasks.cartpole_logic`).
      angle_points, rate_points: grid nodes over [−θ_fail, θ_fail] and
        [−rate_limit, rate_limit] (odd counts put a node at 0).
      rate_limit: |θ̇| [rad/s] of the grid's edge, past which the pole falls anyway.
    """

    def __init__(self, greedy_probability=0.85, force=logic.FORCE,
                 num_actions=logic.NUM_ACTIONS,
                 failure_angle_degrees=logic.FAILURE_ANGLE_DEGREES, angle_points=241,
                 rate_points=481, rate_limit=6.0):
        xi = greedy_probability
        if not checks.is_real(xi) or not 0 <= xi <= 1:
            raise ValueError(f"greedy_probability ξ must be in [0, 1], got {xi!r}")
        self.greedy_probability = float(xi)
        self.task = logic.TaskConfig(force=force, num_actions=num_actions,
                                     failure_angle_degrees=failure_angle_degrees)
        self.angle_points = checks.check_count("angle_points", angle_points, 3)
        self.rate_points = checks.check_count("rate_points", rate_points, 3)
        self.rate_limit = checks.positive_number("rate_limit", rate_limit)
        self.forces = self.task.force * logic.ACTION_DIRECTIONS[:self.task.num_actions]
        self.values = np.zeros((self.angle_points, self.rate_points))
        self.values[[0, -1]] = 1.0              # the nodes at |θ| = θ_fail have failed
        self.steps = 0
        self.survivals = np.ones(1)             # 1 − U_n at rest, upright, n = 0..steps

    def _grid_coordinates(self, theta, theta_dot):
        """Fractional node indices (u, v) of (θ, θ̇), θ̇ clipped to the grid."""
        limit = self.task.failure_angle
        u = (theta + limit) / (2 * limit) * (self.angle_points - 1)
        v = (np.clip(theta_dot, -self.rate_limit, self.rate_limit) + self.rate_limit) \
            / (2 * self.rate_limit) * (self.rate_points - 1)
        return u, v

    def _corners(self, theta, theta_dot):
        """Flat indices (4, ...) of the nodes around each (θ, θ̇) inside the grid,
        and their bilinear weights (4, ...)."""
        u, v = self._grid_coordinates(theta, theta_dot)
        u = np.clip(u, 0, self.angle_points - 1 - 1e-9)
        v = np.clip(v, 0, self.rate_points - 1 - 1e-9)
        i, j = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
        fu, fv = u - i, v - j
        base = i * self.rate_points + j
        index = np.stack([base, base + self.rate_points, base + 1, base + self.rate_points + 1])
        weights = np.stack([(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv])
        return index, weights

    def __call__(self, states):
        """U at states (..., 4) = (x, θ, ẋ, θ̇): 1 where |θ| ≥ θ_fail."""
        states = np.asarray(states, dtype=np.float64)
        theta, theta_dot = states[..., 1], states[..., 3]
        index, weights = self._corners(theta, theta_dot)
        inside = (self.values.ravel()[index] * weights).sum(axis=0)
        return np.where(np.abs(theta) >= self.task.failure_angle, 1.0, inside)

    def solve(self, steps, progress=None):
        """Runs `steps` more backups U_n → U_{n+1}; returns self. `progress`, if given,
        is called with each n."""
        steps = checks.check_count("steps", steps)
        limit = self.task.failure_angle
        theta, theta_dot = np.meshgrid(np.linspace(-limit, limit, self.angle_points),
                                       np.linspace(-self.rate_limit, self.rate_limit,
                                                   self.rate_points), indexing="ij")
        nodes = np.zeros(theta.shape + (4,))
        nodes[..., 1], nodes[..., 3] = theta, theta_dot
        successors = []
        for force in self.forces:
            after = lookahead.step(nodes, force).reshape(-1, 4)
            index, weights = self._corners(after[:, 1], after[:, 3])
            successors.append((index, weights, np.abs(after[:, 1]) >= limit))
        values = self.values.ravel().copy()
        edge = np.zeros(theta.shape, bool)
        edge[[0, -1]] = True
        edge = edge.ravel()
        xi = self.greedy_probability
        rest = np.zeros(4)
        survivals = [*self.survivals]
        for n in range(steps):
            after = np.stack([np.where(failed, 1.0, (values[index] * weights).sum(axis=0))
                              for index, weights, failed in successors])
            values = xi * after.min(axis=0) + (1 - xi) * after.mean(axis=0)
            values[edge] = 1.0
            self.values = values.reshape(theta.shape)
            survivals.append(1.0 - float(self(rest)))
            if progress is not None:
                progress(self.steps + n + 1)
        self.steps += steps
        self.survivals = np.array(survivals)
        return self

    def hazard(self):
        """The share of survivors that fail per step over the last tenth of the steps
        solved (0 before any)."""
        if self.steps == 0:
            return 0.0
        back = max(1, self.steps // 10)
        later, earlier = self.survivals[-1], self.survivals[-1 - back]
        if later <= 0:
            return math.inf
        return -math.log(later / earlier) / back

    def survival(self, steps):
        """1 − U_steps at rest, upright: the best chance of lasting `steps` periods, by
        the table up to the steps solved and by its hazard past them."""
        steps = checks.check_count("steps", steps, 0)
        if steps <= self.steps:
            return float(self.survivals[steps])
        return float(self.survivals[-1] * math.exp(-self.hazard() * (steps - self.steps)))
