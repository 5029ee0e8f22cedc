"""SVIC training while one seed is watched against the same training unwatched.

Peer: `rl.svic.SVIC` with B = 16 seeds on `CartPoleBatch`, one tick at a time.
Ours: the same learner with an `rl.svic.watching.SeedStream` of seed 0 after every
tick, feeding a `tasks.live_process.ViewProcess` (MuJoCo Studio's web viewer in
a child process) at 30 frames per second; no browser is connected. Rounds
alternate between the two; the goal is under 5% slower.
"""

from benchmarks.common import Comparison, interleaved_rates
from rl.svic import SVIC, SVICConfig
from rl.svic.watching import SeedStream
from tasks.live_process import ViewProcess

NUM_SEEDS = 16


def compare(quick):
    config = SVICConfig(greedy_trials=False, stop_when_balanced=False, max_trials=10**9)
    learner = SVIC(config, range(NUM_SEEDS))
    with ViewProcess() as view:
        stream = SeedStream(view, learner, learner.seeds[0])

        def watched():
            learner.step()
            stream(learner)

        rates = interleaved_rates({"peer": (1, learner.step), "ours": (1, watched)},
                                  min_seconds=0.3 if quick else 1.0)
    return [Comparison(f"SVIC training B={NUM_SEEDS}, seed 0 watched vs unwatched",
                       rates["ours"], rates["peer"], "ticks/s", 0.95)]
