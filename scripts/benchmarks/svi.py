"""SVI steps per second on the taxicab against mdptoolbox's Q-learning.

Peer: `hiive.mdptoolbox.mdp.QLearning`, a per-step Python loop, on the same MDP.
It has no action mask, so the unavailable action c of state 2 becomes a
self-loop with a prohibitive cost there (it is still explored, as SVI's is not).
Ours: `rl.tabular.svi.SVI` with B runs in lockstep, every run's steps counted.
"""

import time
import warnings

import numpy as np

import tasks
from benchmarks.common import Comparison, rate
from rl.tabular.svi import SVI


def _peer_arrays(env):
    transitions = env.transitions.transpose(1, 0, 2).copy()  # (U, S, S)
    rewards = env.rewards.transpose(1, 0, 2).copy()
    for x, u in np.argwhere(~env.available):
        transitions[u, x] = np.eye(env.num_states)[x]
        rewards[u, x] = -1e6
    return transitions, rewards


def _peer_rate(env, steps):
    from hiive.mdptoolbox import mdp as toolbox

    transitions, rewards = _peer_arrays(env)
    best = 0.0
    for _ in range(3):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            learner = toolbox.QLearning(transitions, rewards, 0.4, alpha=0.1, n_iter=steps)
            start = time.perf_counter()
            learner.run()
        best = max(best, steps / (time.perf_counter() - start))
    return best


def compare(quick):
    env = tasks.load("howard", "taxicab")
    num_runs = 1000
    learner = SVI(env.transitions, env.rewards, env.available,
                  greedy_probability=np.full(num_runs, 0.85), seed=0)
    steps = 20 if quick else 100
    ours = rate(lambda: learner.run(steps), work=steps * num_runs,
                min_seconds=0.3 if quick else 1.0)
    peer = _peer_rate(env, steps=10_000 if quick else 30_000)
    return [Comparison(f"SVI taxicab steps/s, B={num_runs} vs mdptoolbox QLearning",
                       ours, peer, "steps/s", 100.0)]
