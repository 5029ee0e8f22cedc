"""Controllers that know the true model (`rl.true_model.lookahead`): the equations one
period ahead against the simulator, the LQR of the linearisation, and every controller of
the ceiling experiment keeping the pole up without exploration."""

import math

import numpy as np
import pytest

from rl.experiments import ceiling
from rl.true_model import lookahead
from rl.true_model.survival import SurvivalTable
from tasks.cartpole_batch import CartPoleBatch


FAIL = math.radians(12)


STARTS = np.array([[0.0, math.radians(0.1), 0.0, 0.0],
                   [0.5, math.radians(-6), 0.3, 0.5],
                   [-1.0, math.radians(5), -0.5, -0.4]])


@pytest.fixture(scope="module")
def table():
    return SurvivalTable(angle_points=61, rate_points=121).solve(40)


def _controllers(table):
    return {"lqr": lookahead.LQRSign(deadband=0.5),
            "lqr-next": lookahead.Expectimax(1),
            "expectimax": lookahead.Expectimax(2),
            "survival": lookahead.Expectimax(1, terminal=table, failure_cost=1.0)}


@pytest.mark.parametrize("name", ceiling.CONTROLLERS)
def test_controllers_keep_the_pole_up_without_exploration(name, table):
    controller = _controllers(table)[name]
    states = STARTS.copy()
    for _ in range(150):                # 3 s
        states = lookahead.step(states, controller.forces[controller(states)])
        assert (np.abs(states[:, 1]) < FAIL).all()
    assert (np.abs(states[:, 1]) < math.radians(3)).all()


def test_the_equations_predict_the_simulator_one_period_ahead():
    # the search's model: within the bound that the simulator's dry friction (static
    # near ẋ = 0, μc sgn ẋ in the equations) allows, as tests/tasks/test_cartpole_physics.py
    sim = CartPoleBatch("balance", 2, random=[1, 2])
    states = ceiling.states_of(sim.reset().observation)
    for action in ([0, 1], [0, 1], [1, 2], [2, 0], [1, 1], [0, 0]):
        predicted = lookahead.step(states, 20.0 * np.array([1.0, -1.0, 0.0])[action])
        states = ceiling.states_of(sim.step(np.array(action)).observation)
        assert (np.abs(predicted - states) <= [1e-6, 2e-6, 4e-5, 6e-5]).all()


def test_the_lqr_stabilises_the_linearisation():
    gain, _ = lookahead.lqr()
    a, b = lookahead.linearisation()
    assert np.abs(np.linalg.eigvals(a - b @ gain[None, :])).max() < 1
