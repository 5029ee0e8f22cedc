"""ASE/ACE learning steps per second on Barto's task against dm_control's env.step alone.

Peer: `dm_control.suite.load("cartpole", "balance", environment_kwargs=
{"control_timestep": 0.02})`, `env.step` with uniform random actions and no
learning at all.
Ours: `rl.ase_ace.ASEACE` with B = 64 seeds in lockstep on `CartPoleBatch` (2
threads, MuJoCo's RK4), each tick one learning step of every seed (the logistic
choice, the physics, the box lookup and the update of all 162 weights of both
elements); trials end and restart as in training, and none is long enough to stop
a seed. A second row times the same learner on the 1983 explicit Euler
integration (numpy, `integrator="euler"`) against the same peer.
"""

from benchmarks.common import Comparison, interleaved_rates, suite_step
from rl.ase_ace import ASEACE, ASEACEConfig

NUM_SEEDS = 64
NTHREAD = 2


def compare(quick):
    learners = {integrator: ASEACE(ASEACEConfig(max_trials=10**9, balance_steps=10**9,
                                                integrator=integrator),
                                   range(NUM_SEEDS), nthread=NTHREAD)
                for integrator in ("rk4", "euler")}
    rates = interleaved_rates(
        {"peer": (1, suite_step()),
         **{name: (NUM_SEEDS, learner.step) for name, learner in learners.items()}},
        min_seconds=0.2 if quick else 0.5)
    return [Comparison(f"ASE/ACE learning B={NUM_SEEDS}, {NTHREAD} threads vs suite env.step",
                       rates["rk4"], rates["peer"], "steps/s", 5.0),
            Comparison(f"ASE/ACE learning B={NUM_SEEDS}, 1983 Euler vs suite env.step",
                       rates["euler"], rates["peer"], "steps/s", 5.0)]
