"""Watching SVIC learn: a seed's state read tick by tick, streamed to a real view,
without changing what is learned."""

import math

import numpy as np
import pytest

import tasks
from live_helpers import free_port
from rl.svic import SVIC, SVICConfig
from rl.svic.watching import SeedStream
from tasks.cartpole_batch import CartPoleBatch
from tasks.live_process import ViewProcess

CONFIG = SVICConfig(max_trials=4, time_limit=1.0)


def test_a_member_state_is_its_dm_control_twins():
    batch = CartPoleBatch("balance", batch_size=3, random=[5, 6, 7])
    env = tasks.load("cartpole", "balance", {"random": 6})
    batch.reset()
    env.reset()
    actions = np.random.default_rng(0).integers(0, 3, 120)
    for step, action in enumerate(actions, 1):
        timestep = env.step(action)
        batch.step(np.full(3, action))
        state = batch.member_state(1)
        np.testing.assert_array_equal(state.qpos, env.physics.data.qpos)
        np.testing.assert_array_equal(state.qvel, env.physics.data.qvel)
        assert state.force == env.physics.data.ctrl[0] == (20.0, -20.0, 0.0)[action]
        assert state.steps == step
        if timestep.last():
            break
    assert timestep.last() and abs(state.qpos[1]) >= math.radians(12)
    with pytest.raises(ValueError, match="i must be an integer <= 2"):
        batch.member_state(3)


def watch(backend, seeds=(3, 4), run=1):
    """Every tick's `live_state` of seed `seeds[run]`, and the learner."""
    learner = SVIC(CONFIG, seeds=seeds, backend=backend)
    states = []
    records = list(learner.train(on_tick=lambda it: states.append(it.live_state(run))))
    assert len(states) == learner.ticks
    return states, records, learner


def test_live_states_follow_the_seeds_trials():
    states, records, _ = watch("batch")
    mine = [r for r in records if r.seed == 4]
    # a state per tick, from learning trial 1 on, each trial's steps counting up
    assert states[0].trial == 1 and not states[0].greedy and states[0].steps == 1
    for before, after in zip(states, states[1:]):
        same = (after.trial, after.greedy) == (before.trial, before.greedy)
        assert after.steps == (before.steps + 1 if same else after.steps)
    # a trial's last step moves the seed on within its tick: the last state shown is
    # the one before, so every state shown is upright within the failure angle, but
    # for the very last (seed 4 ends the run), which shows how its last trial ended
    learning_ends = [s for s, nxt in zip(states, states[1:])
                     if not s.greedy and (nxt.trial, nxt.greedy) != (s.trial, s.greedy)]
    assert [s.steps + 1 for s in learning_ends] == [r.steps for r in mine][:len(learning_ends)]
    assert all(abs(s.qpos[1]) < math.radians(12) for s in states[:-1])
    assert mine[-1].failed and abs(states[-1].qpos[1]) >= math.radians(12)
    assert (states[-1].trial, states[-1].steps) == (len(mine), mine[-1].steps)
    assert {s.trial for s in states} == set(range(1, len(mine) + 1))
    assert any(s.greedy for s in states)


def test_both_backends_show_the_same_states():
    batch, _, _ = watch("batch", seeds=[4], run=0)
    environments, _, _ = watch("environments", seeds=[4], run=0)
    assert len(batch) == len(environments)
    for a, b in zip(batch, environments):
        assert (a.trial, a.greedy, a.steps, a.force) == (b.trial, b.greedy, b.steps, b.force)
        np.testing.assert_array_equal(a.qpos, b.qpos)
        np.testing.assert_array_equal(a.qvel, b.qvel)


def test_streaming_a_seed_leaves_learning_as_it_was():
    plain = SVIC(CONFIG, seeds=[3, 4])
    plain.run()
    watched = SVIC(CONFIG, seeds=[3, 4])
    with ViewProcess(port=free_port()) as view:
        stream = SeedStream(view, watched, seed=4, fps=1000)
        watched.run(on_tick=stream)
    assert watched.records == plain.records
    np.testing.assert_array_equal(watched.cmac.weights, plain.cmac.weights)
    assert 0 < stream.frames <= watched.ticks


def test_stream_arguments_are_checked():
    learner = SVIC(CONFIG, seeds=[3, 4])
    with pytest.raises(ValueError, match=r"seed 9 is not one of the run's seeds \[3, 4\]"):
        SeedStream(None, learner, seed=9)
    with pytest.raises(ValueError, match="fps"):
        SeedStream(None, learner, seed=3, fps=0)
    with pytest.raises(TypeError, match="on_tick"):
        next(learner.train(on_tick=5))


def test_a_viewer_that_dies_leaves_learning_going():
    plain = SVIC(CONFIG, seeds=[3, 4])
    plain.run()
    watched = SVIC(CONFIG, seeds=[3, 4])
    with ViewProcess(port=free_port()) as view:
        view._child.kill()
        view._child.wait()
        stream = SeedStream(view, watched, seed=3)
        with pytest.warns(RuntimeWarning, match="stopped watching seed 3"):
            watched.run(on_tick=stream)
    assert watched.records == plain.records and stream.frames == 0
