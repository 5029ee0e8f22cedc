"""Batched evaluation of greedy policies from unseen starts (`rl.svic.evaluation`): step for step
the one-environment-at-a-time loop, its starts apart from training's, its inputs checked."""

import math

import numpy as np
import pytest

import tasks
from rl.svic import evaluation
from rl.experiments import training
from rl.svic.policy_files import PolicySet, weights_shape
from rl.svic import SVIC, SVICConfig, GreedyPolicy, cmac_weights, seed_streams

LIMIT = 3.0


def one_at_a_time(config, policy, start_seed, time_limit):
    """`policy` from the first episode of `tasks.load(..., random=start_seed)`:
    (steps, lasted the time limit)."""
    env = tasks.load("cartpole", config.task, {**config.task_kwargs(), "random": start_seed,
                                               "time_limit": time_limit})
    timestep, steps = env.reset(), 0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
    return steps, timestep.discount == 1.0 and steps == round(time_limit / 0.02)


@pytest.fixture(scope="module")
def trained():
    config = SVICConfig(max_trials=6, time_limit=LIMIT)
    learner = SVIC(config, [3, 8])
    learner.run()
    return PolicySet(config, learner.seeds, cmac_weights(learner.cmac).copy())


def random_policies(config, count, seed=0):
    weights = np.random.default_rng(seed).normal(0.0, 1.0, weights_shape(config, count))
    return PolicySet(config, tuple(range(count)), weights)


@pytest.mark.parametrize("kind", ["trained", "cart position", "mirror", "angle edges",
                                  "multiresolution"])
def test_batched_runs_equal_greedy_policies_on_their_own_environments(trained, kind):
    policies = {"trained": trained,
                "cart position": random_policies(SVICConfig(include_cart_position=True,
                                                            resolution=(3, 3, 3, 2)), 2),
                "mirror": random_policies(SVICConfig(include_cart_position=True, mirror=True,
                                                     resolution=(3, 3, 3, 2)), 2),
                "angle edges": random_policies(SVICConfig(
                    resolution=(4, 3, 3), mirror=True, angle_edges=(-0.02, 0.0, 0.02)), 2),
                "multiresolution": random_policies(SVICConfig(multiresolution="parallel",
                                                              num_levels=2), 2)}[kind]
    result = evaluation.evaluate(*policies, starts=4, time_limit=LIMIT)
    assert result.steps.shape == result.balanced.shape == (2, 4)
    for p, seed in enumerate(policies.seeds):
        policy = policies.policy(seed)
        for j, start in enumerate(result.start_seeds[p]):
            assert one_at_a_time(policies.config, policy, int(start), LIMIT) == (
                result.steps[p, j], result.balanced[p, j])
    np.testing.assert_array_equal(result.seconds, result.steps * 0.02)
    np.testing.assert_array_equal(result.share, result.balanced.mean(axis=1))
    if kind == "trained":
        assert len(set(result.steps.ravel())) > 1      # not all alike: the test sees actions


def test_given_starts_reproduce_the_one_at_a_time_evaluate(trained):
    rows = training.evaluate(trained.policies(), trained.config, episodes=3, time_limit=LIMIT)
    result = evaluation.evaluate(*trained, time_limit=LIMIT,
                                 start_seeds=[[10_000, 10_001, 10_002]] * 2)
    assert [r["steps"] for r in rows] == result.steps.ravel().tolist()
    assert [r["balanced"] for r in rows] == result.balanced.ravel().tolist()


def test_starts_are_the_seeds_own_and_none_of_training_s(trained):
    starts = evaluation.unseen_start_seeds(3, 50)
    assert starts == evaluation.unseen_start_seeds(3, 60)[:50]
    assert len(set(starts)) == 50
    assert not set(starts) & {seed_streams(s)[i] for s in range(64) for i in (0, 1)}
    assert not set(starts) & set(evaluation.unseen_start_seeds(4, 50))
    # policies of one seed run from the same starts, whatever the batch holds
    twice = PolicySet(trained.config, (3, 3, 8),
                      np.concatenate([trained.weights[..., :1, :, :], trained.weights],
                                     axis=-3))
    result = evaluation.evaluate(*twice, starts=3, time_limit=1.0)
    np.testing.assert_array_equal(result.start_seeds[0], result.start_seeds[1])
    np.testing.assert_array_equal(result.steps[0], result.steps[1])
    alone = evaluation.evaluate(trained.config, (8,), trained.weights[..., 1:, :, :],
                                starts=3, time_limit=1.0)
    np.testing.assert_array_equal(alone.steps[0], result.steps[2])


def test_progress_is_called_once_per_step_with_the_runs_it_stepped(trained):
    calls = []
    result = evaluation.evaluate(*trained, starts=2, time_limit=0.5, progress=calls.append)
    ends = result.steps.ravel()
    assert calls == [int((ends >= step).sum()) for step in range(1, ends.max() + 1)]
    assert sum(calls) == ends.sum() and result.time_limit == 0.5


@pytest.mark.parametrize("change, error, match", [
    ({"config": "chapter"}, TypeError, "config"),
    ({"seeds": [3]}, ValueError, "weights must have shape"),
    ({"seeds": [3, -1]}, ValueError, "seeds"),
    ({"seeds": 3}, TypeError, "seeds"),
    ({"weights": "heavy"}, TypeError, "weights"),
    ({"weights": np.full((2, 3, 64), math.nan)}, ValueError, "finite"),
    ({"starts": 0}, ValueError, "starts"),
    ({"starts": 2.5}, TypeError, "starts"),
    ({"time_limit": math.inf}, ValueError, "time_limit"),
    ({"time_limit": -1.0}, ValueError, "time_limit"),
    ({"start_seeds": [[1, 2]]}, ValueError, "start_seeds"),
    ({"start_seeds": [[1.5], [2.0]]}, TypeError, "start_seeds"),
    ({"start_seeds": [[-1], [2]]}, ValueError, "start_seeds"),
    ({"progress": 5}, TypeError, "progress"),
])
def test_bad_arguments_are_refused_by_name(trained, change, error, match):
    arguments = {"config": trained.config, "seeds": trained.seeds, "weights": trained.weights,
                 "time_limit": 0.2, **change}
    with pytest.raises(error, match=match):
        evaluation.evaluate(**arguments)


def test_a_policy_set_gives_each_seed_its_policy(trained):
    policy = trained.policy(8)
    assert isinstance(policy, GreedyPolicy)
    probe = {"state": np.array([0.02, 0.1, -0.3]), "cart_position": 0.0}
    np.testing.assert_array_equal(policy.action_values(probe),
                                  trained.policies()[8].action_values(probe))
    with pytest.raises(ValueError, match="seed 5"):
        trained.policy(5)


def test_run_from_starts_steps_any_controller_as_one_environment_would():
    """A bang-bang controller on the batch: each member as `tasks.load` of its start."""
    from tasks.cartpole_batch import CartPoleBatch
    from tasks.controllers import BangBang

    config, starts = SVICConfig(time_limit=LIMIT), [11, 12, 13, 14]
    controller = BangBang()
    sim = CartPoleBatch(config.task, len(starts), random=starts,
                        **{**config.task_kwargs(), "time_limit": LIMIT})
    calls = []

    def act(observation):
        calls.append(len(observation["state"]))
        return np.array([controller({k: v[i] for k, v in observation.items()})
                         for i in range(len(starts))])

    steps, balanced = evaluation.run_from_starts(sim, act)
    expected = [one_at_a_time(config, controller, s, LIMIT) for s in starts]
    assert steps.tolist() == [e[0] for e in expected]
    assert balanced.tolist() == [e[1] for e in expected] and calls
