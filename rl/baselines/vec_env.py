"""The lab's batched cart-pole as a Stable-Baselines3 `VecEnv`.

    from stable_baselines3 import PPO
    from rl.baselines.vec_env import CartPoleVecEnv

    envs = CartPoleVecEnv("tasks/CartPoleBarto-v0", num_envs=8, observation="box")
    model = PPO("MlpPolicy", envs, seed=0).learn(10_000)

SB3 drives a `VecEnv`, not a Gymnasium `VectorEnv`; this one steps all `num_envs`
cart-poles in one `tasks.cartpole_batch.CartPoleBatch` (through the id's native vector
env in Gymnasium's SAME_STEP autoreset mode) and answers as SB3's own `DummyVecEnv` over
the single ids does, for the same seeds and actions: the same observations (float32), rewards
(float32), dones (terminated or truncated), and infos, each with "TimeLimit.truncated"
(truncated and not terminated) and, where an episode ended, "terminal_observation", its
last observation before the automatic reset. `seed(s)` gives sub-environment i the seed
s + i at the next `reset()`, as SB3's do.

A batched simulator has no sub-environment objects: `get_attr`, `set_attr` and
`env_method` reach the vector env itself, once, for every index asked for.
"""

import gymnasium
from gymnasium.vector import AutoresetMode
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from tasks import gym as task_ids


class CartPoleVecEnv(VecEnv):
    """`num_envs` cart-poles of one of the lab's Gymnasium ids as an SB3 `VecEnv`.

    Args:
      env_id: a cart-pole id of `tasks.gym.IDS` ("tasks/CartPoleBarto-v0", ...).
      num_envs: the number of sub-environments, an integer >= 1.
      **kwargs: the id's settings (`observation`, `track_limit`, `time_limit`,
        `render_mode`, ...), as `gymnasium.make(env_id, **kwargs)` takes them.
    """

    def __init__(self, env_id, num_envs=1, **kwargs):
        cartpoles = [i for (domain, _), i in task_ids.IDS.items() if domain == "cartpole"]
        if env_id not in cartpoles:
            raise ValueError(f"env_id must be one of the cart-pole ids {cartpoles}, "
                             f"got {env_id!r}")
        if "autoreset_mode" in kwargs:
            raise ValueError("autoreset_mode is SB3's: an episode's end resets it at once")
        self.vector_env = gymnasium.make_vec(env_id, num_envs=num_envs,
                                             autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
        self._actions = None
        super().__init__(num_envs, self.vector_env.single_observation_space,
                         self.vector_env.single_action_space)

    def reset(self):
        """New episodes everywhere, with the seeds `seed` set (then forgotten)."""
        observations, _ = self.vector_env.reset(seed=list(self._seeds))
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return observations

    def step_async(self, actions):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {actions.shape}")
        self._actions = actions

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() needs a step_async(actions) before it")
        actions, self._actions = self._actions, None
        observations, rewards, terminations, truncations, info = self.vector_env.step(actions)
        dones = terminations | truncations
        infos = [{"TimeLimit.truncated": cut} for cut in (truncations & ~terminations).tolist()]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            self.reset_infos[i] = {}
        return observations, rewards.astype(np.float32), dones, infos

    def close(self):
        self.vector_env.close()

    def get_images(self):
        """One (height, width, 3) frame per sub-environment, for render_mode "rgb_array"."""
        frames = self.vector_env.render()
        return [None] * self.num_envs if frames is None else list(frames)

    def _count(self, indices):
        return len(list(self._get_indices(indices)))

    def get_attr(self, attr_name, indices=None):
        """The vector env's attribute `attr_name`, once per index."""
        return [getattr(self.vector_env, attr_name)] * self._count(indices)

    def set_attr(self, attr_name, value, indices=None):
        """Sets the vector env's attribute, for every sub-environment (`indices` all)."""
        if self._count(indices) != self.num_envs:
            raise ValueError("a batched simulator sets an attribute for every "
                             "sub-environment at once: leave indices None")
        setattr(self.vector_env, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        """Calls the vector env's method once; its result, once per index."""
        result = getattr(self.vector_env, method_name)(*method_args, **method_kwargs)
        return [result] * self._count(indices)

    def env_is_wrapped(self, wrapper_class, indices=None):
        """False for every index: no sub-environment is a wrapped Gymnasium env."""
        return [False] * self._count(indices)
