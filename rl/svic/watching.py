"""Watching SVIC learn: one seed's cart-pole streamed to a live view.

    with ViewProcess() as view:          # tasks.live_process: the viewer in a child process
        stream = SeedStream(view, learner, seed=3)
        training.train(run_dir, learner, log, on_tick=stream)

Learning runs many times faster than real time (a tick of all seeds takes far
less than the 20 ms it simulates), so the stream shows the seed's latest state at
a steady frame rate, not every step: every step would hold learning to real time,
and a browser draws at most 60 frames a second anyway. A tick costs one clock
read and a due frame one state and caption written to a `ViewProcess`, a small
share of the learner's time. Where a tick takes longer than a frame (very large
batches), every tick's state is shown.
"""

import math
import time
import warnings

from tasks import checks
from tasks.cartpole_logic import CONTROL_TIMESTEP
from tasks.live_view import caption

FRAMES_PER_SECOND = 30


class SeedStream:
    """Shows seed `seed` of `learner` (an `rl.svic.SVIC`) on `view`, at most `fps`
    frames per second; call it after every tick (`SVIC.train`'s `on_tick`)."""

    def __init__(self, view, learner, seed, fps=FRAMES_PER_SECOND):
        if seed not in learner.seeds:
            raise ValueError(f"seed {seed!r} is not one of the run's seeds "
                             f"{list(learner.seeds)}")
        self.view = view
        self.seed = seed
        self._run = learner.seeds.index(seed)
        self._period = 1.0 / checks.positive_number("fps", fps)
        self._due = 0.0
        self.frames = 0

    def __call__(self, learner):
        now = time.monotonic()
        if now < self._due:
            return
        self._due = now + self._period
        state = learner.live_state(self._run)
        kind = f"greedy trial after trial {state.trial}" if state.greedy else f"trial {state.trial}"
        try:
            self.view.show(state.qpos, state.qvel,
                           caption(f"seed {self.seed}, {kind}", state.steps * CONTROL_TIMESTEP,
                                   state.qpos[1], state.force))
        except RuntimeError as error:       # the viewer died: learning goes on unwatched
            warnings.warn(f"stopped watching seed {self.seed}: {error}", RuntimeWarning)
            self._due = math.inf
            return
        self.frames += 1
