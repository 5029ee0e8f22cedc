"""What the SVIC experiments share: their options (a learner's overrides, lists of
names), learners run to their end, per-seed failures under both judgements, the check
of the chapter's claim, and rows of trial records."""

import json
import math

import numpy as np

from rl.common import io
from rl.common.fields import known_fields
from rl.common.stats import censored_quantiles
from rl.svic import SVIC, SVICConfig, TrialRecord, summarize
from tasks.cartpole_logic import CONTROL_TIMESTEP

CLAIM_FAILURES = 38          # "The system was able to learn to balance the pendulum with only 38 failures."
JUDGEMENTS = {"learning": "", "greedy": "greedy_"}
JUDGEMENT_NAMES = {"learning": "(a) the learning trial lasts the time limit",
                   "greedy": "(b) a greedy trial after it lasts the time limit"}
TRIAL_FIELDS = TrialRecord._fields


def judgement_name(judgement, config):
    """`JUDGEMENT_NAMES[judgement]`, naming judgement (b)'s n greedy trials in a row where the
    `SVICConfig` asks for more than one (`greedy_starts`)."""
    if judgement == "greedy" and config.greedy_starts > 1:
        return (f"(b) {config.greedy_starts} greedy trials in a row after it, each from its own "
                "start, last the time limit")
    return JUDGEMENT_NAMES[judgement]


def pyplot():
    """matplotlib.pyplot on the off-screen Agg backend, imported when a figure is drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(figure, path):
    """Lays out `figure`, writes it to `path` atomically and closes it."""
    figure.tight_layout()
    io.write_figure_atomic(path, figure)
    pyplot().close(figure)


def learner_overrides(text, config_type=SVICConfig):
    """Parses a JSON object of `config_type` fields (an experiment's `learner` option);
    "" is none. Raises ValueError naming `learner` and what is wrong."""
    if not text:
        return {}
    what = f"learner must be a JSON object of {config_type.__name__} fields"
    try:
        data = json.loads(text)
    except ValueError as error:
        raise ValueError(f"{what}, got {text!r}: {error}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{what}, got {text!r}")
    try:
        return known_fields(config_type, data)
    except ValueError as error:
        raise ValueError(f"learner: {error}") from None


def name_list(text, field, allowed=None, at_least_one=False):
    """The names in an experiment's comma-separated option `text` (`field`: its name),
    in order; "" names none.

    Raises:
      TypeError: `text` is not a string.
      ValueError: a name is not in `allowed` (where given), or none is named where
        `at_least_one`.
    """
    kinds = f" of {tuple(allowed)}" if allowed is not None else ""
    if not isinstance(text, str):
        raise TypeError(f"{field} must be a comma-separated list{kinds}, got {text!r}")
    names = [name.strip() for name in text.split(",") if name.strip()]
    if (at_least_one and not names) or (
            allowed is not None and any(name not in allowed for name in names)):
        raise ValueError(f"{field} must be a comma-separated list{kinds}, got {text!r}")
    return names


def chapter_preset(name, **changes):
    """`SVICConfig.preset(name, **changes)`; ValueError unless it is of the chapter's task
    (its force and actions; any track)."""
    svic = SVICConfig.preset(name, **changes)
    chapter = SVICConfig(time_limit=svic.time_limit, track_limit=svic.track_limit)
    if svic.task_config() != chapter.task_config() or svic.integrator != chapter.integrator:
        raise ValueError(f"tuned: preset {name!r} is not of the chapter's task")
    return svic


def train(config, seeds, progress=None):
    """Runs SVIC with `config` on `seeds` (one batch, one thread) to its end.

    Returns:
      (learner, records); `progress` (a callable on each record) if given.
    """
    learner = SVIC(config, seeds, nthread=1)
    for record in learner.train():
        if progress is not None:
            progress(record)
    return learner, list(learner.records)


def seconds_to_balance(own, trial, judgement):
    """Simulated seconds of learning before balance of one seed's records `own` (in
    trial order) whose first balanced trial under `judgement` is `trial` (None: never,
    NaN): (a) the learning trials before the balanced one; (b) those up to and
    including the learning trial after which the greedy trial balanced."""
    if trial is None:
        return math.nan
    upto = trial - 1 if judgement == "learning" else trial
    return sum(r.steps for r in own[:upto]) * CONTROL_TIMESTEP


def simulated_budget(config):
    """The simulated seconds a seed can learn for at most, max_trials × time_limit: what
    one that never balanced counts as when tuning by seconds."""
    return config.max_trials * config.time_limit


def run_seeds(config, seeds):
    """`config` on `seeds` as one sweep job (`rl.runners.sweep`): a dict per seed, in order, of
    `summarize`'s row, its failures and simulated seconds of learning before balance
    under each judgement (None if it never balanced) and its trial records
    (`TrialRecord.as_dict`, with "index", the record's place in the learner's
    `records`, in the order the trials ended)."""
    if not isinstance(config, SVICConfig):
        raise TypeError(f"config must be an SVICConfig, got {type(config).__name__}")
    learner, records = train(config, seeds)
    out = []
    for row in learner.summary():
        own = [r for r in records if r.seed == row["seed"]]
        for judgement, prefix in JUDGEMENTS.items():
            trial = row[f"{prefix}balanced_trial"]
            row[f"{judgement}_failures_to_balance"] = (
                row[f"{prefix}failures"] if trial is not None else None)
            row[f"{judgement}_seconds_to_balance"] = (
                None if trial is None else seconds_to_balance(own, trial, judgement))
        row["records"] = [{**r.as_dict(), "index": i} for i, r in enumerate(records)
                          if r.seed == row["seed"]]
        out.append(row)
    return out


def failures(records, seeds, judgement):
    """Per seed: (failures before the first balanced trial, balanced) under `judgement`
    ("learning" or "greedy"); an unbalanced seed's count is all its failures."""
    prefix = JUDGEMENTS[judgement]
    rows = summarize(records, seeds)
    count = np.array([row[f"{prefix}failures"] for row in rows], dtype=float)
    balanced = np.array([row[f"{prefix}balanced_trial"] is not None for row in rows])
    return count, balanced


def claim_verdict(quartiles, claim=CLAIM_FAILURES):
    """Whether the chapter's "balances after `claim` failures" holds for these
    (Q1, median, Q3): "does not hold" when fewer than half the seeds balance (the
    median is beyond the budget) or a quarter need more; "holds" when the claim lies
    in the interquartile range; "holds (fewer failures)" when three quarters of the
    seeds need fewer."""
    q1, median, q3 = quartiles
    if math.isinf(median):
        return "does not hold"
    if q1 <= claim <= q3:
        return "holds"
    if q3 < claim:
        return "holds (fewer failures)"
    return "does not hold"


def setting(value):
    """A learner's setting for a report: floats as `fmt` writes them, sequences as
    (a, b, ...), the rest as they are."""
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(setting(v) for v in value) + ")"
    return fmt(value) if isinstance(value, float) else str(value)


def fmt(value, digits=3):
    """A number for a report: inf as "—" (not reached), ints plainly."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if isinstance(value, float) and math.isinf(value):
        return "—"
    if float(value).is_integer():
        return str(int(value))
    return f"{value:.{digits}g}"


def judgement_stats(records, seeds, judgement, speed_bound=None):
    """The headline numbers of one judgement: quartiles of failures before balance,
    share balanced, the verdict on the claim, and the balanced trials' median peak
    |ẋ| and final |x| (and the share within `speed_bound`, the box's ẋ bound)."""
    count, balanced = failures(records, seeds, judgement)
    quartiles = censored_quantiles(count, balanced)
    prefix = JUDGEMENTS[judgement]
    rows = summarize(records, seeds)
    peaks = np.array([r[f"{prefix}peak_speed"] for r in rows if r[f"{prefix}balanced_trial"]],
                     dtype=float)
    finals = np.array([r[f"{prefix}final_position"] for r in rows
                       if r[f"{prefix}balanced_trial"]], dtype=float)
    stats = {"judgement": judgement, "seeds": len(seeds), "q1": quartiles[0],
             "median": quartiles[1], "q3": quartiles[2], "balanced": float(balanced.mean()),
             "verdict": claim_verdict(quartiles),
             "median_peak_speed": float(np.median(peaks)) if peaks.size else math.nan,
             "max_peak_speed": float(np.max(peaks)) if peaks.size else math.nan,
             "median_final_position": float(np.median(finals)) if finals.size else math.nan,
             "max_final_position": float(np.max(finals)) if finals.size else math.nan}
    if speed_bound is not None:
        stats["within_speed_bound"] = (float(np.mean(peaks <= speed_bound)) if peaks.size
                                       else math.nan)
    return stats


def speed_bound(config):
    """The CMAC box's ẋ bound: the smaller of |lower|, |upper| of ẋ [m/s]."""
    return float(min(abs(config.lower[2]), abs(config.upper[2])))


def record_rows(records, **extra):
    """Trial records as CSV rows (extra columns first), NaN as ""."""
    header = [*extra, *TRIAL_FIELDS]
    rows = []
    for record in records:
        values = [("" if isinstance(v, float) and math.isnan(v) else
                   (int(v) if isinstance(v, bool) else v)) for v in record]
        rows.append([*extra.values(), *values])
    return header, rows


def time_til_failure(records, seeds, max_trials, time_limit, judgement="learning"):
    """Time-til-failure [s] of each seed's trials, (seeds, max_trials): the learning
    trials, or ("greedy") the greedy trial after each. Once a seed has balanced by
    that judgement its later trials hold the time limit (it stopped, or its greedy
    trials did); a seed that ran out of trials is NaN after its last."""
    out = np.full((len(seeds), max_trials), np.nan)
    index = {seed: i for i, seed in enumerate(seeds)}
    last = {}
    for r in records:
        steps = r.steps if judgement == "learning" else r.greedy_steps
        if steps >= 0:
            out[index[r.seed], r.trial - 1] = steps * CONTROL_TIMESTEP
        last[r.seed] = r
    balanced = "balanced" if judgement == "learning" else "greedy_balanced"
    for seed in last:
        own = [r for r in records if r.seed == seed and getattr(r, balanced)]
        if own:
            out[index[seed], own[0].trial:] = time_limit
    return out
