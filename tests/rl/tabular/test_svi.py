"""Stochastic value iteration (Figure 1-1): the batched kernel against a plain
per-run implementation, reproducibility, convergence and the chapter's claims."""

import numpy as np
import pytest

from rl.tabular import planning
from rl.tabular.metrics import PolicyStabilization, policy_matches
from rl.tabular.svi import SVI, SVIConfig, run_generators
from tasks import howard

P, R, A = howard.TAXICAB_TRANSITIONS, howard.TAXICAB_REWARDS, howard.TAXICAB_AVAILABLE


def reference_svi(generator, xi, steps, config):
    """Figure 1-1 for one run, written out plainly, drawing as SVI documents:
    one uniform for the start state, then rows of four uniforms per step
    (explore?, greedy tie, random action, next state), fetched 1024 rows at a time."""
    num_states, num_actions = A.shape
    w = np.zeros((num_states, num_actions))
    counts = np.zeros_like(w)
    x = min(int(generator.random() * num_states), num_states - 1)
    n, gamma = config.return_steps, config.discount
    history = []

    def value(state):
        return max(w[state, u] for u in range(num_actions) if A[state, u])

    for t in range(steps):
        if t % 1024 == 0:
            draws = generator.random((1024, 4))
        explore_draw, tie_draw, action_draw, next_draw = draws[t % 1024]
        allowed = [u for u in range(num_actions) if A[x, u]]
        best = value(x)
        ties = [u for u in allowed if w[x, u] == best]
        tau = config.exploration_decay
        xi_t = xi if tau is None else 1 - (1 - xi) * tau / (tau + t)
        if explore_draw <= xi_t:
            u = ties[min(int(tie_draw * len(ties)), len(ties) - 1)]
        else:
            u = allowed[min(int(action_draw * len(allowed)), len(allowed) - 1)]
        positive = [j for j in range(num_states) if P[x, u, j] > 0]
        cumulative = np.cumsum(P[x, u])
        y = next(j for j in positive if cumulative[j] > next_draw or j == positive[-1])
        history.append((x, u, R[x, u, y], y, config.trace if w[x, u] == best else 0.0))
        history = history[-n:]
        if len(history) == n:
            def backup(j):  # B_j of the n-step return with Watkins' cuts
                if j == n:
                    return value(history[-1][3])
                lam = history[j][4]
                return (1 - lam) * value(history[j][0]) + lam * (
                    history[j][2] + gamma * backup(j + 1))

            x0, u0, r0 = history[0][:3]
            target = r0 + gamma * backup(1)
            counts[x0, u0] += 1
            beta = 1 / counts[x0, u0] if config.learning_rate is None else config.learning_rate
            w[x0, u0] += beta * (target - w[x0, u0])
        x = y
    return w


@pytest.mark.parametrize("config", [
    SVIConfig(),
    SVIConfig(discount=0.9, learning_rate=None),
    SVIConfig(return_steps=3, trace=0.5, exploration_decay=200.0),
    SVIConfig(return_steps=4, trace=1.0, learning_rate=0.3),
])
def test_kernel_matches_the_plain_algorithm(config):
    xi = np.array([0.0, 0.6, 0.95])
    learner = SVI(P, R, A, greedy_probability=xi, seed=[5, 6, 7], config=config)
    learner.run(2500)
    for run, generator in enumerate(run_generators([5, 6, 7], 3)):
        expected = reference_svi(generator, xi[run], 2500, config)
        np.testing.assert_array_equal(learner.action_values[run], expected)


def test_a_run_does_not_depend_on_its_batch_or_on_chunking():
    together = SVI(P, R, A, greedy_probability=[0.3, 0.85, 0.7], seed=[1, 2, 3]).run(3000)
    alone = SVI(P, R, A, greedy_probability=[0.85], seed=[2])
    alone.run(1000).run(1).run(1999)
    np.testing.assert_array_equal(together.action_values[1], alone.action_values[0])
    np.testing.assert_array_equal(together.policy[1], alone.policy[0])


def test_same_seed_same_result():
    first = SVI(P, R, A, greedy_probability=0.85, seed=9, num_runs=4).run(2000)
    second = SVI(P, R, A, greedy_probability=0.85, seed=9, num_runs=4).run(2000)
    np.testing.assert_array_equal(first.action_values, second.action_values)
    assert not np.array_equal(first.action_values[0], first.action_values[1])


def test_action_values_converge_to_the_exact_ones():
    exact = planning.value_iteration(P, R, 0.4, A).action_values
    learner = SVI(P, R, A, greedy_probability=0.3, seed=0, num_runs=8,
                  config=SVIConfig(learning_rate=None)).run(60_000)
    error = np.abs(learner.action_values - exact)[:, A]
    assert error.max() < 0.25, error.max()
    assert np.all(learner.action_values[:, ~A] == 0)
    assert policy_matches(learner.policy, [0, 1, 0]).all()


def test_chapter_claim_exploration_finds_the_optimal_policy():
    """Small-scale Figure 1-2: with ξ <= 0.5 the earliest stable policy is nearly
    always optimal; with ξ = 0.95 it rarely is."""
    optimal = planning.policy_iteration(P, R, 0.4, A).policy
    xi = np.repeat([0.3, 0.95], 60)
    learner = SVI(P, R, A, greedy_probability=xi, seed=3)
    stabilization = PolicyStabilization(learner.policy)
    learner.run(5000, observers=[stabilization])
    assert stabilization.stabilized.all()
    optimal_share = policy_matches(stabilization.policy, optimal).reshape(2, 60).mean(axis=1)
    assert optimal_share[0] >= 0.9 and optimal_share[1] <= 0.3, optimal_share


def test_exploration_schedule_takes_exploration_to_zero():
    class GreedyShare:
        def observe(self, experience):
            late = experience.policy[:, :-1]
            states = experience.state[:, 1:]
            greedy = np.take_along_axis(late, states[..., None], axis=2)[..., 0]
            self.share = np.mean(greedy == experience.action[:, 1:])

    share = GreedyShare()
    learner = SVI(P, R, A, greedy_probability=0.0, seed=0, num_runs=20,
                  config=SVIConfig(exploration_decay=50.0))
    learner.run(30_000)
    learner.run(1024, observers=[share])
    assert share.share > 0.99


def test_arguments_are_checked():
    with pytest.raises(ValueError, match="greedy_probability"):
        SVI(P, R, A, greedy_probability=1.5)
    with pytest.raises(ValueError, match="one seed per run"):
        SVI(P, R, A, greedy_probability=[0.5, 0.5], seed=[1, 2, 3])
    with pytest.raises(ValueError, match="learning_rate"):
        SVIConfig(learning_rate=0.0)
    with pytest.raises(ValueError, match="return_steps"):
        SVIConfig(return_steps=0)
    with pytest.raises(ValueError, match="trace"):
        SVIConfig(trace=1.5)
    with pytest.raises(ValueError, match="exploration_decay"):
        SVIConfig(exploration_decay=-1.0)
    with pytest.raises(TypeError, match="SVIConfig"):
        SVI(P, R, A, config={"discount": 0.4})
    with pytest.raises(ValueError, match="steps"):
        SVI(P, R, A).run(-1)


def test_strings_and_missing_seeds_are_refused():
    with pytest.raises(TypeError, match="discount"):
        SVIConfig(discount="0.4")
    with pytest.raises(TypeError, match="greedy_probability"):
        SVI(P, R, A, greedy_probability="0.5")
    with pytest.raises(TypeError, match="seed"):
        SVI(P, R, A, seed=None)
    with pytest.raises(TypeError, match="seed"):
        SVI(P, R, A, seed=1.5)


@pytest.mark.parametrize("scale, discount", [(1e307, 0.9), (-3e307, 0.4), (1.7e308, 0.0)])
def test_rewards_whose_values_overflow_are_refused(scale, discount):
    with pytest.raises(ValueError, match="scale the rewards down"):
        SVI(P, R / 18 * scale, A, config=SVIConfig(discount=discount))


@pytest.mark.parametrize("scale", [1e300, -1e306, 2.6e307])
def test_large_rewards_that_fit_give_finite_values(scale):
    learner = SVI(P, R / 18 * scale, A, seed=0, num_runs=3,
                  config=SVIConfig(discount=0.4, return_steps=3, learning_rate=1.0))
    learner.run(3000)
    assert np.isfinite(learner.action_values).all()


class _Counter:
    def observe(self, experience):
        pass


@pytest.mark.parametrize("observers, match", [
    ([None], r"observers\[0\]"), ([_Counter(), object()], r"observers\[1\]"),
    ([_Counter(), _Counter.observe], r"observers\[1\]"), (5, "observers must be"),
    ([type("NotCallable", (), {"observe": 3})()], r"observers\[0\]"),
])
def test_observers_are_checked_before_any_step(observers, match):
    learner = SVI(P, R, A, seed=0, num_runs=2)
    before = learner.action_values
    with pytest.raises(TypeError, match=match):
        learner.run(100, observers=observers)
    assert learner.steps == 0 and np.array_equal(learner.action_values, before)
