"""SVIC learning steps per second on the cart-pole against dm_control's env.step alone.

Peer: `dm_control.suite.load("cartpole", "balance", environment_kwargs=
{"control_timestep": 0.02})`, `env.step` with uniform random actions and no
learning at all.
Ours: `rl.svic.SVIC` with B = 64 seeds in lockstep on `CartPoleBatch` (2
threads), each tick one learning step of every seed: the action choice, the
physics and the fused CMAC update. Greedy trials are off, so every tick counts
64 learning steps; trials end and restart as in training.
"""

from benchmarks.common import Comparison, interleaved_rates, suite_step
from rl.svic import SVIC, SVICConfig

NUM_SEEDS = 64
NTHREAD = 2


def compare(quick):
    config = SVICConfig(greedy_trials=False, stop_when_balanced=False, max_trials=10**9)
    learner = SVIC(config, range(NUM_SEEDS), nthread=NTHREAD)
    rates = interleaved_rates({"peer": (1, suite_step()), "ours": (NUM_SEEDS, learner.step)},
                              min_seconds=0.2 if quick else 0.5)
    return [Comparison(f"SVIC learning B={NUM_SEEDS}, {NTHREAD} threads vs suite env.step",
                       rates["ours"], rates["peer"], "steps/s", 5.0)]
