"""Sub-environment steps per second of `rl.baselines.vec_env.CartPoleVecEnv`, SB3's view
of the batched cart-pole, against SB3's own `DummyVecEnv` over the single ids.

(a) ours: `CartPoleVecEnv("tasks/CartPoleBarto-v0", n, observation="box")`, at n = 8 and
    64, random actions, SB3's automatic reset as episodes end.
(b) peer: `DummyVecEnv` over n `gymnasium.make` of the same id and settings, the same
    actions: what an SB3 user builds without the adapter, and what (a) equals step by step;
    a figure with no target, as (a) / (b) is bound by the physics, as the vector env's is.
(c) peer: the id's native vector env that (a) wraps (`gymnasium.make_vec`, SAME_STEP
    autoreset), the same actions: (a) / (c) is what the adapter keeps, target 0.9.
Each is timed once per round, for three rounds, and keeps its best. Needs the baselines
extra (`make baselines`); without it the area gives no rows.
"""

import importlib.util

import gymnasium
from gymnasium.vector import AutoresetMode
import numpy as np

from benchmarks.common import Comparison, env_rates, stepper

ENV_ID = "tasks/CartPoleBarto-v0"
NUM_ENVS = (8, 64)
TARGET = 0.9        # of the vector env it wraps


def compare(quick):
    if importlib.util.find_spec("stable_baselines3") is None:
        print("sb3_vec_env: no rows, Stable-Baselines3 is not installed (make baselines)")
        return []
    from stable_baselines3.common.vec_env import DummyVecEnv

    from rl.baselines.vec_env import CartPoleVecEnv

    rng = np.random.default_rng(0)
    candidates, envs = {}, []
    for n in NUM_ENVS:
        actions = rng.integers(0, 2, (100, n))
        ours = CartPoleVecEnv(ENV_ID, n, observation="box")
        peer = DummyVecEnv([lambda: gymnasium.make(ENV_ID, observation="box")] * n)
        for name, env in (("ours", ours), ("dummy", peer)):
            env.seed(0)
            env.reset()
            envs.append(env)
            candidates[name, n] = (n, stepper(env.step, actions))
        vector = gymnasium.make_vec(ENV_ID, num_envs=n, observation="box",
                                    autoreset_mode=AutoresetMode.SAME_STEP)
        vector.reset(seed=0)
        envs.append(vector)
        candidates["vector", n] = (n, stepper(vector.step, actions))
    rates = env_rates(candidates, envs, quick)
    rows = []
    for n in NUM_ENVS:
        rows += [Comparison(f"SB3 VecEnv adapter n={n} vs DummyVecEnv of our envs (no target)",
                            rates["ours", n], rates["dummy", n], "env steps/s", None),
                 Comparison(f"SB3 VecEnv adapter n={n} vs the vector env it wraps (overhead)",
                            rates["ours", n], rates["vector", n], "env steps/s", TARGET)]
    return rows
