"""TD(0) value learning of a fixed policy, tabular and CMAC, against exact value determination."""

import numpy as np
import pytest

import tasks
from rl.cmac import CMAC, CMACConfig
from rl.tabular.planning import policy_iteration, value_determination
from rl.cmac.td import TabularValues, TD0Config, learn_values, td0_step, td_error

POLICY = np.array([0, 1, 0])  # a, b, a: the taxicab's optimal policy at the chapter's γ = 0.4
RUNS = 4


def taxicabs(runs=RUNS):
    return [tasks.load("howard", "taxicab", task_kwargs={"random": seed}) for seed in range(runs)]


def exact_values(env, discount):
    return value_determination(env.transitions, env.rewards, POLICY, discount, env.available)


def test_td_error_is_the_chapter_error():
    np.testing.assert_allclose(td_error(np.array([1.0, 2.0]), np.array([0.5, 1.0]), 0.4,
                                        np.array([3.0, -1.0])),
                               [0.5 + 0.4 * 3.0 - 1.0, 1.0 - 0.4 - 2.0])


def test_td0_step_moves_the_value_by_beta_times_the_error():
    values = TabularValues(3, num_runs=2)
    values.values[:] = [[1.0, 2.0, 3.0], [0.0, 0.0, 5.0]]
    error = td0_step(values, np.array([0, 1]), np.array([1.0, 2.0]), 0.5, np.array([2, 2]), 0.1)
    np.testing.assert_allclose(error, [1.0 + 0.5 * 3.0 - 1.0, 2.0 + 0.5 * 5.0 - 0.0])
    np.testing.assert_allclose(values.values, [[1.15, 2.0, 3.0], [0.0, 0.45, 5.0]])


def test_td0_step_on_a_cmac_returns_the_td_error():
    cmac = CMAC(CMACConfig((0.0,), (2.0,), 2, num_partitions=4, num_storage=64), 2)
    cmac.weights = np.random.default_rng(0).normal(size=cmac.weights.shape)
    x, x_next, reward = np.array([[0.0], [1.0]]), np.array([[1.0], [2.0]]), np.array([1.0, -1.0])
    value, next_value = cmac.predict(x), cmac.predict(x_next)
    error = td0_step(cmac, x, reward, 0.4, x_next, 0.5)
    np.testing.assert_array_equal(error, td_error(value, reward, 0.4, next_value))
    # Collision-free with β = 0.5: the value moves halfway to r + γ V(x').
    np.testing.assert_allclose(cmac.predict(x), value + 0.5 * error, atol=1e-12)


def _max_error(approximator, exact, states):
    return np.abs(approximator.predict(states) - exact).max()


def test_tabular_td0_converges_to_value_determination():
    envs = taxicabs()
    exact = exact_values(envs[0], 0.4)
    np.testing.assert_allclose(exact, policy_iteration(
        envs[0].transitions, envs[0].rewards, 0.4, envs[0].available).values)
    states = np.repeat(np.arange(3)[None], RUNS, axis=0)
    short, long = TabularValues(3, RUNS), TabularValues(3, RUNS)
    config = TD0Config(discount=0.4, learning_rate=1.0, decay=20.0, steps=20_000)
    learn_values(taxicabs(), POLICY, short, TD0Config(0.4, 1.0, 20.0, steps=1000))
    errors = learn_values(envs, POLICY, long, config)
    assert errors.shape == (20_000, RUNS)
    assert _max_error(long, exact, states) < 0.4
    assert _max_error(long, exact, states) < _max_error(short, exact, states) / 2


def test_cmac_td0_converges_to_value_determination():
    # The town's index as a 1-D input, two regions across three towns: neighbouring
    # towns share storage elements, yet partition 2 gives each town a region of its
    # own, so V^η is representable and TD(0) reaches it.
    config = CMACConfig((-0.5,), (2.5,), 2, num_partitions=4, num_storage=64)
    cmac = CMAC(config, RUNS)
    inputs = np.repeat(np.arange(3.0)[None, :, None], RUNS, axis=0)
    town_1, town_2, town_3 = (set(a) for a in cmac.addresses(inputs)[0])
    assert town_1 & town_2 and town_2 & town_3
    envs = taxicabs()
    exact = exact_values(envs[0], 0.4)
    learn_values(envs, POLICY, cmac, TD0Config(0.4, 1.0, 20.0, steps=20_000),
                 encode=lambda states: states[:, None].astype(float))
    assert _max_error(cmac, exact, inputs) < 0.4


def test_learning_is_seeded():
    first, second = TabularValues(3, 2), TabularValues(3, 2)
    config = TD0Config(steps=500)
    learn_values(taxicabs(2), POLICY, first, config)
    learn_values(taxicabs(2), POLICY, second, config)
    np.testing.assert_array_equal(first.values, second.values)
    assert not np.array_equal(first.values[0], first.values[1])


@pytest.mark.parametrize("fields, error", [
    ({"discount": 1.0}, ValueError), ({"discount": -0.1}, ValueError),
    ({"discount": "0.4"}, TypeError), ({"learning_rate": 0.0}, ValueError),
    ({"learning_rate": 1.5}, ValueError), ({"learning_rate": True}, TypeError),
    ({"decay": 0.0}, ValueError), ({"decay": True}, TypeError),
    ({"steps": 0}, ValueError), ({"steps": 2.5}, ValueError),
])
def test_config_rejects_bad_fields(fields, error):
    with pytest.raises(error, match=next(iter(fields))):
        TD0Config(**fields)


def test_decaying_rate():
    config = TD0Config(learning_rate=0.5, decay=10.0)
    assert config.rate(0) == 0.5 and config.rate(10) == 0.25
    assert TD0Config(learning_rate=0.3).rate(1000) == 0.3


def test_bad_arguments_raise():
    values = TabularValues(3, 2)
    with pytest.raises(ValueError, match="one environment per run"):
        learn_values(taxicabs(3), POLICY, values, TD0Config(steps=10))
    with pytest.raises(ValueError, match="not available"):
        learn_values(taxicabs(2), np.array([0, 2, 0]), values, TD0Config(steps=10))
    with pytest.raises(ValueError, match="policy"):
        learn_values(taxicabs(2), np.array([0, 1]), values, TD0Config(steps=10))
    with pytest.raises(ValueError):
        values.update(np.array([0, 3]), np.zeros(2), 0.1)
    with pytest.raises(ValueError):
        values.predict(np.array([0.5, 1.0]))
    for initial_value, error in ((True, TypeError), ("1", TypeError), (np.inf, ValueError)):
        with pytest.raises(error, match="initial_value"):
            TabularValues(3, 2, initial_value=initial_value)
    np.testing.assert_array_equal(values.values, 0.0)


@pytest.mark.parametrize("make, x", [
    (lambda: TabularValues(3, 2, initial_value=-4e307), np.array([0, 1])),
    (lambda: CMAC(CMACConfig((-0.5,), (2.5,), 2, num_partitions=4, num_storage=64), 2,
                  initial_value=-4e307), np.array([[0.0], [1.0]])),
])
@pytest.mark.parametrize("reward, discount", [(1.7e308, 0.0), (1.7e308, 0.5), (1.5e308, 0.1)])
def test_td0_refuses_targets_that_overflow_leaving_the_values(make, x, reward, discount):
    approximator = make()
    before = approximator.predict(x)
    with pytest.raises(ValueError, match="nothing was changed"):
        td0_step(approximator, x, np.full(2, reward), discount, x[::-1], 1.0)
    np.testing.assert_array_equal(approximator.predict(x), before)


@pytest.mark.parametrize("target, rate", [([1.7e308, 0.0], 1.0), ([0.0, -1e308], 2.0)])
def test_tabular_update_that_overflows_changes_nothing(target, rate):
    values = TabularValues(3, 2, initial_value=-1e308)
    before = values.values.copy()
    with pytest.raises(ValueError, match="overflows"):
        values.update(np.array([0, 2]), np.array(target), rate)
    np.testing.assert_array_equal(values.values, before)


def test_td0_refuses_complex_rewards():
    with pytest.raises(TypeError, match="r_t"):
        td0_step(TabularValues(3, 2), np.array([0, 1]), np.ones(2) + 1j, 0.4, np.array([1, 2]),
                 0.1)
