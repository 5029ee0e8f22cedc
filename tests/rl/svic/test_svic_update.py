"""SVIC's update toward its target (`rl.svic.update.CMACUpdate`): the learner steps as the
rules say, step by step, for every target and trace."""

import numpy as np
import pytest

import tasks
from rl.svic import (SVIC, SVICConfig, expected_sarsa_td_error, greedy_probability,
                     sarsa_td_error, seed_streams, select_actions, svic_td_error, td_target)
from rl.svic.streams import BLOCK
from rl.svic.trials import Trials
from rl.svic.update import CMACUpdate


def _reference(config, seed, ticks):
    """The weights after each of `ticks` learning steps of seed `seed`, by the rules
    alone: the learning member's environment, the seed's exploration stream (one row
    per action), one CMAC, and SARSA's k' chosen before the update (expected SARSA's
    next action after it, as Figure 1-3's)."""
    env = tasks.load("cartpole", config.task,
                     {**config.task_kwargs(), "random": seed_streams(seed)[0]})
    draws = seed_streams(seed)[2].random((BLOCK, 2))
    cmac = config.approximator(1)
    traces = np.zeros(cmac.weights.shape)
    beta, gamma = config.learning_rate, config.discount

    def xi(t):
        return greedy_probability(config.greedy_probability, config.exploration_decay, t)

    def choose(x, t):
        return select_actions(cmac.predict(x), xi(t), draws[t:t + 1])

    x = env.reset().observation["state"][None]
    k, greedy = choose(x, 0)
    out = []
    for t in range(ticks):
        step = env.step(int(k[0]))
        x_next = step.observation["state"][None]
        reward, discount = np.array([step.reward]), gamma * np.array([step.discount])
        q_next = cmac.predict(x_next)
        target = expected_sarsa_td_error(0.0, reward, discount, q_next, xi(t + 1))
        if config.target == "max":
            target = svic_td_error(0.0, reward, discount, q_next)
        if config.target == "sarsa" and not step.last():
            k_next, greedy_next = choose(x_next, t + 1)
            target = sarsa_td_error(0.0, reward, discount, q_next, k_next)
        if config.trace:
            error = target - cmac.predict(x)[0, k]
            # Watkins' cut after an exploratory action of Figure 1-3's max
            traces *= gamma * config.trace if greedy[0] or config.target != "max" else 0.0
            if config.replacing_traces:
                for i in range(config.num_actions):
                    traces[0, i, cmac.addresses(x)[0, i]] = 0.0
                traces[0, k[0], cmac.addresses(x)[0, k[0]]] = 1.0
            else:
                np.add.at(traces[0, k[0]], cmac.addresses(x)[0, k[0]], 1.0)
            cmac.weights = cmac.weights + beta * error[:, None, None] * traces
        else:
            cmac.update(x, target, beta, output=k)
        if step.last():
            x, traces[...] = env.reset().observation["state"][None], 0.0
            k, greedy = choose(x, t + 1)
        else:
            x = x_next
            k, greedy = (k_next, greedy_next) if config.target == "sarsa" else choose(x, t + 1)
        out.append(cmac.weights[0].copy())
    return out


@pytest.mark.parametrize("change", [
    {"target": "sarsa"}, {"target": "sarsa", "trace": 0.8},
    {"target": "sarsa", "trace": 0.8, "replacing_traces": True},
    {"target": "max", "trace": 0.8, "replacing_traces": True},
    {"target": "expected_sarsa"}, {"target": "expected_sarsa", "exploration_decay": 30.0}])
def test_the_learner_steps_as_the_rules_say(change):
    # 1 s trials: some fail, some are cut at the time limit (SARSA's expectation there)
    config = SVICConfig(time_limit=1.0, max_trials=100, greedy_trials=False,
                        stop_when_balanced=False, initial_value=-0.2, **change)
    learner = SVIC(config, [5])
    reference = _reference(config, 5, 200)
    for t, weights in enumerate(reference):
        learner.step()
        np.testing.assert_array_equal(learner.cmac.weights[0], weights, err_msg=f"tick {t}")
    assert any(r.failed for r in learner.records) and any(r.balanced for r in learner.records)


def test_an_update_moves_the_active_seeds_toward_their_target_only():
    config = SVICConfig(target="expected_sarsa", exploration_decay=50.0)
    cmac, twin = config.approximator(2), config.approximator(2)
    cmac.weights = twin.weights = np.random.default_rng(0).normal(size=cmac.weights.shape)
    trials = Trials(2)
    trials.learn_steps[:] = [3, 9]
    update = CMACUpdate(config, cmac, trials)
    x = np.array([[0.01, 0.1, -0.2], [-0.05, 0.3, 0.4]])
    x_next = np.array([[0.02, 0.2, -0.1], [1.0, 0.3, 0.4]])     # seed 1's θ outside the box
    actions, reward, discount = np.array([2, 0]), np.array([0.0, -1.0]), np.array([0.99, 0.0])
    active = np.array([True, False])
    q_next, clipped = update.td(x, actions, reward, discount, x_next, active)
    target = td_target("expected_sarsa", reward, discount, twin.predict(x_next),
                       greedy_probability(0.85, 50.0, [4, 10]))
    twin.update(x, target, config.learning_rate * active, output=actions)
    np.testing.assert_array_equal(cmac.weights, twin.weights)
    np.testing.assert_array_equal(q_next, twin.predict(x_next))
    np.testing.assert_array_equal(clipped, [False, True])
