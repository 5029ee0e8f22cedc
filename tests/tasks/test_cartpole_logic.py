"""The cart-pole task logic as array functions, over any batch shape."""

import math

import numpy as np
import pytest

from tasks import cartpole_logic as logic

DEG = math.pi / 180


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)])
def test_observation_is_the_chapters_state_for_any_batch_shape(shape):
    rng = np.random.default_rng(0)
    qpos, qvel = rng.normal(size=shape + (2,)), rng.normal(size=shape + (2,))
    observation = logic.observation(qpos, qvel)
    assert list(observation) == ["state", "cart_position"]
    state, cart_position = observation["state"], observation["cart_position"]
    assert state.shape == shape + (3,) and cart_position.shape == shape
    assert state.dtype == cart_position.dtype == np.float64
    np.testing.assert_array_equal(state[..., 0], qpos[..., 1])      # θ
    np.testing.assert_array_equal(state[..., 1], qvel[..., 1])      # θ̇
    np.testing.assert_array_equal(state[..., 2], qvel[..., 0])      # ẋ
    np.testing.assert_array_equal(cart_position, qpos[..., 0])      # x
    qpos[...] = qvel[...] = 7.0
    assert not (state == 7.0).any() and not (cart_position == 7.0).any()


def test_failure_at_the_angle_and_the_track_limit():
    qpos = np.array([[0.0, 12 * DEG], [0.0, -12 * DEG], [0.0, np.nextafter(12 * DEG, 0)],
                     [2.4, 0.0], [-3.0, 0.0]])
    np.testing.assert_array_equal(logic.failed(logic.TaskConfig(), qpos),
                                  [True, True, False, False, False])
    barto = logic.TaskConfig(track_limit=logic.BARTO_TRACK_LIMIT)
    np.testing.assert_array_equal(logic.failed(barto, qpos), [True, True, False, True, True])
    narrow = logic.TaskConfig(failure_angle_degrees=6)
    assert logic.failed(narrow, [0.0, 6.5 * DEG]) and not logic.failed(narrow, [0.0, 5.5 * DEG])
    assert logic.failed(logic.TaskConfig(), [0.0, np.nan])
    assert logic.failed(barto, [np.nan, 0.0]) and not logic.failed(narrow, [np.nan, 0.0])
    diverged = np.array([False, False, True, False, False])
    np.testing.assert_array_equal(logic.failed(logic.TaskConfig(), qpos, diverged),
                                  [True, True, True, False, False])


def test_failure_margin_is_one_upright_at_the_centre_and_zero_at_failure():
    qpos = np.array([[0.0, 0.0], [5.0, -6 * DEG], [1.2, 3 * DEG], [0.0, 13 * DEG],
                     [3.0, 0.0], [0.0, np.nan], [np.nan, 0.0]])
    np.testing.assert_allclose(logic.failure_margin(logic.TaskConfig(), qpos),
                               [1.0, 0.5, 0.75, 0.0, 1.0, 0.0, 1.0], atol=1e-12)
    barto = logic.TaskConfig(track_limit=2.4)       # the nearer of the two failures counts
    np.testing.assert_allclose(logic.failure_margin(barto, qpos),
                               [1.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0], atol=1e-12)
    margins = logic.failure_margin(barto, qpos.reshape(7, 1, 2))
    assert margins.shape == (7, 1)
    # where it fails, the margin is 0, as it is nowhere else
    np.testing.assert_array_equal(logic.failure_margin(barto, qpos) == 0,
                                  logic.failed(barto, qpos))


def test_failure_margin_is_the_continuous_reward_plus_one_before_failure():
    config = logic.TaskConfig(task="balance_continuous")
    rng = np.random.default_rng(0)
    qpos = np.stack([rng.normal(0, 50, 200), rng.uniform(-0.3, 0.3, 200)], axis=-1)
    reward, ended = logic.outcome(config, qpos, np.zeros_like(qpos))
    np.testing.assert_allclose(logic.failure_margin(config, qpos)[~ended],
                               reward[~ended] + 1, atol=1e-12)
    assert ended.any() and (logic.failure_margin(config, qpos)[ended] == 0).all()


def test_goal_configuration():
    qpos = np.array([[1.0, 0.0], [0.91, 2.9 * DEG], [1.11, 0.0], [1.0, 3.1 * DEG], [1.0, 0.0]])
    qvel = np.array([[0.0, 5.0], [-0.19, 0.0], [0.0, 0.0], [0.0, 0.0], [0.21, 0.0]])
    np.testing.assert_array_equal(logic.reached_goal(qpos, qvel),
                                  [True, True, False, False, False])


def test_rewards_and_episode_ends_of_each_task():
    # upright; tilted 6°; failed at 13°; at the goal
    qpos = np.array([[0.0, 0.0], [0.0, -6 * DEG], [0.0, 13 * DEG], [1.0, 1 * DEG]])
    qvel = np.zeros((4, 2))
    expected = {
        "balance": ([0.0, 0.0, -1.0, 0.0], [False, False, True, False]),
        "balance_continuous": ([0.0, -0.5, -1.0, -1 / 12], [False, False, True, False]),
        "goal": ([-0.001, -0.001, -1.0, 10.0], [False, False, True, True]),
    }
    for task, (rewards, ends) in expected.items():
        reward, ended = logic.outcome(logic.TaskConfig(task=task), qpos, qvel)
        np.testing.assert_allclose(reward, rewards, rtol=1e-12)
        np.testing.assert_array_equal(ended, ends)
    reward, ended = logic.outcome(logic.TaskConfig(), qpos[0], qvel[0], diverged=True)
    assert reward.shape == () and reward == -1.0 and ended


def test_forces_map_actions_to_bang_bang():
    np.testing.assert_array_equal(logic.forces([0, 1, 2, 0], 20.0, (4,)), [20, -20, 0, 20])
    np.testing.assert_array_equal(logic.forces(np.array([2.0, 1.0]), 5.0, (2,)), [0, -5])
    assert logic.forces(np.int64(1), 20.0) == -20.0
    assert logic.forces(np.array(0, np.uint8), 20.0).shape == ()


@pytest.mark.parametrize("action", [3, -1, 1.5, np.nan, np.inf, True, "0", None, [0],
                                    np.zeros((1,), int), 1 + 0j])
def test_forces_reject_invalid_actions(action):
    with pytest.raises(ValueError, match="actions must"):
        logic.forces(action, 20.0)


def test_config_defaults_are_the_chapters():
    config = logic.TaskConfig()
    assert (config.task, config.time_limit, config.failure_angle_degrees, config.track_limit,
            config.force) == ("balance", 600.0, 12.0, None, 20.0)
    assert config.failure_angle == pytest.approx(12 * DEG)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"task": "swingup"}, ValueError, "task"),
    ({"time_limit": 0}, ValueError, "time_limit"),
    ({"time_limit": math.nan}, ValueError, "time_limit"),
    ({"time_limit": "10"}, TypeError, "time_limit"),
    ({"failure_angle_degrees": 0}, ValueError, "failure_angle_degrees"),
    ({"failure_angle_degrees": 181}, ValueError, "failure_angle_degrees"),
    ({"track_limit": -2.4}, ValueError, "track_limit"),
    ({"track_limit": True}, TypeError, "track_limit"),
    ({"time_limit": -math.inf}, ValueError, "time_limit"),
    ({"time_limit": True}, TypeError, "time_limit"),
    ({"failure_angle_degrees": "12"}, TypeError, "failure_angle_degrees"),
    ({"track_limit": math.nan}, ValueError, "track_limit"),
    ({"force": 0}, ValueError, "force"),
    ({"force": math.inf}, ValueError, "force"),
    ({"force": math.nan}, ValueError, "force"),
    ({"force": 10**400}, ValueError, "force"),
    ({"force": np.True_}, TypeError, "force"),
    ({"task": "goal", "failure_angle_degrees": 3}, ValueError, "failure_angle_degrees"),
    ({"task": "goal", "track_limit": 1.05}, ValueError, "track_limit"),
])
def test_config_rejects_bad_options(kwargs, error, match):
    with pytest.raises(error, match=match):
        logic.TaskConfig(**kwargs)


def test_config_normalizes_numbers_to_float():
    config = logic.TaskConfig(time_limit=10**400, failure_angle_degrees=np.float32(6),
                              track_limit=3, force=np.int64(5))
    assert (config.time_limit, config.failure_angle_degrees, config.track_limit,
            config.force) == (math.inf, 6.0, 3.0, 5.0)
    assert all(type(value) is float for value in (config.time_limit, config.force))


def test_random_state_accepts_seeds_and_random_states():
    random = np.random.RandomState(1)
    assert logic.random_state(random) is random
    assert logic.random_state(5).uniform() == np.random.RandomState(5).uniform()
    assert logic.random_state(2**32 - 1).uniform() == np.random.RandomState(2**32 - 1).uniform()
    for bad in (1.5, "5", np.random.default_rng(0), True):
        with pytest.raises(TypeError, match="random"):
            logic.random_state(bad)
    for bad in (-1, 2**32):
        with pytest.raises(ValueError, match="random"):
            logic.random_state(bad)


def test_initial_angle_is_uniform_within_a_tenth_of_a_degree():
    random = np.random.RandomState(0)
    angles = np.array([logic.initial_angle(random) for _ in range(4000)])
    assert np.abs(angles).max() <= 0.1 * DEG
    assert angles.min() < -0.099 * DEG and angles.max() > 0.099 * DEG
    # uniform: a quarter of the draws in each quarter of the interval
    counts = np.histogram(angles, bins=4, range=(-0.1 * DEG, 0.1 * DEG))[0]
    assert (np.abs(counts - 1000) < 120).all()
