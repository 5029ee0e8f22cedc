"""What SVIC reports: a `TrialRecord` per trial and seed, `summarize` of them per seed, and a
seed's `LiveState` to watch it learn."""

import math
import typing

import numpy as np


class TrialRecord(typing.NamedTuple):
    """One learning trial of one seed, and the greedy trial after it.

    Attributes:
      seed: the seed; trial: 1, 2, ... ; steps: its 0.02 s steps.
      failed: it ended in failure; balanced: it lasted the time limit (judgement a).
      peak_speed: max |ẋ| over the trial [m/s]; final_position: |x| at its end [m].
      greedy_steps, greedy_balanced, greedy_peak_speed, greedy_final_position:
        the same of the greedy trial after it (judgement b; with greedy_starts
        n > 1, of the last of the greedy trials in a row, balanced when n
        lasted, the peak over all of them); -1, False, NaN, NaN without one
        (greedy_trials off, or a greedy trial already balanced).
      clipped: the seed's learning states so far that lay outside the CMAC's box.
    """

    seed: int
    trial: int
    steps: int
    failed: bool
    balanced: bool
    peak_speed: float
    final_position: float
    greedy_steps: int
    greedy_balanced: bool
    greedy_peak_speed: float
    greedy_final_position: float
    clipped: int

    def as_dict(self) -> dict:
        """Plain Python values (NaN as None), one JSON row."""
        return {name: (None if isinstance(value, float) and math.isnan(value) else value)
                for name, value in self._asdict().items()}

    @classmethod
    def from_dict(cls, data):
        return cls(**{name: (math.nan if data[name] is None else data[name])
                      for name in cls._fields})


def summarize(records, seeds):
    """Per seed, what its trials came to: a list of dicts (seed order).

    failures: failed learning trials before the first balanced one (all of them
    if none balanced); balanced_trial: that trial's number, or None; the same
    for the greedy judgement (greedy_failures counts failed learning trials
    before the first balanced greedy trial); peak_speed and final_position of
    the first balanced trial of each judgement.
    """
    out = []
    for seed in seeds:
        own = [r for r in records if r.seed == seed]
        row = {"seed": seed, "trials": len(own)}
        for prefix, balanced, peak, final in (
                ("", "balanced", "peak_speed", "final_position"),
                ("greedy_", "greedy_balanced", "greedy_peak_speed", "greedy_final_position")):
            first = next((r for r in own if getattr(r, balanced)), None)
            before = own if first is None else own[:first.trial - 1]
            row[f"{prefix}failures"] = sum(r.failed for r in before)
            row[f"{prefix}balanced_trial"] = None if first is None else first.trial
            row[f"{prefix}peak_speed"] = None if first is None else getattr(first, peak)
            row[f"{prefix}final_position"] = None if first is None else getattr(first, final)
        out.append(row)
    return out


class LiveState(typing.NamedTuple):
    """A seed's cart-pole now: its learning trial (from 1), whether it is in the
    greedy trial after that one, and its simulator's `MemberState` fields."""

    trial: int
    greedy: bool
    qpos: np.ndarray
    qvel: np.ndarray
    force: float
    steps: int
