"""SVIC (Figure 1-3) on the cart-pole: the rule, the learner's determinism, policy, checkpoints."""

import dataclasses
import json
import math
import os
import pathlib
import re
import signal
import subprocess
import sys

import numpy as np
import pytest

import tasks
from rl.ase_ace import observation_boxes
from rl.common.io import save_bundle
from rl.svic import (SVIC, SVICConfig, TrialRecord, cmac_inputs, fold, greedy_probability,
                     n_step_return, seed_streams, select_actions, svic_td_error, unfold_actions,
                     warp_angle)
from tasks import rendering
from tasks.cartpole_logic import initial_angle

# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def _own(records, seed):
    return [r for r in records if r.seed == seed]


def test_td_error_bootstraps_except_after_failure():
    q_t = np.array([[0.0, -0.5, -0.25], [0.0, -0.5, -0.25]])
    error = svic_td_error(np.array([-0.1, -0.1]), np.array([-1.0, 0.0]),
                          np.array([0.0, 0.9]), q_t - 0.2)
    np.testing.assert_allclose(error, [-1.0 + 0.1, 0.9 * -0.2 + 0.1])


def test_n_step_return_follows_greedy_actions_and_cuts_after_exploratory_ones():
    rewards = np.array([[0.0, 0.0, -1.0], [0.5, 1.0, 2.0], [0.5, 1.0, 2.0], [1.0, 7.0, 7.0]])
    discounts = np.array([[0.9, 0.9, 0.0], [0.9, 0.9, 0.9], [0.9, 0.9, 0.9], [0.9, 0.9, 0.9]])
    greedy = np.array([[True, True, True], [True, True, True], [True, False, True],
                       [True, True, True]])
    values = np.array([[5.0, 5.0, 5.0], [5.0, 4.0, 3.0], [5.0, 4.0, 3.0], [5.0, 4.0, 3.0]])
    bootstrap = np.array([10.0, 10.0, 10.0, 10.0])
    count = np.array([3, 3, 3, 1])
    np.testing.assert_allclose(n_step_return(rewards, discounts, greedy, values, bootstrap,
                                             count), [
        0.9 * 0.9 * -1.0,                       # a failure bootstraps nothing
        0.5 + 0.9 * (1.0 + 0.9 * (2.0 + 0.9 * 10.0)),
        0.5 + 0.9 * 4.0,                        # cut: k_1 explored, B_1 = max_i CMAC_i(x_1)
        1.0 + 0.9 * 10.0])                      # one queued: the one-step target


def test_n_step_updates_wait_for_n_steps_of_a_trial():
    config = SVICConfig(return_steps=5, initial_value=-0.5, greedy_trials=False)
    learner = SVIC(config, [3])
    start = learner.cmac.weights.copy()
    for _ in range(4):
        learner.step()
    np.testing.assert_array_equal(learner.cmac.weights, start)
    learner.step()      # the fifth: (x_0, k_0) moves toward γ^5 · (-0.5)
    assert (learner.cmac.weights != start).sum() == config.num_partitions
    one_step = SVIC(dataclasses.replace(config, return_steps=1), [3])
    one_step.step()
    assert (one_step.cmac.weights != start).sum() == config.num_partitions


def test_action_choice():
    q = np.array([[0.0, 1.0, 0.5], [2.0, 2.0, 0.0], [0.0, 1.0, 0.5]])
    actions, greedy = select_actions(q, 0.85, np.array([[0.1, 0.9], [0.5, 0.6], [0.9, 0.1]]))
    np.testing.assert_array_equal(actions, [1, 1, 0])   # greedy, tie broken, explored
    np.testing.assert_array_equal(greedy, [True, True, False])
    np.testing.assert_allclose(greedy_probability(0.85, None, [0, 10]), [0.85, 0.85])
    np.testing.assert_allclose(greedy_probability(0.85, 10.0, [0, 10, 1e9]),
                               [0.85, 1 - 0.075, 1.0], atol=1e-8)


def test_config_defaults_are_the_chapters_and_round_trip_as_json():
    config = SVICConfig()
    assert config.greedy_probability == 0.85 and config.num_storage == 64
    assert config.task == "balance" and config.time_limit == 600.0
    assert config.cmac_config().num_storage == 64 and config.cmac_config().num_dims == 3
    assert SVICConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    wide = SVICConfig(include_cart_position=True, resolution=(4, 4, 4, 2), collision_free=True,
                      lower=(-0.2, -2, -3), upper=(0.2, 2, 3))
    assert wide.cmac_config().num_dims == 4 and wide.cmac_config().collision_free


@pytest.mark.parametrize("change, error", [
    ({"greedy_probability": 1.5}, ValueError), ({"learning_rate": "0.1"}, TypeError),
    ({"discount": -0.1}, ValueError), ({"trace": 2.0}, ValueError),
    ({"max_trials": 0}, ValueError), ({"exploration_decay": 0.0}, ValueError),
    ({"decay_unit": "seconds"}, ValueError), ({"task": "swingup"}, ValueError),
    ({"time_limit": -1.0}, ValueError), ({"num_storage": 0}, ValueError),
    ({"include_cart_position": True}, ValueError), ({"greedy_trials": 1}, TypeError),
    ({"lower": (0.0, -2.0, -3.0), "upper": (0.0, 2.0, 3.0)}, ValueError),
    ({"level_ratio": 1.0}, ValueError), ({"multiresolution": "fine"}, ValueError),
    ({"replay_size": -1}, ValueError), ({"replay_size": 10, "trace": 0.5}, ValueError),
    ({"return_steps": 0}, ValueError), ({"return_steps": 2.0}, TypeError),
    ({"return_steps": 3, "trace": 0.5}, ValueError),
    ({"greedy_starts": 0}, ValueError), ({"greedy_starts": 2.0}, TypeError),
    ({"greedy_starts": 2, "greedy_trials": False}, ValueError),
    ({"mirror": 1}, TypeError), ({"mirror": True, "task": "goal"}, ValueError),
    ({"mirror": True, "replay_size": 10, "planning_updates": 1}, ValueError),
])
def test_config_validates(change, error):
    with pytest.raises(error):
        SVICConfig(**change)
    with pytest.raises(ValueError, match="unknown"):
        SVICConfig.from_dict({"xi": 0.85})


def test_n_step_seeds_are_the_same_alone_in_a_batch_and_on_dm_control():
    config = dataclasses.replace(SMALL, return_steps=4)
    alone = SVIC(config, [7])
    alone.run()
    for learner in (SVIC(config, [3, 7]), SVIC(config, [7], backend="environments")):
        learner.run()
        assert _own(learner.records, 7) == alone.records
        np.testing.assert_array_equal(learner.cmac.weights[learner.seeds.index(7)],
                                      alone.cmac.weights[0])
    one_step = SVIC(SMALL, [7])
    one_step.run()
    assert alone.records != one_step.records and any(r.failed for r in alone.records)


def test_a_seed_gives_the_same_trials_alone_in_any_batch_and_on_dm_control():
    alone = SVIC(SMALL, [7])
    alone.run()
    batch = SVIC(SMALL, [3, 7, 11], nthread=2)
    batch.run()
    other = SVIC(SMALL, [7, 5], nthread=1)
    other.run()
    single_env = SVIC(SMALL, [7], backend="environments")
    single_env.run()
    several_envs = SVIC(SMALL, [7, 5], backend="environments")
    several_envs.run()
    assert several_envs.records == other.records
    reference = _own(alone.records, 7)
    assert len(reference) == SMALL.max_trials or reference[-1].balanced
    assert any(r.failed for r in reference) and all(r.greedy_steps > 0 for r in reference)
    for learner in (batch, other, single_env):
        assert _own(learner.records, 7) == reference
    row = batch.seeds.index(7)
    np.testing.assert_array_equal(batch.cmac.weights[row], alone.cmac.weights[0])
    np.testing.assert_array_equal(single_env.cmac.weights[0], alone.cmac.weights[0])
    assert batch.clipped[row] == alone.clipped[0]
    # and the records are complete and consistent
    for record in reference:
        assert record.failed != record.balanced
        assert record.balanced == (record.steps == 100)
        assert record.peak_speed >= 0 and record.final_position >= 0
    assert json.loads(json.dumps([r.as_dict() for r in reference]))


def test_a_time_limit_is_not_a_failure_and_balancing_stops_a_seed():
    config = SVICConfig(time_limit=0.2, max_trials=20)
    learner = SVIC(config, [0, 1])
    records = list(learner.train())
    assert records == learner.records
    for seed, summary in zip(learner.seeds, learner.summary()):
        own = _own(records, seed)
        # 0.2 s = 10 steps: the first trial already lasts the time limit
        assert own[0].balanced and not own[0].failed and own[0].steps == 10
        assert summary["failures"] == 0 and summary["balanced_trial"] == 1
        assert len(own) == (summary["greedy_balanced_trial"] or config.max_trials)


def test_options_run_and_differ_from_the_chapters_rule():
    base = SVIC(SMALL, [2])
    base.run()
    for change in ({"trace": 0.8}, {"exploration_decay": 100.0},
                   {"exploration_decay": 3.0, "decay_unit": "trials"},
                   {"include_cart_position": True, "resolution": (4, 4, 4, 2)},
                   {"collision_free": True, "num_partitions": 1},
                   {"replay_size": 50, "replay_updates": 2},
                   {"replay_size": 50, "replay_updates": 0, "planning_updates": 2}):
        learner = SVIC(SVICConfig(**{**SMALL.to_dict(), **change}), [2])
        learner.run()
        assert learner.records and learner.records != base.records, change


def test_inputs_outside_the_box_clip_to_its_edge():
    learner = SVIC(SMALL, [4])
    learner.run()
    policy = learner.policy(0)
    upper = np.array(SMALL.upper)
    inside = {"state": upper, "cart_position": 0.0}
    outside = {"state": upper * np.array([1.0, 50.0, 3.0]), "cart_position": 0.0}
    np.testing.assert_array_equal(policy.action_values(inside), policy.action_values(outside))
    assert learner.clipped[0] > 0
    assert learner.clipped[0] == learner.records[-1].clipped


@pytest.mark.parametrize("mirror", [False, True])
def test_the_greedy_policy_drives_a_dm_control_environment(mirror):
    # a layout whose greedy trials all fail within 20 s: the last one ran on the final weights
    config = SVICConfig(time_limit=20.0, max_trials=5, resolution=(4, 4, 4), mirror=mirror)
    learner = SVIC(config, [9])
    learner.run()
    last = learner.records[-1]
    assert last.greedy_steps > 0
    policy = learner.policy(0)
    # the greedy trials ran on the member seeded with the seed's second stream:
    # the same environment, reset as often, starts the last one from its state
    env = tasks.load("cartpole", "balance",
                     task_kwargs={**config.task_kwargs(), "random": seed_streams(9)[1]})
    for _ in range(sum(r.greedy_steps >= 0 for r in learner.records)):
        timestep = env.reset()
    steps = 0
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
        steps += 1
    assert steps == last.greedy_steps
    assert policy(timestep) in (0, 1, 2)


@pytest.mark.parametrize("change", [{"trace": 0.5}, {"return_steps": 4}, {"greedy_starts": 3},
                                    {"mirror": True},
                                    {"replay_size": 30, "replay_updates": 2},
                                    {"replay_size": 30, "planning_updates": 1}])
def test_checkpoint_resumes_exactly(tmp_path, change):
    config = SVICConfig(time_limit=2.0, max_trials=6, **change)
    whole = SVIC(config, [1, 2])
    whole.run()
    part = SVIC(config, [1, 2])
    for _ in range(150):
        part.step()
    path = part.save(tmp_path / "ckpt")
    resumed = SVIC.load(path, config=config, seeds=[1, 2], nthread=1)
    assert resumed.records == part.records and resumed.ticks == 150
    resumed.run()
    assert resumed.records == whole.records
    np.testing.assert_array_equal(resumed.cmac.weights, whole.cmac.weights)


def test_a_checkpoint_within_a_judgement_resumes_exactly(tmp_path):
    # seed 0 is 115 ticks in with one of its 3 greedy trials over, the others going
    config = SVICConfig(time_limit=2.0, max_trials=6, greedy_starts=3, mirror=True)
    whole = SVIC(config, [0, 7])
    whole.run()
    part = SVIC(config, [0, 7])
    for _ in range(115):
        part.step()
    ended = part.judgement.ended.reshape(2, 3)[0]
    assert part.live_state(0).greedy and ended.any() and not ended.all()
    resumed = SVIC.load(part.save(tmp_path / "ckpt"), config=config, seeds=[0, 7])
    for got, expected in zip(resumed.live_state(0), part.live_state(0)):
        np.testing.assert_array_equal(got, expected)
    resumed.run()
    assert resumed.records == whole.records
    np.testing.assert_array_equal(resumed.cmac.weights, whole.cmac.weights)


def test_mismatched_or_corrupted_checkpoints_are_refused(tmp_path):
    learner = SVIC(SMALL, [1, 2])
    for _ in range(20):
        learner.step()
    path = learner.save(tmp_path / "ckpt")
    with pytest.raises(ValueError, match="'config'.*learning_rate"):
        SVIC.load(path, config=SVICConfig(**{**SMALL.to_dict(), "learning_rate": 0.2}))
    with pytest.raises(ValueError, match="'seeds'"):
        SVIC.load(path, seeds=[1, 3])
    metadata = json.loads(path.read_text())
    for field, value in (("generators", metadata["generators"][:1]), ("ticks", -1),
                         ("records", [{"seed": 1}]), ("kind", "CMAC")):
        bad = tmp_path / f"bad_{field}.json"
        bad.write_text(json.dumps({**metadata, field: value}))
        with pytest.raises(ValueError, match=f"'{field}'"):
            SVIC.load(bad)
    arrays = dict(np.load(path.with_name(metadata["arrays"]["file"])))
    for field, value in (("hashes", arrays["hashes"] + np.uint64(1)),
                         ("weights", arrays["weights"][:1]),
                         ("phase", np.full_like(arrays["phase"], 7))):
        bad, _ = save_bundle(tmp_path / f"bad_{field}", {k: v for k, v in metadata.items()
                                                      if k != "arrays"},
                          {**arrays, field: value})
        with pytest.raises(ValueError, match=f"'{field}'"):
            SVIC.load(bad)
    npz = path.with_name(metadata["arrays"]["file"])
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(ValueError, match="ckpt"):
        SVIC.load(path)


def test_a_killed_run_resumes_to_the_same_results(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(_KILLED_RUN)
    env = {**os.environ, "PYTHONHASHSEED": "0"}

    def run(directory, kill_at=None):
        """The script to its end, or SIGKILLed once it has emitted `kill_at` records
        (it waits there, so the kill lands before its end on any machine)."""
        command = [sys.executable, str(script), str(directory)]
        if kill_at is None:
            assert subprocess.run(command, env=env, timeout=300).returncode == 0
            return
        with subprocess.Popen(command + [str(kill_at)], env=env, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) as process:
            assert process.stdout.readline() == "waiting\n"
            os.kill(process.pid, signal.SIGKILL)
            assert process.wait(timeout=60) == -signal.SIGKILL

    whole, killed = tmp_path / "whole", tmp_path / "killed"
    run(whole)
    run(killed, kill_at=37)     # of 60 records, past a few checkpoints
    assert not (killed / "results.json").exists()
    completed = json.loads((killed / "ckpt.json").read_text())["records"]
    assert 0 < len(completed) < 37
    run(killed)
    results = json.loads((killed / "results.json").read_text())
    assert results == json.loads((whole / "results.json").read_text())
    assert completed == results["records"][:len(completed)]


_KILLED_RUN = '''
import json, pathlib, sys
from rl.common.io import write_json_atomic
from rl.svic import SVIC, SVICConfig

directory = pathlib.Path(sys.argv[1])
kill_at = int(sys.argv[2]) if len(sys.argv) > 2 else None
config = SVICConfig(time_limit=3.0, max_trials=15, stop_when_balanced=False)
checkpoint = directory / "ckpt"
if (directory / "ckpt.json").exists():
    learner = SVIC.load(checkpoint, config=config, seeds=range(4))
else:
    learner = SVIC(config, range(4))
for count, record in enumerate(learner.train(checkpoint=checkpoint, checkpoint_every=100), 1):
    if count == kill_at:
        print("waiting", flush=True)
        sys.stdin.read()        # until the test kills this process
write_json_atomic(directory / "results.json",
                  {"records": [r.as_dict() for r in learner.records],
                   "weights": learner.cmac.weights.tolist()})
'''


def test_multiresolution_cmacs_learn_in_place_of_vanilla(tmp_path):
    for kind in ("staged", "parallel"):
        config = SVICConfig(**{**SMALL.to_dict(), "multiresolution": kind, "num_levels": 2,
                               "resolution": (2, 2, 2), "level_steps": 200})
        learner = SVIC(config, [2, 3])
        for _ in range(300):
            learner.step()
        path = learner.save(tmp_path / kind)
        resumed = SVIC.load(path)
        learner.run(), resumed.run()
        assert resumed.records == learner.records and len(learner.records) >= 2
        assert learner.policy(1)(tasks.load("cartpole", "balance").reset().observation) in (0, 1, 2)
    with pytest.raises(ValueError, match="vanilla"):
        SVICConfig(multiresolution="staged", trace=0.5)


def test_dynas_model_learns_the_dynamics():
    config = SVICConfig(**{**SMALL.to_dict(), "replay_size": 100, "planning_updates": 1})
    learner = SVIC(config, [5])
    learner.run()
    model = learner.model()[0]                   # (K, d+1, d)
    # near upright over 0.02 s: θ' − θ ≈ 0.02 θ̇, and pushing +F speeds the cart up
    np.testing.assert_allclose(model[:, 1, 0], 0.02, rtol=0.2)
    assert model[0, 3, 2] > 0.3 > -0.3 > model[1, 3, 2]
    with pytest.raises(ValueError, match="Dyna"):
        SVICConfig(planning_updates=1)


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


def test_the_mirror_is_a_symmetry_of_the_cart_pole_in_mujoco():
    # the premise of `mirror`: from −(θ, θ̇, ẋ, x) the other push gives the mirrored states
    kwargs = {"random": 0, "track_limit": 2.4}
    right, left = tasks.load("cartpole", "balance", kwargs), tasks.load("cartpole", "balance", kwargs)
    for env, sign in ((right, 1.0), (left, -1.0)):
        env.reset()
        with env.physics.reset_context():
            env.physics.data.qpos[:] = sign * np.array([0.7, 0.05])     # x, θ
            env.physics.data.qvel[:] = sign * np.array([-0.4, 0.3])     # ẋ, θ̇
    for k in (0, 0, 1, 2, 1, 0, 2, 2):
        a, b = right.step(k), left.step(int(unfold_actions(k, True)))
        np.testing.assert_allclose(b.observation["state"], -a.observation["state"], atol=1e-12)
        np.testing.assert_allclose(b.observation["cart_position"], -a.observation["cart_position"],
                                   atol=1e-12)
        assert a.reward == b.reward


def test_fold_maps_the_half_with_theta_below_zero_onto_the_other():
    x = np.array([[0.1, 1.0, -2.0, 0.5], [-0.1, 1.0, -2.0, 0.5], [0.0, -1.0, 1.0, 1.0]])
    folded, flipped = fold(x, True)
    assert flipped.tolist() == [False, True, False]
    np.testing.assert_array_equal(folded, [x[0], -x[1], x[2]])
    np.testing.assert_array_equal(fold(folded[1:2] * -1, True)[0], folded[1:2])
    unchanged, none = fold(x, False)
    np.testing.assert_array_equal(unchanged, x)
    assert not none.any()
    np.testing.assert_array_equal(unfold_actions([0, 1, 2], True), [1, 0, 2])  # +F, −F, none
    np.testing.assert_array_equal(unfold_actions([0, 1, 2], [False, True, False]), [0, 0, 2])


def test_a_mirrored_learner_acts_alike_from_either_side():
    config = SVICConfig(time_limit=2.0, max_trials=6, mirror=True, include_cart_position=True,
                        track_limit=2.4, resolution=(3, 3, 3, 3), offsets="asymmetric")
    alone = SVIC(config, [5])
    alone.run()
    batch = SVIC(config, [2, 5])
    batch.run()
    on_dm_control = SVIC(config, [5], backend="environments")
    on_dm_control.run()
    assert _own(batch.records, 5) == alone.records == on_dm_control.records
    np.testing.assert_array_equal(batch.cmac.weights[1], alone.cmac.weights[0])
    unfolded = SVIC(dataclasses.replace(config, mirror=False), [5])
    unfolded.run()
    assert unfolded.records != alone.records
    policy = alone.policy(0)
    states = np.random.default_rng(0).uniform(-1, 1, (200, 4)) * [0.2, 2.0, 3.0, 2.4]
    acted = set()
    for state in states:
        right = policy({"state": state[:3], "cart_position": state[3]})
        left = policy({"state": -state[:3], "cart_position": -state[3]})
        assert left == unfold_actions(right, True)
        acted.add(right)
    assert len(acted) > 1


# pole.c's boxes (rl.ase_ace): θ at 0, ±1°, ±6° of ±12°, θ̇ at ±50°/s, ẋ at ±0.5 m/s, x at ±0.8 m
POLE_C_BOXES = SVICConfig(include_cart_position=True, resolution=(6, 3, 3, 3), num_partitions=1,
                          collision_free=True, track_limit=2.4, num_actions=2, force=10.0,
                          lower=(-math.radians(12), -math.radians(150), -1.5),
                          upper=(math.radians(12), math.radians(150), 1.5),
                          angle_edges=tuple(math.radians(d) for d in (-6, -1, 0, 1, 6)))


def test_angle_edges_give_the_tabular_cmac_pole_c_s_boxes():
    states = np.random.default_rng(0).uniform(-1, 1, (20_000, 4)) * [
        math.radians(12), math.radians(150), 1.5, 2.4]
    observation = {"state": states[:, :3], "cart_position": states[:, 3]}
    x, _ = cmac_inputs(POLE_C_BOXES, observation)
    boxes = observation_boxes(observation).tolist()

    def pairs(x):
        elements = POLE_C_BOXES.approximator(1).addresses(x[None])[0, :, 0, 0]   # action 0
        return set(zip(elements.tolist(), boxes))

    # one storage element per box and one box per element: the same partition of states
    assert len(pairs(x)) == len({e for e, _ in pairs(x)}) == len(set(boxes)) == 162
    even = cmac_inputs(dataclasses.replace(POLE_C_BOXES, angle_edges=()), observation)[0]
    assert len(pairs(even)) > 162                      # even regions are not pole.c's


def test_warp_angle_maps_the_edges_onto_even_boundaries():
    x = np.array([[-1.0, 5.0], [-0.2, 5.0], [0.0, 5.0], [0.1, 5.0], [0.6, 5.0], [3.0, 5.0]])
    warped = warp_angle(x, (-0.2, 0.1), -1.0, 2.0)       # regions [-1, 0), [0, 1), [1, 2]
    np.testing.assert_allclose(warped[:, 0], [-1.0, 0.0, 2 / 3, 1.0, 1 + 0.5 / 1.9, 2.0])
    np.testing.assert_array_equal(warped[:, 1], x[:, 1])
    assert warp_angle(x, (), -1.0, 2.0) is x
    assert x[1, 0] == -0.2                               # the input is left as it was


@pytest.mark.parametrize("edges, error, words", [
    ((0.1,), ValueError, "resolution[0] - 1"), ((0.1, -0.1), ValueError, "increase"),
    ((0.0, 0.3), ValueError, "increase"), (("a", "b"), TypeError, "real"),
    (0.1, TypeError, "tuple")])
def test_bad_angle_edges_are_refused(edges, error, words):
    with pytest.raises(error, match=re.escape(words)):
        SVICConfig(angle_edges=edges)
    with pytest.raises(ValueError, match="Dyna"):
        SVICConfig(angle_edges=(-0.05, 0.05), replay_size=10, planning_updates=2)


def test_angle_edges_reach_the_learner_its_policy_and_its_json():
    config = dataclasses.replace(POLE_C_BOXES, time_limit=2.0, max_trials=4,
                                 greedy_probability=1.0, trace=0.9, target="sarsa")
    assert "angle_edges" not in SVICConfig().to_dict()
    assert SVICConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    warped = SVIC(config, [1, 4])
    warped.run()
    even = SVIC(dataclasses.replace(config, angle_edges=()), [1, 4])
    even.run()
    assert warped.records != even.records
    alone = SVIC(config, [4])
    alone.run()
    assert _own(warped.records, 4) == alone.records


def test_initial_weights_and_offsets_reach_the_cmacs():
    learner = SVIC(SVICConfig(initial_value=-0.5, offsets="asymmetric", time_limit=1.0), [3])
    np.testing.assert_allclose(learner.cmac.predict(np.zeros((1, 3))), -0.5)
    assert learner.cmac.config.offsets == "asymmetric"
    assert SVICConfig.from_dict(SVICConfig(initial_value=-1.0).to_dict()).initial_value == -1.0


@pytest.mark.parametrize("change, error", [
    ({"initial_value": "0"}, TypeError), ({"initial_value": float("nan")}, ValueError),
    ({"initial_value": 1e300}, ValueError), ({"offsets": "diagonal"}, ValueError),
    ({"initial_value": -1.0, "multiresolution": "staged"}, ValueError)])
def test_bad_initial_weights_or_offsets_are_refused(change, error):
    with pytest.raises(error):
        SVICConfig(**change)


def test_barto_task_two_pushes_of_ten_newtons():
    """SVIC on Barto's task: one CMAC per push, the same trials on either backend,
    and the 1983 Euler integration on the batch only."""
    config = SVICConfig(num_actions=2, force=10.0, track_limit=2.4, max_trials=3,
                        time_limit=2.0, include_cart_position=True, resolution=(3, 3, 3, 3))
    learner = SVIC(config, [4])
    assert learner.cmac.predict(np.zeros((1, 4))).shape == (1, 2)
    learner.run()
    twin = SVIC(config, [4], backend="environments")
    twin.run()
    assert twin.records == learner.records and len(learner.records) == 3
    env = tasks.load("cartpole", "balance", {**config.task_kwargs(), "random": 0})
    assert env.action_spec().num_values == 2 and env.task.config.force == 10.0
    euler = SVICConfig(**{**config.to_dict(), "integrator": "euler"})
    by_euler = SVIC(euler, [4])
    by_euler.run()
    assert [r.steps for r in by_euler.records] != [r.steps for r in learner.records]
    with pytest.raises(ValueError, match="integrator"):
        SVIC(euler, [4], backend="environments")
    with pytest.raises(ValueError, match="integrator"):
        SVICConfig(integrator="leapfrog")
    with pytest.raises(ValueError, match="num_actions"):
        SVICConfig(num_actions=1)
