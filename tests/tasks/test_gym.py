"""The tasks as Gymnasium environments: registration, spaces, seeding, masks, rendering."""

import math
import os
import subprocess
import sys
import textwrap
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

import tasks
from tasks import howard

CARTPOLE_IDS = [tasks.gym.IDS["cartpole", name] for name in ("balance", "balance_continuous",
                                                              "goal")]
TABULAR_IDS = [tasks.gym.IDS["howard", name] for name in ("taxicab", "two_state")]
DEG = math.pi / 180


def _run_python(script):
    """Runs `script` in a fresh interpreter (the GL backend is chosen at import)."""
    environment = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], env=environment,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def _check_env_strictly(env, skip_render_check=False):
    """Gymnasium's checker with its warnings as errors, but those about the
    unbounded Box observations (the cart-pole's state is unbounded)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=r".*Box observation space m.* is .*infinity")
        check_env(env, skip_render_check=skip_render_check)


def _balance(observation):
    theta, theta_dot, _ = observation["state"]
    return 0 if theta + 0.3 * theta_dot > 0 else 1


def test_every_task_is_registered_when_tasks_is_imported():
    assert set(tasks.gym.IDS) == set(tasks.ALL_TASKS)
    for (domain, task), env_id in tasks.gym.IDS.items():
        spec = gymnasium.spec(env_id)
        assert spec.kwargs["task"] == task and spec.max_episode_steps is None
        assert spec.entry_point == ("tasks.gym:CartPoleEnv" if domain == "cartpole"
                                    else "tasks.gym:TabularEnv")
    tasks.gym.register()                     # again: nothing is registered twice
    assert sum(env_id.startswith("tasks/") for env_id in gymnasium.registry) == len(tasks.gym.IDS)


def test_a_fresh_interpreter_makes_ids_after_importing_tasks_and_works_without_gymnasium():
    output = _run_python("""
        import gymnasium
        assert "tasks/CartPoleBalance-v0" not in gymnasium.registry
        env = gymnasium.make("tasks:tasks/HowardTaxicab-v0")    # imports tasks first
        print(env.reset(seed=0)[0] in (0, 1, 2), gymnasium.make("tasks/CartPoleGoal-v0").spec.kwargs["task"])
    """)
    assert output.split() == ["True", "goal"]
    output = _run_python("""
        import sys
        sys.modules["gymnasium"] = None          # as if the gym extra were not installed
        import tasks
        assert not hasattr(tasks, "gym")
        print(tasks.load("cartpole", "balance", {"random": 0}).reset().first())
        try:
            import tasks.gym
        except ModuleNotFoundError as error:
            print(error.name)
    """)
    assert output.split() == ["True", "gymnasium"]


@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_cartpole_passes_gymnasiums_check(env_id):
    env = gymnasium.make(env_id, time_limit=1.0)
    # rendering, which needs the GL backend chosen at import, is checked in a fresh
    # interpreter below
    _check_env_strictly(env.unwrapped, skip_render_check=True)
    assert env.metadata["render_fps"] == 50 == 1 / env.unwrapped.dm_env.control_timestep()
    env.reset(seed=0)
    assert env.unwrapped.render_mode is None and env.render() is None


def test_cartpole_observations_are_what_stable_baselines3_takes():
    """The properties its check_env and MultiInputPolicy need of a Dict observation:
    flat Box subspaces of one axis (a shape () Box crashes it), float32, no nesting,
    observations that are float32 arrays of those shapes."""
    env = gymnasium.make("tasks/CartPoleBalance-v0")
    space = env.observation_space
    assert isinstance(space, gymnasium.spaces.Dict) and set(space) == {"state", "cart_position"}
    assert space["state"].shape == (3,) and space["cart_position"].shape == (1,)
    for subspace in space.values():
        assert isinstance(subspace, gymnasium.spaces.Box) and subspace.dtype == np.float32
    assert gymnasium.spaces.flatdim(space) == 4
    assert isinstance(env.action_space, gymnasium.spaces.Discrete) and env.action_space.n == 3
    observation, info = env.reset(seed=0)
    for _ in range(3):
        assert observation.keys() == space.keys() and observation in space and info == {}
        for name, value in observation.items():
            assert isinstance(value, np.ndarray) and value.dtype == np.float32
            assert value.shape == space[name].shape
        observation, reward, terminated, truncated, info = env.step(0)
        assert type(reward) is float and type(terminated) is type(truncated) is bool
    physics = env.unwrapped.dm_env.physics
    np.testing.assert_array_equal(observation["cart_position"],
                                  np.float32([physics.cart_position()]))
    np.testing.assert_array_equal(observation["state"], np.float32(
        [physics.pole_angle(), physics.pole_angular_velocity(), physics.cart_velocity()]))


@pytest.mark.parametrize("env_id", CARTPOLE_IDS)
def test_a_box_observation_is_the_dict_concatenated_for_box_only_libraries(env_id):
    """observation="box": one float32 (4,) Box, (θ, θ̇, ẋ, x), the Dict's entries in order,
    passing Gymnasium's check, as `MlpPolicy` needs."""
    flat, nested = gymnasium.make(env_id, observation="box"), gymnasium.make(env_id)
    assert flat.observation_space == gymnasium.spaces.Box(-np.inf, np.inf, (4,), np.float32)
    _check_env_strictly(gymnasium.make(env_id, observation="box", time_limit=1.0).unwrapped,
                        skip_render_check=True)
    pairs = [(flat.reset(seed=3)[0], nested.reset(seed=3)[0])]
    for action in (0, 1, 0, 0):
        pairs.append((flat.step(action)[0], nested.step(action)[0]))
    for box, entries in pairs:
        assert box.dtype == np.float32 and box in flat.observation_space
        np.testing.assert_array_equal(box, np.concatenate([entries["state"],
                                                           entries["cart_position"]]))


def test_cartpole_seeds_like_tasks_load_and_is_deterministic():
    env = gymnasium.make("tasks/CartPoleBalanceContinuous-v0")
    runs = []
    for _ in range(2):
        twin = tasks.load("cartpole", "balance_continuous", task_kwargs={"random": 7})
        observation, _ = env.reset(seed=7)
        step = twin.reset()
        run = []
        for episode in range(2):                # the second reset is unseeded
            for _ in range(40):
                np.testing.assert_array_equal(observation["state"],
                                              np.float32(step.observation["state"]))
                run.append(observation["state"].copy())
                action = _balance(observation)
                observation, reward, _, _, _ = env.step(action)
                step = twin.step(action)
                assert reward == np.float32(step.reward) or reward == step.reward
            observation, _ = env.reset()
            step = twin.reset()
        runs.append(np.array(run))
    np.testing.assert_array_equal(runs[0], runs[1])
    other, _ = env.reset(seed=8)
    assert other["state"][0] != runs[0][0][0]


def test_cartpole_episodes_end_as_the_task_says_and_time_limit_is_a_make_kwarg():
    env = gymnasium.make("tasks/CartPoleBalance-v0", time_limit=0.5)
    assert env.spec.kwargs["time_limit"] == 0.5
    observation, _ = env.reset(seed=1)
    for steps in range(1, 100):                 # 0.5 s of balancing: truncated at 25 steps
        observation, reward, terminated, truncated, _ = env.step(_balance(observation))
        if terminated or truncated:
            break
    assert (steps, reward, terminated, truncated) == (25, 0.0, False, True)
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(0)
    env.reset(seed=1)
    for _ in range(100):                        # pushed one way: fails
        observation, reward, terminated, truncated, _ = env.step(0)
        if terminated:
            break
    assert terminated and not truncated and reward == -1.0
    assert abs(observation["state"][0]) >= np.float32(12 * DEG)


def test_cartpole_runs_in_a_vector_env_with_autoreset():
    envs = gymnasium.make_vec("tasks/CartPoleBalance-v0", num_envs=2)
    observations, _ = envs.reset(seed=[1, 2])
    assert observations["cart_position"].shape == (2, 1)
    ends = 0
    for _ in range(60):
        observations, rewards, terminated, truncated, _ = envs.step(np.array([0, 1]))
        ends += terminated.sum()
    assert ends >= 4 and observations["state"].shape == (2, 3)
    envs.close()


@pytest.mark.parametrize("kwargs, error, match", [
    ({"render_mode": "human"}, ValueError, "render_mode"),
    ({"width": 0}, ValueError, "width"), ({"height": 10**4}, ValueError, "height"),
    ({"width": 320.0}, TypeError, "width"), ({"camera_id": "overhead"}, ValueError, "camera_id"),
    ({"camera_id": 7}, ValueError, "camera_id"), ({"time_limit": -1}, ValueError, "time_limit"),
    ({"task": "swing_up"}, ValueError, "swing_up"), ({"visualize_reward": 1}, TypeError,
                                                     "visualize_reward"),
    ({"observation": "flat"}, ValueError, r"observation must be one of \('dict', 'box'\)"),
])
def test_cartpole_rejects_bad_settings(kwargs, error, match):
    with pytest.raises(error, match=match):
        tasks.gym.CartPoleEnv(**kwargs)


@pytest.mark.parametrize("env_id", [CARTPOLE_IDS[0], TABULAR_IDS[0]])
def test_reset_and_step_reject_bad_input_and_change_nothing(env_id):
    env = gymnasium.make(env_id).unwrapped
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(0)
    for seed, error in ((-1, ValueError), (1.5, TypeError), (True, TypeError)):
        with pytest.raises(error, match="seed"):
            env.reset(seed=seed)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"state": 2})
    first, _ = env.reset(seed=0, options={})
    with pytest.raises(ValueError, match="action"):
        env.step(3)
    assert env.step(0)[0] in env.observation_space


def test_cartpole_seed_must_fit_the_tasks_random_state():
    env = gymnasium.make("tasks/CartPoleBalance-v0")
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=2**32)
    env.reset(seed=2**32 - 1)


def test_cartpole_renders_rgb_frames_through_the_tracking_camera():
    output = _run_python("""
        import gymnasium, numpy as np, tasks, warnings
        from gymnasium.utils.env_checker import check_env
        env = gymnasium.make("tasks/CartPoleBalance-v0", render_mode="rgb_array",
                             width=160, height=120, visualize_reward=True)
        with warnings.catch_warnings():                 # renders in every render mode
            warnings.simplefilter("error")
            warnings.filterwarnings("ignore", message=r".*Box observation space m.* is .*infinity")
            check_env(env.unwrapped)
        physics = env.unwrapped.dm_env.physics
        cart = physics.model.geom("cart").id
        # visualize_reward: the cart's pixels redden as the pole falls
        env.reset(seed=0)
        frames, reds = [], []
        for _ in range(3):
            frames.append(env.render())
            ids = physics.render(120, 160, camera_id="tracking", segmentation=True)[..., 0]
            reds.append(frames[-1][ids == cart][:, 0].mean())
            env.step(0), env.step(0)                        # fails at the 7th
        print(" ".join(str(int(red)) for red in reds))
        assert frames[0].shape == (120, 160, 3) and frames[0].dtype == np.uint8
        assert frames[0].std() > 10                               # not blank
        assert not np.array_equal(frames[0], frames[1])           # the pole tilts
        # the tracking camera keeps the cart in the middle as it runs off
        centres = []
        for x in (0.0, 30.0):
            physics.data.qpos[:] = x, 0.0
            physics.forward()
            frame = env.render()
            assert np.array_equal(frame, physics.render(120, 160, camera_id="tracking"))
            ids = physics.render(120, 160, camera_id="tracking", segmentation=True)[..., 0]
            centres.append(round(np.nonzero(ids == cart)[1].mean()))
        print(*centres)
        env.close()
    """)
    reds, centres = output.splitlines()
    assert all(abs(int(c) - 80) < 10 for c in centres.split()), centres
    reds = [int(red) for red in reds.split()]
    assert reds == sorted(reds) and reds[-1] - reds[0] > 60, reds


def test_tabular_tasks_pass_gymnasiums_check():
    for env_id in TABULAR_IDS:
        env = gymnasium.make(env_id)
        # check_env samples actions without the mask; with its seeds they are available
        _check_env_strictly(env.unwrapped)
        assert isinstance(env.observation_space, gymnasium.spaces.Discrete)
        assert isinstance(env.action_space, gymnasium.spaces.Discrete)


def test_tabular_observations_actions_and_the_action_mask():
    env = gymnasium.make("tasks/HowardTaxicab-v0")
    assert (env.observation_space.n, env.action_space.n) == (3, 3)
    state, info = env.reset(seed=0)
    visits = np.zeros((3, 3), int)
    for _ in range(600):
        assert type(state) is int and state in env.observation_space
        mask = info["action_mask"]
        assert mask.dtype == np.int8 and mask.shape == (3,)
        np.testing.assert_array_equal(mask, howard.TAXICAB_AVAILABLE[state])
        masks = env.unwrapped.action_masks()                 # sb3-contrib's convention
        assert masks.dtype == bool and (masks == mask).all()
        action = env.action_space.sample(mask=mask)          # Gymnasium's masked sampling
        visits[state, action] += 1
        state, reward, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
    assert visits[1, 2] == 0 and (visits[howard.TAXICAB_AVAILABLE] > 0).all()


def test_tabular_unavailable_action_raises_and_leaves_the_state():
    env = gymnasium.make("tasks/HowardTaxicab-v0")
    state, info = env.reset(seed=0)
    while state != 1:                                        # town 2 offers only a and b
        state, _, _, _, info = env.step(0)
    assert info["action_mask"].tolist() == [1, 1, 0]
    with pytest.raises(ValueError, match=r"action 2 \('c'\) is not available.*\[0, 1\]"):
        env.step(2)
    assert env.unwrapped.dm_env.state == 1
    assert env.step(1)[0] in env.observation_space           # the episode goes on


def test_tabular_seeds_like_tasks_load_and_truncates_with_max_episode_steps():
    env = gymnasium.make("tasks/HowardTaxicab-v0", max_episode_steps=50)
    assert env.spec.max_episode_steps == 50
    runs = []
    for _ in range(2):
        twin = tasks.load("howard", "taxicab", task_kwargs={"random": 3})
        state, _ = env.reset(seed=3)
        assert state == twin.reset().observation["state"]
        run = [state]
        for t in range(1, 51):
            action = 1 if state == 1 else 2
            state, reward, terminated, truncated, _ = env.step(action)
            step = twin.step(action)
            assert (state, reward) == (step.observation["state"], step.reward)
            assert not terminated and truncated == (t == 50)
            run.append(state)
        runs.append(run)
    assert runs[0] == runs[1] and len(set(runs[0])) == 3
    assert [env.reset(seed=4)[0]] + [env.step(0)[0] for _ in range(20)] != runs[0][:21]
