"""Q-learning on 32 cart-poles at once, through Gymnasium's vector API.

    python examples/vector_q_learning.py

`gymnasium.make_vec("tasks/CartPoleBalance-v0", num_envs=32)` is one batched
simulator (`tasks.gym_vector.CartPoleVectorEnv`). One table of action values
W(x, u), over boxes x of the pole's angle θ and angular velocity θ̇, learns from
the transitions of all 32 sub-environments at every step by Watkins' Q-learning,

    W(x, u) += β (r + γ max_u' W(x', u') − W(x, u))     (r alone where terminated)

with learning rate β and discount γ, acting greedily with probability ξ, which
rises to 1 (exploration rate 1 − ξ = 0.2 τ / (τ + t), t in steps). The rewards
are the task's, 0 a step and −1 on failure, so W = 0 is optimistic. The track is
unbounded: x and ẋ are left out of the state.

Next-step autoreset, Gymnasium's default (`envs.metadata["autoreset_mode"]`):
the step after a sub-environment's episode ended ignores its action and returns
the next episode's first observation with reward 0. That is no transition of the
task, so the learner masks it out (`autoreset` below).
"""

import math

import gymnasium
import numpy as np

import tasks  # noqa: F401  (registers the ids)

ENV_ID = "tasks/CartPoleBalance-v0"
# box edges: θ in degrees, θ̇ in degrees per second (failure at |θ| = 12°)
ANGLE_EDGES = np.radians([-6.0, -1.0, 0.0, 1.0, 6.0])
ANGULAR_VELOCITY_EDGES = np.radians([-50.0, -10.0, 0.0, 10.0, 50.0])
NUM_BOXES = (len(ANGLE_EDGES) + 1) * (len(ANGULAR_VELOCITY_EDGES) + 1)
EXPLORATION, EXPLORATION_DECAY = 0.2, 200.0     # 1 − ξ at t = 0, τ in steps


def _count(name, value, minimum=1):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _fraction(name, value, low_open):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TypeError(f"{name} must be a finite number, got {value!r}")
    if not ((0 < value) if low_open else (0 <= value)) or value > 1:
        interval = "(0, 1]" if low_open else "[0, 1]"
        raise ValueError(f"{name} must lie in {interval}, got {value!r}")
    return float(value)


def boxes(observations):
    """The box x of each sub-environment's (θ, θ̇): int (num_envs,) in [0, NUM_BOXES)."""
    state = observations["state"]
    return (np.digitize(state[:, 0], ANGLE_EDGES) * (len(ANGULAR_VELOCITY_EDGES) + 1)
            + np.digitize(state[:, 1], ANGULAR_VELOCITY_EDGES))


def train(num_envs=32, steps=600, seed=0, learning_rate=0.2, discount=0.99):
    """Action values W (NUM_BOXES, 3) learned in `steps` steps of `num_envs` cart-poles."""
    num_envs, steps = _count("num_envs", num_envs), _count("steps", steps)
    seed = _count("seed", seed, 0)
    learning_rate = _fraction("learning_rate", learning_rate, low_open=True)
    discount = _fraction("discount", discount, low_open=False)
    envs = gymnasium.make_vec(ENV_ID, num_envs=num_envs, time_limit=20.0)
    rng = np.random.default_rng(seed)
    action_values = np.zeros((NUM_BOXES, envs.single_action_space.n))
    observations, _ = envs.reset(seed=seed)
    x = boxes(observations)
    autoreset = np.zeros(num_envs, bool)     # whose next step starts a new episode
    for t in range(steps):
        explore = rng.random(num_envs) < EXPLORATION * EXPLORATION_DECAY / (EXPLORATION_DECAY + t)
        actions = np.where(explore, rng.integers(0, envs.single_action_space.n, num_envs),
                           action_values[x].argmax(axis=1))
        observations, rewards, terminations, truncations, _ = envs.step(actions)
        x_next = boxes(observations)
        learn = ~autoreset
        targets = rewards + discount * np.where(terminations, 0.0,
                                                action_values[x_next].max(axis=1))
        rows, columns = x[learn], actions[learn]
        np.add.at(action_values, (rows, columns),
                  learning_rate * (targets[learn] - action_values[rows, columns]))
        autoreset = terminations | truncations
        x = x_next
    envs.close()
    return action_values


def evaluate(action_values=None, num_envs=16, seconds=10.0, seed=1000):
    """The mean length in steps of each sub-environment's first episode, acting
    greedily on `action_values` (None: uniformly random actions), at most
    `seconds` long."""
    num_envs, seed = _count("num_envs", num_envs), _count("seed", seed, 0)
    if action_values is not None:
        action_values = np.asarray(action_values, dtype=np.float64)
        if action_values.shape != (NUM_BOXES, 3):
            raise ValueError(f"action_values must have shape ({NUM_BOXES}, 3), "
                             f"got {action_values.shape}")
    envs = gymnasium.make_vec(ENV_ID, num_envs=num_envs, time_limit=seconds)
    rng = np.random.default_rng(seed)
    observations, _ = envs.reset(seed=seed)
    lengths, running = np.zeros(num_envs, int), np.ones(num_envs, bool)
    while running.any():
        actions = (rng.integers(0, 3, num_envs) if action_values is None
                   else action_values[boxes(observations)].argmax(axis=1))
        observations, _, terminations, truncations, _ = envs.step(actions)
        lengths += running
        running &= ~(terminations | truncations)
    envs.close()
    return float(lengths.mean())


if __name__ == "__main__":
    action_values = train()
    print(f"first episodes of 16 cart-poles, at most 500 steps: random actions "
          f"{evaluate():.0f} steps, learned greedy policy {evaluate(action_values):.0f}")
