"""What every comparison shares: the row it reports and a rate timer."""

import dataclasses
import time


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One row of the benchmark table: `ratio = ours / peer`, met when >= `target`."""

    name: str
    ours: float
    peer: float
    unit: str
    target: float

    @property
    def ratio(self) -> float:
        return self.ours / self.peer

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
