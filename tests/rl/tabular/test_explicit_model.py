"""The explicit-model approach (section 3): counts of SVI's experience, the estimate of
ρ and R, and the plan on it; a pair not yet tried is a stay with reward 0."""

import numpy as np

from rl.tabular import planning
from rl.tabular.explicit_model import ModelEstimate
from rl.tabular.svi import SVI, Experience
from tasks import howard


def test_model_estimate_counts_experience_and_finds_the_optimum():
    P, R, A = howard.TAXICAB_TRANSITIONS, howard.TAXICAB_REWARDS, howard.TAXICAB_AVAILABLE
    learner = SVI(P, R, A, greedy_probability=0.2, seed=4, num_runs=3)
    model = ModelEstimate(3, 3, 3)
    learner.run(30_000, observers=[model])
    assert model.counts.sum() == 3 * 30_000
    transitions, rewards = model.estimate()
    np.testing.assert_allclose(transitions[:, A], np.broadcast_to(P[A], (3,) + P[A].shape),
                               atol=0.03)
    seen = model.counts > 0
    np.testing.assert_array_equal(rewards[seen], np.broadcast_to(R, rewards.shape)[seen])
    optimal = planning.policy_iteration(P, R, 0.4, A).policy
    np.testing.assert_array_equal(model.plan(0.4, A), np.tile(optimal, (3, 1)))


def test_an_untried_pair_is_a_stay_and_an_unseen_outcome_has_no_reward():
    model = ModelEstimate(1, 2, 2)
    one = np.ones((1, 2), dtype=np.int64)
    # (x = 0, u = 1) reaches x' = 1 twice, with rewards 1 and 3; nothing else is tried
    model.observe(Experience(0, 0 * one, one, np.array([[1.0, 3.0]]), one, np.zeros((1, 2, 2))))
    transitions, rewards = model.estimate()
    np.testing.assert_array_equal(transitions[0, 0, 1], [0.0, 1.0])
    assert rewards[0, 0, 1, 1] == 2.0 and rewards[0, 0, 1, 0] == 0.0
    for x, u in ((0, 0), (1, 0), (1, 1)):
        np.testing.assert_array_equal(transitions[0, x, u], np.eye(2)[x])
    np.testing.assert_array_equal(rewards[0, 1], 0.0)
