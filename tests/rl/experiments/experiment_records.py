"""Trial records made to order for the SVIC experiments' tests."""

from rl.svic import TrialRecord


def seed_records(seed, failures, balanced=True, greedy_after=None, peak=1.0):
    """`failures` failed trials, then (if balanced) one 600 s trial; the greedy trial
    balances after learning trial `greedy_after` (None: never)."""
    out = []
    for trial in range(1, failures + 2 if balanced else failures + 1):
        last = balanced and trial == failures + 1
        greedy = greedy_after is not None and trial >= greedy_after
        out.append(TrialRecord(seed, trial, 30000 if last else 100, not last, last,
                               peak, 5.0, 30000 if greedy else 50, greedy,
                               peak if greedy else 0.5, 3.0, 0))
    return out
