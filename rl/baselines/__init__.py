"""Adapters to other libraries' learners, imported only where that library is installed.

  vec_env   the lab's batched cart-pole (`tasks.gym_vector.CartPoleVectorEnv`) as a
            Stable-Baselines3 `VecEnv`, equal to SB3's `DummyVecEnv` over the single ids

Stable-Baselines3 and PyTorch are the `baselines` extra (`make baselines`).
"""
