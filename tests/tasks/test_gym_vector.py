"""The cart-pole ids' native vector environment: what SyncVectorEnv over the single
ids returns, bit for bit, in every autoreset mode; bad input refused, nothing moved."""

import importlib.util
import pathlib

import gymnasium
from gymnasium.vector import AutoresetMode
import numpy as np
import pytest

import tasks
from gym_helpers import assert_identical
from tasks.gym_vector import CartPoleVectorEnv

ROOT = pathlib.Path(__file__).resolve().parents[2]
CARTPOLE_IDS = [tasks.gym.IDS["cartpole", name]
                for name in ("balance", "balance_continuous", "goal", "barto")]
MODES = list(AutoresetMode)
# episodes that end within a test: failure at 4°, truncation after 0.3 s (15 steps)
QUICK = {"time_limit": 0.3, "failure_angle_degrees": 4.0}
NUM_ENVS = 3


def _pair(env_id, mode, num_envs=NUM_ENVS, **kwargs):
    ours = gymnasium.make_vec(env_id, num_envs=num_envs, autoreset_mode=mode, **kwargs)
    peer = gymnasium.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync",
                              vector_kwargs={"autoreset_mode": mode}, **kwargs)
    return ours, peer


def _same_state(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("observation", tasks.gym.OBSERVATIONS)
@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_the_vector_env_is_sync_vector_env_bit_for_bit(env_id, mode, observation):
    ours, peer = _pair(env_id, mode, observation=observation, **QUICK)
    assert type(ours.unwrapped) is CartPoleVectorEnv
    assert ours.metadata["autoreset_mode"] is mode is peer.metadata["autoreset_mode"]
    for name in ("single_observation_space", "single_action_space", "observation_space",
                 "action_space"):
        assert getattr(ours, name) == getattr(peer, name), name
    assert ours.metadata["render_fps"] == peer.metadata["render_fps"] == 50
    rng = np.random.default_rng(0)
    assert_identical(ours.reset(seed=5), peer.reset(seed=5), "reset")
    ends = {"terminated": 0, "truncated": 0}
    for t in range(90):
        actions = rng.integers(0, ours.single_action_space.n, NUM_ENVS)
        result = ours.step(actions)
        assert_identical(result, peer.step(actions), f"step {t}")
        _, _, terminations, truncations, infos = result
        ends["terminated"] += terminations.sum()
        ends["truncated"] += truncations.sum()
        ended = terminations | truncations
        if mode is AutoresetMode.SAME_STEP:
            assert set(infos) == ({"final_obs", "_final_obs", "final_info", "_final_info"}
                                  if ended.any() else set())
        if mode is AutoresetMode.DISABLED and ended.any():
            seeds = [100 + t if e else None for e in ended] if t % 2 else None
            assert_identical(ours.reset(seed=seeds, options={"reset_mask": ended}),
                             peer.reset(seed=seeds, options={"reset_mask": ended}), "mask")
        if t == 40:     # a partial reset mid-episode, and seeds that leave some streams be
            mask = np.array([True, False, True])
            assert_identical(ours.reset(seed=[7, None, None], options={"reset_mask": mask}),
                             peer.reset(seed=[7, None, None], options={"reset_mask": mask}))
        if t == 70:
            assert_identical(ours.reset(seed=[None, 3, None]),
                             peer.reset(seed=[None, 3, None]), "list seed")
    assert ends["terminated"] >= 3 and ends["truncated"] >= 1, ends
    ours.close(), peer.close()


def test_every_cartpole_id_has_the_vector_entry_point_and_the_tabular_ids_none():
    for (domain, _), env_id in tasks.gym.IDS.items():
        expected = "tasks.gym_vector:CartPoleVectorEnv" if domain == "cartpole" else None
        assert gymnasium.spec(env_id).vector_entry_point == expected
    envs = gymnasium.make_vec("tasks/CartPoleBarto-v0", num_envs=4)
    assert envs.action_space == gymnasium.spaces.MultiDiscrete([2] * 4)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP     # the default
    assert envs.unwrapped.batch.config.track_limit == 2.4
    assert envs.spec.kwargs["num_envs"] == 4


def test_next_step_autoreset_ignores_the_action_and_restarts_with_reward_zero():
    envs = CartPoleVectorEnv(2, failure_angle_degrees=1.0)
    first, _ = envs.reset(seed=0)
    terminations = np.zeros(2, bool)
    while not terminations[0]:
        _, rewards, terminations, _, _ = envs.step(np.zeros(2, int))
    assert rewards[0] == -1.0
    observations, rewards, terminations, truncations, _ = envs.step(np.array([1, 0]))
    assert rewards[0] == 0.0 and not terminations[0] and not truncations[0]
    assert abs(observations["state"][0, 0]) <= np.radians(0.1) and observations["state"][0, 1] == 0


def test_an_unseeded_reset_draws_fresh_seeds_and_a_seed_brings_them_back():
    a, b = CartPoleVectorEnv(4), CartPoleVectorEnv(4)
    assert not np.array_equal(a.reset()[0]["state"], b.reset()[0]["state"])
    assert_identical(a.reset(seed=9), b.reset(seed=9))
    assert_identical(a.reset(), b.reset())          # unseeded: the streams go on alike


BAD_ACTIONS = [[0, 1], [[0], [1], [2]], 0, ["a", "b", "c"], [0.5, 1, 2], [True, False, True],
               [0, 1, 3], [-1, 0, 0], None]


@pytest.mark.parametrize("env_id", [CARTPOLE_IDS[0], CARTPOLE_IDS[3]])
def test_bad_actions_raise_value_error_and_no_sub_environment_moves(env_id):
    envs = gymnasium.make_vec(env_id, num_envs=NUM_ENVS)
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        envs.step(np.zeros(NUM_ENVS, int))
    envs.reset(seed=0)
    envs.step(np.array([0, 1, 0]))
    before = envs.unwrapped.batch.get_state()
    bad = BAD_ACTIONS + ([[0, 1, 2]] if env_id == CARTPOLE_IDS[3] else [])
    for actions in bad:
        with pytest.raises(ValueError, match="actions"):
            envs.step(actions)
        assert _same_state(envs.unwrapped.batch.get_state(), before), actions
    assert envs.step(np.array([0, 1, 0]))[0] in envs.observation_space


def test_disabled_autoreset_refuses_to_step_an_ended_sub_environment():
    envs = CartPoleVectorEnv(2, failure_angle_degrees=1.0, autoreset_mode="Disabled")
    envs.reset(seed=0)
    ended = np.zeros(2, bool)
    while not ended.any():
        _, _, terminations, truncations, _ = envs.step(np.array([0, 0]))
        ended = terminations | truncations
    before = envs.batch.get_state()
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset_mask"):
        envs.step(np.array([0, 0]))
    assert _same_state(envs.batch.get_state(), before)
    envs.reset(options={"reset_mask": ended})
    envs.step(np.array([0, 0]))


@pytest.mark.parametrize("num_envs, error", [(0, ValueError), (-3, ValueError),
                                             (2.5, TypeError), (2.0, TypeError),
                                             ("4", TypeError), (True, TypeError)])
def test_num_envs_must_be_a_positive_integer(num_envs, error):
    for make in (CartPoleVectorEnv,
                 lambda n: gymnasium.make_vec("tasks/CartPoleGoal-v0", num_envs=n)):
        with pytest.raises(error, match="num_envs") as raised:
            make(num_envs)
        assert "\n" not in str(raised.value)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"task": "swing_up"}, ValueError, "task"), ({"render_mode": "human"}, ValueError, "render"),
    ({"width": 0}, ValueError, "width"), ({"height": 10**4}, ValueError, "height"),
    ({"camera_id": "overhead"}, ValueError, "camera"), ({"camera_id": 1.5}, TypeError, "camera"),
    ({"autoreset_mode": "Sometimes"}, ValueError, "autoreset_mode"),
    ({"time_limit": -1}, ValueError, "time_limit"), ({"force": 0}, ValueError, "force"),
    ({"nthread": -1}, ValueError, "nthread"),
    ({"visualize_reward": True}, ValueError, "sync"), ({"visualize_reward": 1}, TypeError,
                                                       "visualize_reward"),
    ({"observation": "flat"}, ValueError, "observation must be one of"),
])
def test_bad_settings_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        CartPoleVectorEnv(2, **kwargs)


@pytest.mark.parametrize("seed, options, error, match", [
    (-1, None, ValueError, "seed"), (2**32 - 2, None, ValueError, "seed"),
    (1.5, None, TypeError, "seed"), (True, None, TypeError, "seed"), ("0", None, TypeError, "seed"),
    ([0, 1], None, ValueError, "seed"), ([0, -1, 2], None, ValueError, "seed"),
    (None, {"state": 1}, ValueError, "option"),
    (None, {"reset_mask": [True, True, True]}, TypeError, "reset_mask"),
    (None, {"reset_mask": np.ones(2, bool)}, ValueError, "reset_mask"),
    (None, {"reset_mask": np.ones(3, int)}, TypeError, "reset_mask"),
    (None, {"reset_mask": np.zeros(3, bool)}, ValueError, "reset_mask"),
])
def test_bad_reset_arguments_are_refused_and_change_nothing(seed, options, error, match):
    envs = CartPoleVectorEnv(NUM_ENVS)
    envs.reset(seed=0)
    before = envs.batch.get_state()
    with pytest.raises(error, match=match):
        envs.reset(seed=seed, options=options)
    assert _same_state(envs.batch.get_state(), before)


def test_seeds_reach_the_random_state_limit_and_a_first_reset_resets_all():
    envs = CartPoleVectorEnv(NUM_ENVS)
    with pytest.raises(gymnasium.error.ResetNeeded, match="first reset"):
        envs.reset(options={"reset_mask": np.array([True, False, True])})
    envs.reset(seed=2**32 - NUM_ENVS)
    envs.reset(options={"reset_mask": np.ones(NUM_ENVS, bool)})


def test_renders_the_single_ids_frames():
    kwargs = dict(render_mode="rgb_array", width=64, height=48, failure_angle_degrees=2.0)
    ours, peer = _pair("tasks/CartPoleBalance-v0", AutoresetMode.NEXT_STEP, 2, **kwargs)
    for envs in (ours, peer):
        envs.reset(seed=0)
        for _ in range(6):                  # past a failure: one sub-environment resets
            envs.step(np.array([0, 1]))
    frames, expected = ours.render(), peer.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    assert frames[0].shape == (48, 64, 3) and frames[0].dtype == np.uint8
    assert frames[0].std() > 10 and not np.array_equal(frames[0], frames[1])
    assert all(np.array_equal(a, b) for a, b in zip(frames, expected))
    assert CartPoleVectorEnv(2).render() is None
    ours.close(), peer.close()


def _example():
    path = ROOT / "examples" / "vector_q_learning.py"
    spec = importlib.util.spec_from_file_location("vector_q_learning", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_learns_to_balance_through_the_vector_env():
    example = _example()
    random_length = example.evaluate()
    learned_length = example.evaluate(example.train(seed=0))
    assert random_length < 40 and learned_length >= 10 * random_length, (
        random_length, learned_length)


@pytest.mark.parametrize("kwargs, error", [({"num_envs": 0}, ValueError),
                                           ({"steps": 1.5}, TypeError),
                                           ({"learning_rate": 0}, ValueError),
                                           ({"discount": 1.5}, ValueError)])
def test_the_example_checks_its_arguments(kwargs, error):
    with pytest.raises(error, match=next(iter(kwargs))):
        _example().train(**kwargs)


def test_the_benchmark_rows_time_every_peer(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))
    from benchmarks import gym_vector

    monkeypatch.setattr(gym_vector, "NUM_ENVS", (4,))
    rows = gym_vector.compare(quick=True)
    assert [row.target for row in rows] == [0.9, None, None, None, 8.0, 0.8, None]
    assert "physics bound" in rows[0].name and "mujoco.batch" in rows[0].name
    assert rows[0].peer == rows[3].ours           # the same physics rate, two comparisons
    assert all("SyncVectorEnv" in row.name and "no target" in row.name for row in rows[1:4])
    assert "nthread=2" in rows[2].name and "bound" in rows[3].name
    assert "orientation" in rows[-1].name and "no target" in rows[-1].name
    assert [row.met for row in rows if row.target is None] == [None] * 4
    assert all(row.ours > 0 and row.peer > 0 for row in rows)
