"""SVIC learning steps per second on the cart-pole against dm_control's env.step alone.

Peer: `dm_control.suite.load("cartpole", "balance", environment_kwargs=
{"control_timestep": 0.02})`, `env.step` with uniform random actions and no
learning at all.
Ours: `rl.svic.SVIC` with B = 64 seeds in lockstep on `CartPoleBatch` (2
threads), each tick one learning step of every seed: the action choice, the
physics and the fused CMAC update. Greedy trials are off, so every tick counts
64 learning steps; trials end and restart as in training.
"""

import itertools

import numpy as np
from dm_control import suite

from benchmarks.common import Comparison, rate
from rl.svic import SVIC, SVICConfig

NUM_SEEDS = 64
NTHREAD = 2
ROUNDS = 3


def compare(quick):
    peer_env = suite.load("cartpole", "balance", environment_kwargs={"control_timestep": 0.02})
    peer_env.reset()
    actions = itertools.cycle(np.random.default_rng(0).uniform(-1, 1, (1000, 1)))
    config = SVICConfig(greedy_trials=False, stop_when_balanced=False, max_trials=10**9)
    learner = SVIC(config, range(NUM_SEEDS), nthread=NTHREAD)
    candidates = {"peer": (1, lambda: peer_env.step(next(actions))),
                  "ours": (NUM_SEEDS, learner.step)}
    rates = dict.fromkeys(candidates, 0.0)
    for _ in range(ROUNDS):
        for name, (work, call) in candidates.items():
            rates[name] = max(rates[name], rate(call, work, min_seconds=0.2 if quick else 0.5,
                                                 repeats=1))
    return [Comparison(f"SVIC learning B={NUM_SEEDS}, {NTHREAD} threads vs suite env.step",
                       rates["ours"], rates["peer"], "steps/s", 5.0)]
