"""What every comparison shares: the row it reports, a rate timer, the suite peer."""

import dataclasses
import itertools
import time

import numpy as np
from dm_control import suite


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One row of the benchmark table: `ratio = ours / peer`, met when >= `target`; a
    peer figure with no target (None) sets nothing to meet."""

    name: str
    ours: float
    peer: float
    unit: str
    target: float | None

    @property
    def ratio(self) -> float:
        return self.ours / self.peer

    @property
    def met(self) -> bool | None:
        """Whether the ratio reaches the target; None without one."""
        return None if self.target is None else self.ratio >= self.target

    def as_dict(self) -> dict:
        return {**dataclasses.asdict(self), "ratio": self.ratio}


def rate(fn, work, min_seconds=0.5, repeats=3):
    """Units of `work` per second done by `fn()`, the best of `repeats` timings.

    Each timing calls `fn` until at least `min_seconds` have passed, so that short
    calls are not swamped by the timer; the best timing is the least disturbed.
    """
    best = 0.0
    for _ in range(repeats):
        calls, start = 0, time.perf_counter()
        while True:
            fn()
            calls += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_seconds:
                break
        best = max(best, calls * work / elapsed)
    return best


def env_rates(candidates, envs, quick):
    """`interleaved_rates` of the candidates stepping vector environments `envs` (at the
    quick or the full timing), closing every one of them afterwards, whatever happens."""
    try:
        return interleaved_rates(candidates, min_seconds=0.2 if quick else 0.5)
    finally:
        for env in envs:
            env.close()


def stepper(step, actions):
    """A call that steps `step` with the next row of `actions` each time, round and round."""
    rows = itertools.cycle(actions)
    return lambda: step(next(rows))


def interleaved_rates(candidates, min_seconds, rounds=3):
    """{name: best rate} of `candidates` ({name: (work of one call, call)}), each timed
    once per round for `rounds` rounds, so that a change in the machine's load
    disturbs them alike."""
    rates = dict.fromkeys(candidates, 0.0)
    for _ in range(rounds):
        for name, (work, call) in candidates.items():
            rates[name] = max(rates[name], rate(call, work, min_seconds, repeats=1))
    return rates


def suite_step():
    """The learners' peer: dm_control's suite cartpole (`control_timestep` 0.02 s),
    `env.step` with uniform random actions, as a call."""
    env = suite.load("cartpole", "balance", environment_kwargs={"control_timestep": 0.02})
    env.reset()
    actions = itertools.cycle(np.random.default_rng(0).uniform(-1, 1, (1000, 1)))
    return lambda: env.step(next(actions))
