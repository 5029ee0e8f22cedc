"""Howard's (1960) MDPs as tabular environments.

`taxicab` is Table 1-1 of the chapter: states 1, 2, 3 are indices 0, 1, 2 and
actions a, b, c are indices 0, 1, 2; state 2 offers only a and b. `two_state` is
section 2's discount example.
"""

from dm_control.utils import containers
import numpy as np

from tasks.tabular import TabularMDP

SUITE = containers.TaggedTasks()

TAXICAB_STATES = ("1", "2", "3")
TAXICAB_ACTIONS = ("a", "b", "c")

# ρ_{ij}(u) and R(i, u, j) of Table 1-1, indexed [i, u, j]; the row of the
# unavailable action c in state 2 is zero and masked off.
TAXICAB_TRANSITIONS = np.array([
    [[1 / 2, 1 / 4, 1 / 4], [1 / 16, 3 / 4, 3 / 16], [1 / 4, 1 / 8, 5 / 8]],
    [[1 / 2, 0, 1 / 2], [1 / 16, 7 / 8, 1 / 16], [0, 0, 0]],
    [[1 / 4, 1 / 4, 1 / 2], [1 / 8, 3 / 4, 1 / 8], [3 / 4, 1 / 16, 3 / 16]],
])
TAXICAB_REWARDS = np.array([
    [[10, 4, 8], [8, 2, 4], [4, 6, 4]],
    [[14, 0, 18], [8, 16, 8], [0, 0, 0]],
    [[10, 2, 8], [6, 4, 2], [4, 0, 8]],
], dtype=np.float64)
TAXICAB_AVAILABLE = np.array([[True, True, True], [True, True, False], [True, True, True]])

TWO_STATE_STATES = ("x1", "x2")
TWO_STATE_ACTIONS = ("u1", "u2")
# In x1, u1 pays -1 and moves to x2; u2 pays -0.1 and stays. x2 is absorbing
# with reward 0 under both actions, so V(x2) = 0.
TWO_STATE_TRANSITIONS = np.array([[[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, 1.0]]])
TWO_STATE_REWARDS = np.array([[[0.0, -1.0], [-0.1, 0.0]], [[0.0, 0.0], [0.0, 0.0]]])


@SUITE.add("tabular")
def taxicab(random=None, environment_kwargs=None):
    """Howard's taxicab, Table 1-1: three towns, up to three ways to find a fare."""
    return TabularMDP(TAXICAB_TRANSITIONS, TAXICAB_REWARDS, TAXICAB_AVAILABLE,
                      state_names=TAXICAB_STATES, action_names=TAXICAB_ACTIONS,
                      random=random, **(environment_kwargs or {}))


@SUITE.add("tabular")
def two_state(random=None, environment_kwargs=None):
    """Section 2's example: a cheap loop in x1 against a one-off cost to reach x2."""
    return TabularMDP(TWO_STATE_TRANSITIONS, TWO_STATE_REWARDS,
                      state_names=TWO_STATE_STATES, action_names=TWO_STATE_ACTIONS,
                      random=random, **(environment_kwargs or {}))
