"""What the taxicab experiments share (`rl.experiments.taxicab`): Howard's taxicab solved
exactly, and SVI on it with an experiment's γ, β and seed."""

import numpy as np

from rl.experiments import figure_1_2, taxicab
from rl.tabular import planning


def test_the_taxicab_is_solved_by_policy_iteration_at_the_discount():
    env, plan = taxicab.solved(0.4)
    assert env.transitions.shape[0] == 3
    again = planning.policy_iteration(env.transitions, env.rewards, 0.4, env.available)
    np.testing.assert_array_equal(plan.policy, again.policy)
    _, two_state = taxicab.solved(0.95, "two_state")
    assert two_state.values.shape == (2,)


def test_svi_takes_the_experiment_s_discount_learning_rate_and_seed():
    config = figure_1_2.Figure12Config(discount=0.5, learning_rate=0.2, seed=7)
    env, _ = taxicab.solved(config.discount)
    learner = taxicab.svi(env, config, 0.85, num_runs=3)
    assert (learner.config.discount, learner.config.learning_rate) == (0.5, 0.2)
    again = taxicab.svi(env, config, 0.85, num_runs=3)
    learner.run(200)
    again.run(200)
    assert learner.policy.shape == (3, 3)
    np.testing.assert_array_equal(learner.policy, again.policy)      # the seed's runs
