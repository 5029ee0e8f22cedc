"""Howard's MDPs as the tabular environments of `tasks.howard`: Table 1-1 and section 2's
two-state example."""

import numpy as np

import tasks


def test_taxicab_is_table_1_1():
    env = tasks.load("howard", "taxicab")
    assert env.state_names == ("1", "2", "3") and env.action_names == ("a", "b", "c")
    # Spot checks against the printed table, row i, action u, column j.
    assert env.transitions[0, 1, 1] == 3 / 4 and env.rewards[0, 1, 1] == 2
    assert env.transitions[1, 0, 2] == 1 / 2 and env.rewards[1, 0, 2] == 18
    assert env.transitions[2, 2, 0] == 3 / 4 and env.rewards[2, 2, 2] == 8
    assert env.transitions[1, 1, 1] == 7 / 8 and env.rewards[1, 1, 1] == 16
    np.testing.assert_array_equal(env.available, [[1, 1, 1], [1, 1, 0], [1, 1, 1]])
    np.testing.assert_allclose(env.transitions.sum(axis=2)[env.available], 1.0)


def test_two_state_example():
    env = tasks.load("howard", "two_state")
    assert env.simulate(0, 0) == (1, -1.0)
    assert env.simulate(0, 1) == (0, -0.1)
    assert env.simulate(1, 0) == (1, 0.0) and env.simulate(1, 1) == (1, 0.0)
