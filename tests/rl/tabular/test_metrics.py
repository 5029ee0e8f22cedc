"""Policy stabilization (Figure 1-2), on hand-made experience."""

import numpy as np
import pytest

from rl.tabular.metrics import PolicyStabilization
from rl.tabular.svi import Experience


def _block(first_step, policies):
    policies = np.asarray(policies)[None]  # one run
    zeros = np.zeros(policies.shape[:2], dtype=np.int64)
    return Experience(first_step, zeros, zeros, zeros.astype(float), zeros, policies)


def test_stabilization_time_is_when_the_lasting_policy_began():
    tracker = PolicyStabilization(np.array([[0, 0]]), window=3)
    # After iterations 1..8: η changes at 1 and 3, then holds from 3 on.
    tracker.observe(_block(0, [[1, 0], [1, 0], [1, 1], [1, 1]]))
    assert not tracker.stabilized[0]
    tracker.observe(_block(4, [[1, 1], [1, 1], [0, 0], [0, 0]]))
    assert tracker.time[0] == 3
    np.testing.assert_array_equal(tracker.policy[0], [1, 1])


def test_the_initial_policy_can_be_the_stable_one():
    tracker = PolicyStabilization(np.array([[2, 1]]), window=4)
    tracker.observe(_block(0, [[2, 1]] * 4))
    assert tracker.time[0] == 0


def test_runs_that_never_settle_are_reported():
    tracker = PolicyStabilization(np.array([[0]]), window=2)
    tracker.observe(_block(0, [[1], [0], [1], [0], [1]]))
    assert tracker.time[0] == -1 and not tracker.stabilized[0]
    with pytest.raises(ValueError, match="window"):
        PolicyStabilization(np.array([[0]]), window=0)
