"""rl.baselines.vec_env: the batched cart-pole is, to Stable-Baselines3, its own DummyVecEnv
over the single ids, and SB3's learners train on it as on that."""

import gymnasium
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3",
                          reason="needs the baselines extra: make baselines")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import tasks  # noqa: E402
from gym_helpers import assert_identical  # noqa: E402
from rl.baselines.vec_env import CartPoleVecEnv  # noqa: E402

CARTPOLE_IDS = [i for (domain, _), i in tasks.gym.IDS.items() if domain == "cartpole"]
# episodes that end within a test: failure at 4°, truncation after 0.3 s (15 steps)
QUICK = {"time_limit": 0.3, "failure_angle_degrees": 4.0}
NUM_ENVS = 3


def dummy(env_id, num_envs=NUM_ENVS, **kwargs):
    return DummyVecEnv([lambda: gymnasium.make(env_id, **kwargs) for _ in range(num_envs)])


@pytest.mark.parametrize("observation", tasks.gym.OBSERVATIONS)
@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_it_answers_as_dummy_vec_env_over_the_single_ids(env_id, observation):
    ours = CartPoleVecEnv(env_id, NUM_ENVS, observation=observation, **QUICK)
    peer = dummy(env_id, observation=observation, **QUICK)
    assert ours.observation_space == peer.observation_space
    assert ours.action_space == peer.action_space and ours.num_envs == peer.num_envs
    assert ours.seed(5) == peer.seed(5)
    assert_identical(ours.reset(), peer.reset(), "reset")
    assert_identical(ours.reset_infos, peer.reset_infos, "reset infos")
    rng = np.random.default_rng(0)
    ends = {"terminal": 0, "truncated": 0}
    for t in range(90):
        actions = rng.integers(0, ours.action_space.n, NUM_ENVS)
        result = ours.step(actions)
        assert_identical(result, peer.step(actions), f"step {t}")
        ends["terminal"] += sum("terminal_observation" in info for info in result[3])
        ends["truncated"] += sum(info["TimeLimit.truncated"] for info in result[3])
        if t == 50:         # seeds reach the next reset only, as SB3's do
            ours.seed(11), peer.seed(11)
            assert_identical(ours.reset(), peer.reset(), "reseeded reset")
    assert ends["terminal"] > ends["truncated"] >= 1, ends
    ours.close(), peer.close()


def test_ppo_learns_the_same_policy_on_it_as_on_dummy_vec_env():
    """The same seed, the same updates: PPO's parameters after two rollouts are equal."""
    def learn(envs):
        model = sb3.PPO("MlpPolicy", envs, n_steps=32, batch_size=32, n_epochs=2, seed=3,
                        device="cpu")
        model.learn(2 * 32 * NUM_ENVS)
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    env_id = "tasks/CartPoleBarto-v0"
    ours = learn(CartPoleVecEnv(env_id, NUM_ENVS, observation="box", **QUICK))
    peer = learn(dummy(env_id, observation="box", **QUICK))
    assert len(ours) == len(peer) and all(np.array_equal(a, b) for a, b in zip(ours, peer))


def test_dqn_trains_on_a_single_id_with_a_box_observation():
    env = gymnasium.make("tasks/CartPoleBalance-v0", observation="box", **QUICK)
    model = sb3.DQN("MlpPolicy", env, learning_starts=50, train_freq=4, seed=0, device="cpu")
    model.learn(200)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(int(action))


def test_rendering_gives_one_frame_per_sub_environment():
    envs = CartPoleVecEnv("tasks/CartPoleBalance-v0", 2, render_mode="rgb_array", width=32,
                          height=24)
    envs.reset()
    frames = envs.get_images()
    assert len(frames) == 2 and all(f.shape == (24, 32, 3) and f.dtype == np.uint8
                                    for f in frames)
    assert envs.get_attr("render_mode") == ["rgb_array"] * 2
    envs.close()


@pytest.mark.parametrize("call, error, match", [
    (lambda: CartPoleVecEnv("tasks/HowardTaxicab-v0"), ValueError, "cart-pole ids"),
    (lambda: CartPoleVecEnv("tasks/CartPoleBarto-v0", autoreset_mode="NextStep"), ValueError,
     "autoreset_mode"),
    (lambda: CartPoleVecEnv("tasks/CartPoleBarto-v0", 0), ValueError, "num_envs"),
    (lambda: CartPoleVecEnv("tasks/CartPoleBarto-v0", observation="flat"), ValueError,
     "observation"),
])
def test_bad_settings_are_refused(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_bad_steps_and_attributes_are_refused_and_change_nothing():
    envs, fresh = (CartPoleVecEnv("tasks/CartPoleBarto-v0", NUM_ENVS, observation="box")
                   for _ in range(2))
    envs.seed(0), fresh.seed(0)
    assert_identical(envs.reset(), fresh.reset())
    with pytest.raises(RuntimeError, match="step_async"):
        envs.step_wait()
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        envs.step_async(np.zeros(2, int))
    with pytest.raises(ValueError, match="every sub-environment"):
        envs.set_attr("render_mode", None, indices=[0])
    actions = np.array([0, 1, 0])
    assert_identical(envs.step(actions), fresh.step(actions))
    assert envs.get_attr("render_mode") == [None] * NUM_ENVS
    assert envs.env_is_wrapped(gymnasium.Wrapper) == [False] * NUM_ENVS


def test_the_benchmark_times_it_against_dummy_vec_env_and_the_vector_env(monkeypatch):
    import pathlib
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "scripts"))
    from benchmarks import common, sb3_vec_env

    monkeypatch.setattr(common, "rate", lambda fn, work, *args, **kwargs: (fn(), work)[1])
    rows = sb3_vec_env.compare(quick=True)
    assert [row.target for row in rows] == [None, 0.9, None, 0.9]
    assert ["n=8" in row.name for row in rows] == [True, True, False, False]
    assert all("DummyVecEnv" in row.name for row in rows[::2])
