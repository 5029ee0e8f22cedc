"""SVIC's on-policy targets beside Figure 1-3's max: SARSA and expected SARSA under the
ξ-greedy policy, as rules, in the learner (one step at a time against the rules), and
with the options, determinism and checkpoints."""

import dataclasses
import json

import numpy as np
import pytest

import tasks
from rl.common.io import save_bundle
from rl.svic import (SVIC, SVICConfig, expected_sarsa_td_error, greedy_probability,
                     policy_probabilities, sarsa_td_error, seed_streams, select_actions,
                     svic_td_error, td_target, trace_step)
from rl.svic.memory import ReturnQueue
from rl.svic.streams import BLOCK

SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def _own(records, seed):
    return [r for r in records if r.seed == seed]


# -- the rules -------------------------------------------------------------------


def test_sarsa_bootstraps_from_the_action_taken():
    q_t = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [4.0, 4.0, 0.0]])
    error = sarsa_td_error(np.array([0.2, 0.1, 0.0]), np.array([0.5, -1.0, 0.0]),
                           np.array([0.9, 0.0, 0.5]), q_t, np.array([0, 2, 2]))
    np.testing.assert_allclose(error, [0.5 + 0.9 * 1.0 - 0.2,    # not the max, 3
                                       -1.0 - 0.1,               # a failure bootstraps nothing
                                       0.5 * 0.0])


def test_policy_probabilities_by_hand_with_ties():
    q = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(policy_probabilities(q, 0.85), [
        [0.05, 0.85 + 0.05, 0.05],
        [0.85 / 2 + 0.05, 0.85 / 2 + 0.05, 0.05],       # two greedy actions share ξ
        [1 / 3, 1 / 3, 1 / 3]])
    np.testing.assert_allclose(policy_probabilities(q, np.array([1.0, 0.5, 0.0])), [
        [0.0, 1.0, 0.0], [0.25 + 1 / 6, 0.25 + 1 / 6, 1 / 6], [1 / 3, 1 / 3, 1 / 3]])
    np.testing.assert_allclose(policy_probabilities(np.array([[3.0, 1.0]]), 0.5), [[0.75, 0.25]])


def test_expected_sarsa_by_hand_and_at_the_ends_of_xi():
    q_t = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [0.0, 1.0, 0.5]])
    error = expected_sarsa_td_error(np.array([0.5, 0.0, 0.3]), np.array([0.0, 1.0, -1.0]),
                                    np.array([0.9, 0.5, 0.0]), q_t, 0.85)
    np.testing.assert_allclose(error, [
        0.9 * (0.9 * 1.0 + 0.05 * 0.5) - 0.5,
        1.0 + 0.5 * (2 * 0.475 * 2.0),
        -1.0 - 0.3])
    rng = np.random.default_rng(2000)
    q_t = rng.integers(0, 3, (50, 3)).astype(float)     # many ties
    args = (rng.normal(size=50), rng.normal(size=50), rng.uniform(size=50))
    np.testing.assert_allclose(expected_sarsa_td_error(args[0], args[1], args[2], q_t, 1.0),
                               svic_td_error(args[0], args[1], args[2], q_t))
    np.testing.assert_allclose(expected_sarsa_td_error(args[0], args[1], args[2], q_t, 0.0),
                               args[1] + args[2] * q_t.mean(axis=1) - args[0])


def test_td_target_names_the_rule_and_sarsa_falls_back_where_no_action_follows():
    q_t = np.array([[0.0, 1.0, 0.5], [0.0, 1.0, 0.5]])
    r_t, discount_t = np.array([1.0, 1.0]), np.array([0.5, 0.5])
    np.testing.assert_allclose(td_target("max", r_t, discount_t, q_t, 0.85), [1.5, 1.5])
    np.testing.assert_allclose(td_target("expected_sarsa", r_t, discount_t, q_t, 0.85),
                               1.0 + 0.5 * 0.925)
    np.testing.assert_allclose(td_target("sarsa", r_t, discount_t, q_t, 0.85, np.array([2, -1])),
                               [1.0 + 0.5 * 0.5, 1.0 + 0.5 * 0.925])
    with pytest.raises(ValueError, match="a_t"):
        td_target("sarsa", r_t, discount_t, q_t, 0.85)


@pytest.mark.parametrize("num_actions", [2, 3])
@pytest.mark.parametrize("xi", [0.0, 0.3, 0.85, 1.0])
def test_policy_probabilities_are_the_distribution_select_actions_draws_from(num_actions, xi):
    """Enumerates a grid of draws on which `select_actions` picks each action with
    exactly its probability: N midpoints for draws[:, 0] (ξ·N of them ≤ ξ) times M
    for draws[:, 1] (M a multiple of every tie count and of K)."""
    n, m = 20, 12
    first, second = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(m) + 0.5) / m)
    draws = np.stack([first.ravel(), second.ravel()], axis=1)
    # every pattern of ties: each q_i in {0, 1}
    patterns = np.array(np.meshgrid(*[[0.0, 1.0]] * num_actions)).reshape(num_actions, -1).T
    for q in patterns:
        actions, greedy = select_actions(np.tile(q, (len(draws), 1)), xi, draws)
        counts = np.bincount(actions, minlength=num_actions)
        np.testing.assert_allclose(counts / len(draws), policy_probabilities(q, xi),
                                   rtol=0, atol=1e-12, err_msg=str(q))
        np.testing.assert_array_equal(greedy, q[actions] == q.max())


def test_trace_step_by_hand_accumulating_and_replacing():
    # one run, K = 2 actions, M = 4 elements, P = 2 partitions; at x both partitions of
    # action 1 address element 2 (a hash collision), action 0's address elements 0, 3
    addresses = np.array([[[0, 3], [2, 2]]])
    start = np.array([[[0.5, 0.0, 0.0, 1.0], [0.0, 0.0, 0.8, 0.4]]])
    accumulating = start.copy()
    trace_step(accumulating, np.array([0.5]), addresses, np.array([1]))
    np.testing.assert_array_equal(accumulating, [[[0.25, 0.0, 0.0, 0.5],
                                                  [0.0, 0.0, 2.4, 0.2]]])
    replacing = start.copy()
    trace_step(replacing, np.array([0.5]), addresses, np.array([1]), replacing=True)
    # the other action's elements at x are cleared, the action taken's set to 1
    np.testing.assert_array_equal(replacing, [[[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.2]]])
    cut = start.copy()
    trace_step(cut, np.array([0.0]), addresses, np.array([0]), replacing=True)
    np.testing.assert_array_equal(cut, [[[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]]])


# -- the config ------------------------------------------------------------------


@pytest.mark.parametrize("change, match", [
    ({"target": "q"}, "target must be one of"),
    ({"target": "expected_sarsa", "trace": 0.5}, "trace"),
    ({"target": "sarsa", "replay_size": 10}, "replay"),
    ({"target": "sarsa", "replay_size": 10, "planning_updates": 1}, "Dyna"),
    ({"replacing_traces": True}, "replacing_traces needs traces"),
])
def test_config_refuses_what_does_not_fit(change, match):
    with pytest.raises(ValueError, match=match):
        SVICConfig(**change)


def test_config_writes_the_target_only_off_figure_1_3s():
    assert SVICConfig().target == "max" and "target" not in SVICConfig().to_dict()
    for config in (SVICConfig(target="sarsa", trace=0.8),
                   SVICConfig(target="expected_sarsa", replay_size=10, planning_updates=1,
                              return_steps=3, multiresolution="parallel")):
        data = json.loads(json.dumps(config.to_dict()))
        assert data["target"] == config.target and SVICConfig.from_dict(data) == config
    assert "replacing_traces" not in SVICConfig(trace=0.8).to_dict()
    replacing = SVICConfig(trace=0.8, replacing_traces=True)
    assert SVICConfig.from_dict(json.loads(json.dumps(replacing.to_dict()))) == replacing
    with pytest.raises(TypeError, match="replacing_traces must be a bool"):
        SVICConfig(trace=0.8, replacing_traces=1)


def test_n_step_returns_of_on_policy_targets_are_not_cut():
    queue = ReturnQueue(3, 1, 1, cut=False)
    for j, reward in enumerate((1.0, 2.0, 3.0)):
        queue.push(np.array([0]), np.array([[float(j)]]), np.array([0]), np.array([reward]),
                   np.array([0.5]), np.array([False]))     # exploratory: no cut all the same
    targets = []
    queue.update(np.array([True]), np.array([False]), np.array([[9.0]]),
                 lambda x: np.stack([x[:, 0], -x[:, 0]], axis=1),
                 lambda x, k, target, active: targets.append(target.copy()),
                 lambda q: q[:, 0] + 10.0)
    np.testing.assert_allclose(targets, [[1.0 + 0.5 * 2.0 + 0.25 * 3.0 + 0.125 * 19.0]])


# -- the learner, step by step against the rules -----------------------------------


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


def test_without_learning_every_target_takes_the_same_actions():
    """β = 0: the weights stay, so each target's trials show that it draws the same
    rows of the exploration stream in the same order."""
    runs = {}
    for target in ("max", "sarsa", "expected_sarsa"):
        learner = SVIC(dataclasses.replace(SMALL, learning_rate=0.0, target=target), [2, 4])
        learner.run()
        runs[target] = learner.records
    assert runs["max"] == runs["sarsa"] == runs["expected_sarsa"]
    assert len(runs["max"]) == 2 * SMALL.max_trials


# -- options, determinism, checkpoints -----------------------------------------------


@pytest.mark.parametrize("change", [
    {"target": "sarsa", "trace": 0.8},
    {"target": "max", "trace": 0.8, "replacing_traces": True},
    {"target": "expected_sarsa", "return_steps": 4},
    {"target": "sarsa", "return_steps": 3, "exploration_decay": 3.0, "decay_unit": "trials"},
])
def test_a_seed_gives_the_same_trials_alone_in_a_batch_and_on_dm_control(change):
    config = dataclasses.replace(SMALL, **change)
    alone = SVIC(config, [7])
    alone.run()
    for learner in (SVIC(config, [3, 7, 11]), SVIC(config, [7], backend="environments")):
        learner.run()
        assert _own(learner.records, 7) == alone.records
        np.testing.assert_array_equal(learner.cmac.weights[learner.seeds.index(7)],
                                      alone.cmac.weights[0])
    figure_1_3 = SVIC(dataclasses.replace(config, target="max", trace=0.0,
                                          replacing_traces=False), [7])
    figure_1_3.run()
    assert figure_1_3.records != alone.records and any(r.failed for r in alone.records)


@pytest.mark.parametrize("change", [
    {"target": "sarsa"}, {"target": "sarsa", "trace": 0.5},
    {"target": "sarsa", "trace": 0.5, "replacing_traces": True},
    {"target": "sarsa", "return_steps": 4},
    {"target": "expected_sarsa", "replay_size": 30, "replay_updates": 2},
    {"target": "expected_sarsa", "replay_size": 30, "planning_updates": 1},
    {"target": "sarsa", "multiresolution": "staged", "num_levels": 2, "level_steps": 100},
])
def test_checkpoint_resumes_exactly(tmp_path, change):
    config = SVICConfig(time_limit=2.0, max_trials=6, **change)
    whole = SVIC(config, [1, 2])
    whole.run()
    part = SVIC(config, [1, 2])
    for _ in range(150):
        part.step()
    resumed = SVIC.load(part.save(tmp_path / "ckpt"), config=config, seeds=[1, 2])
    assert resumed.records == part.records and resumed.ticks == 150
    resumed.run()
    assert resumed.records == whole.records
    np.testing.assert_array_equal(resumed.cmac.weights if config.multiresolution is None
                                  else resumed.cmac.levels[1].weights,
                                  whole.cmac.weights if config.multiresolution is None
                                  else whole.cmac.levels[1].weights)


def test_a_sarsa_checkpoint_keeps_the_next_action_and_checks_it(tmp_path):
    learner = SVIC(SVICConfig(time_limit=2.0, target="sarsa"), [1, 2])
    for _ in range(20):
        learner.step()
    path = learner.save(tmp_path / "ckpt")
    metadata = json.loads(path.read_text())
    arrays = dict(np.load(path.with_name(metadata["arrays"]["file"])))
    assert {"next_action", "next_greedy"} <= set(arrays)
    bad, _ = save_bundle(tmp_path / "bad", {k: v for k, v in metadata.items() if k != "arrays"},
                         {**arrays, "next_action": np.full_like(arrays["next_action"], 3)})
    with pytest.raises(ValueError, match="'next_action'"):
        SVIC.load(bad)
    figure_1_3 = SVIC(SVICConfig(time_limit=2.0), [1])
    figure_1_3.step()
    path = figure_1_3.save(tmp_path / "max")
    metadata = json.loads(path.read_text())
    assert "next_action" not in np.load(path.with_name(metadata["arrays"]["file"]))
