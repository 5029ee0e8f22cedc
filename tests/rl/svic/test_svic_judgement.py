"""Judgement (b)'s greedy trials (`rl.svic.judgement`): they leave learning unchanged, and
n of them in a row must last."""

import dataclasses

import numpy as np

import tasks
from rl.svic import SVIC, SVICConfig, seed_streams
from tasks import rendering
from tasks.cartpole_logic import initial_angle


# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def _own(records, seed):
    return [r for r in records if r.seed == seed]


def test_greedy_trials_leave_the_learning_trials_unchanged():
    runs = {}
    for greedy in (True, False):
        config = SVICConfig(**{**SMALL.to_dict(), "greedy_trials": greedy,
                               "stop_when_balanced": False})
        learner = SVIC(config, [6, 8])
        learner.run()
        runs[greedy] = ([r[:7] for r in learner.records if r.seed == 6], learner.cmac.weights)
        assert (learner.records[0].greedy_steps > 0) == greedy
        assert greedy or all(r.greedy_steps == -1 for r in learner.records)
    assert runs[True][0] == runs[False][0]
    np.testing.assert_array_equal(runs[True][1], runs[False][1])


def test_judgement_b_needs_greedy_starts_trials_in_a_row_that_last():
    config = SVICConfig(time_limit=2.0, max_trials=15, greedy_starts=3, stop_when_balanced=False)
    members = {0: [], 2: []}        # each seed's greedy members, in order

    def load(domain, task, task_kwargs):
        env = tasks.load(domain, task, task_kwargs)
        for seed, recorded in members.items():
            if task_kwargs["random"] == seed_streams(seed)[1]:
                env = rendering.Recording(env)
                recorded.append(env)
        return env

    learner = SVIC(config, [0, 2], backend="environments", load=load)
    learner.run()
    one = SVIC(dataclasses.replace(config, greedy_starts=1), [0, 2])
    one.run()
    # greedy trials judge and change nothing: the learning trials are the same
    for seed in (0, 2):
        assert ([r[:7] for r in _own(learner.records, seed)]
                == [r[:7] for r in _own(one.records, seed)])
    batch = SVIC(config, [0, 2])
    batch.run()
    assert batch.records == learner.records
    lasted = 100                                    # 2 s of 0.02 s steps
    for seed, recorded in members.items():
        assert len(recorded) == 3
        # the starts of the seed's greedy stream, one after another
        stream = np.random.RandomState(seed_streams(seed)[1])
        judged = [r for r in _own(learner.records, seed) if r.greedy_steps >= 0]
        for k, record in enumerate(judged):
            # judgement k: trial k of each member, run side by side from the next starts
            trials = [member.trials[k] for member in recorded]
            run = 0
            for deciding, trial in enumerate(trials):   # in a row until one fails or 3 last
                assert trial[0].qpos[1] == initial_angle(stream)
                steps = len(trial) - 1
                run = run + 1 if steps == lasted else 0
                if run == 0:
                    break
            assert (record.greedy_steps, record.greedy_balanced) == (steps, run == 3)
            assert record.greedy_final_position == abs(trial[-1].qpos[0])
            assert record.greedy_peak_speed == max(     # |ẋ| over the trials up to it
                abs(state.qvel[0]) for trial in trials[:deciding + 1] for state in trial[1:])
        assert all(len(member.trials) == len(judged) for member in recorded)
        assert judged[-1].greedy_balanced
    # seed 0's greedy policy lasted from two starts and failed from the third
    assert [r.greedy_steps for r in _own(learner.records, 0)][4:6] == [67, lasted]
