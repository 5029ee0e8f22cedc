"""Continuous and goal reinforcement (section 5's last experiments), over seeds.

Continuous: on `balance_continuous` (reward −|θ|/12° each step, −1 on failure) the
chapter's controller "was able to learn to balance the pendulum in just a few seconds
of simulated time"; here, per seed, the simulated time of learning before its first
600 s trial, under both judgements ((a) that learning trial, (b) a greedy trial after
it), with the tuned preset "continuous" (`rl.svic.presets`). Goal: on `goal` (−0.001
each step, +10 on reaching |x − 1 m| < 0.1 m, |θ| < 3°, |ẋ| < 0.2 m/s, which ends the
trial, −1 on failure) with the cart position in the state (the preset "goal"), a trial
ends at the goal, at failure or at the goal trial's time limit; a seed has learned to
reach the goal at the first trial by which 8 of its last 10 reached it (`learned_trial`),
and the run stops once every seed has.

    results = run(ReinforcementConfig(seeds=4, continuous_trials=10, goal_trials=10))
    write(results, "out/reinforcement")
"""

import dataclasses
import math
import pathlib
import time

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.common.stats import censored_quantiles
from rl.experiments import common, summary
from rl.svic import SVIC, SVICConfig, presets, summarize
from tasks.checks import check_count, is_real

FEW_SECONDS = 10.0          # "a few seconds of simulated time", read generously
LEARNED_WINDOW, LEARNED_HITS = 10, 8
CONTINUOUS_PRESET, GOAL_PRESET = "continuous", "goal"


@dataclasses.dataclass(frozen=True)
class ReinforcementConfig(SeedRange):
    """The two experiments.

    Attributes:
      seeds, first_seed: the seeds of both, one batch each.
      continuous_trials: trial budget on balance_continuous.
      goal_trials: trials per seed on goal at most (the run stops once every seed
        has learned).
      goal_time_limit: s before a goal trial that neither fails nor reaches the goal ends.
      learner: a JSON object of SVICConfig fields to change ("" for none).
    """

    seeds: int = 32
    first_seed: int = 0
    continuous_trials: int = 100
    goal_trials: int = 200
    goal_time_limit: float = 30.0
    learner: str = ""

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("continuous_trials", self.continuous_trials)
        check_count("goal_trials", self.goal_trials, minimum=LEARNED_WINDOW)
        if not is_real(self.goal_time_limit) or not self.goal_time_limit > 0:
            raise ValueError(f"goal_time_limit must be a positive number, "
                             f"got {self.goal_time_limit!r}")
        self.continuous_config()
        self.goal_config()

    def continuous_config(self):
        """The preset "continuous" (judgement (b), simulated seconds), then `learner`."""
        return SVICConfig.preset(CONTINUOUS_PRESET, **{
            "max_trials": self.continuous_trials, **common.learner_overrides(self.learner),
            "task": "balance_continuous"})

    def goal_config(self):
        """The preset "goal" (state (θ, θ̇, ẋ, x)), then `learner`."""
        return SVICConfig.preset(GOAL_PRESET, **{
            "max_trials": self.goal_trials, **common.learner_overrides(self.learner),
            "task": "goal", "time_limit": self.goal_time_limit,
            "stop_when_balanced": False, "greedy_trials": False})


def reached_goal(record):
    """Whether a goal trial ended at the goal: neither failed nor cut at the time limit."""
    return not record.failed and not record.balanced


def learned_trial(hits):
    """The trial (from 1) by which a seed has learned to reach the goal, given whether
    each of its trials reached it: the first at which at least LEARNED_HITS of the last
    LEARNED_WINDOW trials did (so the earliest is trial LEARNED_HITS); None if none."""
    hits = [bool(h) for h in hits]
    for trial in range(LEARNED_HITS, len(hits) + 1):
        if sum(hits[max(0, trial - LEARNED_WINDOW):trial]) >= LEARNED_HITS:
            return trial
    return None


def train_goal(config, seeds, stop_when_learned=False, progress=None):
    """Runs SVIC with `config` (the goal task) on `seeds`; with `stop_when_learned`
    it stops once every seed has learned (`learned_trial`). Returns the records."""
    if not isinstance(config, SVICConfig) or config.task != "goal":
        raise ValueError(f"config must be an SVICConfig of the goal task, got {config!r}")
    learner = SVIC(config, seeds, nthread=1)
    hits = {seed: [] for seed in seeds}
    learning = set(seeds)
    for record in learner.train():
        if progress is not None:
            progress(record)
        hits[record.seed].append(reached_goal(record))
        if sum(hits[record.seed][-LEARNED_WINDOW:]) >= LEARNED_HITS:
            learning.discard(record.seed)
        if stop_when_learned and not learning:
            break
    return list(learner.records)


def goal_run_seeds(config, seeds):
    """The goal task as one tuning or sweep job (`rl.tune`, `rl.runners.sweep`), stopping once
    every seed has learned: a dict per seed of the trial by which it learned to reach
    the goal ("trials_to_learn", None if not within max_trials) and the failures before
    that ("failures_to_learn"), with the trials run and those that reached it."""
    records = train_goal(config, seeds, stop_when_learned=True)
    out = []
    for seed in seeds:
        own = [r for r in records if r.seed == seed]
        trial = learned_trial(reached_goal(r) for r in own)
        out.append({"seed": seed, "trials": len(own),
                    "reached": sum(reached_goal(r) for r in own),
                    "trials_to_learn": trial,
                    "failures_to_learn": (None if trial is None
                                          else sum(r.failed for r in own[:trial]))})
    return out


def learning_time(records, seeds):
    """Per seed and judgement: the simulated seconds of learning before the first
    balanced trial (NaN if none), and whether it balanced."""
    out = {}
    for judgement, prefix in common.JUDGEMENTS.items():
        seconds, balanced = [], []
        for row in summarize(records, seeds):
            trial = row[f"{prefix}balanced_trial"]
            own = [r for r in records if r.seed == row["seed"]]
            seconds.append(common.seconds_to_balance(own, trial, judgement))
            balanced.append(trial is not None)
        out[judgement] = (np.array(seconds), np.array(balanced))
    return out


def goal_outcomes(records, seeds):
    """Per seed: the trial by which it learned to reach the goal (`learned_trial`, None
    if not within its trials), the failures before it, the trials run and those that
    reached the goal, and the first that did."""
    rows = []
    for seed in seeds:
        own = [r for r in records if r.seed == seed]
        hits = [reached_goal(r) for r in own]
        learned = learned_trial(hits)
        rows.append({"seed": seed, "trials": len(own), "reached": int(sum(hits)),
                     "first_reached": next((r.trial for r, hit in zip(own, hits) if hit), None),
                     "learned": learned is not None, "learned_trial": learned,
                     "failures_to_learn": (None if learned is None
                                           else int(sum(r.failed for r in own[:learned]))),
                     "failed": int(sum(r.failed for r in own)),
                     "timed_out": int(sum(r.balanced for r in own))})
    return rows


def goal_stats(rows, budget):
    """Share of seeds that learned, and the quartiles of the trials it took (order
    statistics, a seed that never learned counting as beyond the budget, inf)."""
    learned = np.array([r["learned"] for r in rows])
    trials = np.array([r["learned_trial"] if r["learned"] else budget for r in rows],
                      dtype=float)
    q1, median, q3 = censored_quantiles(trials, learned)
    return {"learned": float(learned.mean()), "q1": q1, "median": median, "q3": q3,
            "max": float(trials.max()) if learned.all() else math.inf}


def run(config, progress=None):
    """Runs both experiments; returns a dict of results."""
    seeds = config.seed_list
    start = time.process_time()
    _, continuous = common.train(config.continuous_config(), seeds, progress)
    middle = time.process_time()
    goal = train_goal(config.goal_config(), seeds, stop_when_learned=True, progress=progress)
    end = time.process_time()
    times = learning_time(continuous, seeds)
    stats = {}
    for judgement, (seconds, balanced) in times.items():
        values = np.where(balanced, seconds, np.inf)
        q = [float(np.quantile(values, p, method="inverted_cdf")) for p in (0.25, 0.5, 0.75)]
        stats[judgement] = {"q1": q[0], "median": q[1], "q3": q[2],
                            "balanced": float(balanced.mean()),
                            "failures": common.judgement_stats(continuous, seeds, judgement)}
    rows = goal_outcomes(goal, seeds)
    return {"config": config, "seeds": seeds, "continuous": continuous, "goal": goal,
            "times": times, "continuous_stats": stats, "goal_rows": rows,
            "goal_stats": goal_stats(rows, config.goal_trials),
            "cpu_s": {"continuous": middle - start, "goal": end - middle}}


def _provenance(name):
    """A preset's origin for a report: its study, tuning seeds and trials."""
    found = presets.preset(name)
    return (f"the preset `{name}` (`rl/svic/presets/{name}.json`: study "
            f"`{found.provenance['study']}`, {found.provenance['trials']} trials on the tuning "
            f"seeds {found.tuning_seeds()}, never these)")


def _settings(config, keys):
    return ", ".join(f"{k} = {common.setting(getattr(config, k))}" for k in keys)


_CONTINUOUS_KEYS = ("greedy_probability", "learning_rate", "discount", "initial_value",
                    "trace", "num_partitions", "resolution", "offsets")
_GOAL_KEYS = ("greedy_probability", "exploration_decay", "learning_rate", "discount",
              "initial_value", "trace", "num_partitions", "resolution", "cart_bounds",
              "collision_free")


def continuous_report(results):
    """The continuous reinforcement section."""
    config = results["config"]
    lines, verdicts = [], []
    for judgement, stats in results["continuous_stats"].items():
        failures = stats["failures"]
        lines.append(f"| {common.JUDGEMENT_NAMES[judgement]} | {stats['balanced']:.0%} "
                     f"| {common.fmt(stats['q1'])} | {common.fmt(stats['median'])} "
                     f"| {common.fmt(stats['q3'])} | {common.fmt(failures['median'])} "
                     f"({common.fmt(failures['q1'])}–{common.fmt(failures['q3'])}) "
                     f"| {common.fmt(failures['median_peak_speed'])} |")
        holds = stats["median"] <= FEW_SECONDS
        verdicts.append(f"- {common.JUDGEMENT_NAMES[judgement]}: median "
                        f"{common.fmt(stats['median'])} s of simulated learning — "
                        f"\"a few seconds\" **{'holds' if holds else 'does not hold'}** "
                        f"(read as ≤ {FEW_SECONDS:g} s).")
    return f"""## Continuous reinforcement

`scripts/reinforcement.py`: SVIC on `balance_continuous` (−|θ|/12° each step, −1 on
failure), seeds {config.first_seed}–{config.first_seed + config.seeds - 1}, at most
{config.continuous_trials} trials, with {_provenance(CONTINUOUS_PRESET)}, tuned by judgement
(b) on the simulated seconds of learning before balance: {_settings(
        config.continuous_config(), _CONTINUOUS_KEYS)}. The measure: simulated seconds of
learning before the first 600 s trial (quartiles over all seeds; — is beyond the budget),
and failures before it. CPU time: {results['cpu_s']['continuous']:.0f} s.

| balance judged by | balanced | Q1 [s] | median [s] | Q3 [s] | failures, median (quartiles) | median peak \\|ẋ\\| [m/s] |
|---|---|---|---|---|---|---|
{chr(10).join(lines)}

The chapter: "learn to balance the pendulum in just a few seconds of simulated time".
{chr(10).join(verdicts)}

![continuous and goal](reinforcement.png)
"""


def goal_report(results):
    """The goal reinforcement section."""
    config = results["config"]
    goal, stats = results["goal_rows"], results["goal_stats"]
    ever = [r for r in goal if r["reached"]]
    firsts = [r["first_reached"] for r in ever]
    first_text = (f"the first reach came at trial {np.median(firsts):g} (median; quartiles "
                  f"{np.percentile(firsts, 25):g}–{np.percentile(firsts, 75):g})"
                  if firsts else "no seed reached it")
    failures = [r["failures_to_learn"] for r in goal if r["learned"]]
    failure_text = (f"; the failures before it: median {np.median(failures):g}, most "
                    f"{max(failures)}" if failures else "")
    return f"""## Goal reinforcement

`scripts/reinforcement.py`: SVIC on `goal` (−0.001 each step, +10 on reaching
|x − 1 m| < 0.1 m, |θ| < 3°, |ẋ| < 0.2 m/s, −1 on failure; the chapter gives these only in
words, the numbers are ours), seeds {config.first_seed}–{config.first_seed + config.seeds - 1},
each trial ending at the goal, at failure or after {config.goal_time_limit:g} s. The state is
(θ, θ̇, ẋ, x): without the cart position the learner cannot know where the goal is. The
settings are {_provenance(GOAL_PRESET)}, tuned on the trials until the seed has learned:
{_settings(config.goal_config(), _GOAL_KEYS)}. A seed has **learned** at the first trial by
which {LEARNED_HITS} of its last {LEARNED_WINDOW} trials reached the goal (learning trials,
exploration and all); the run stops once every seed has, or after {config.goal_trials}
trials. CPU time: {results['cpu_s']['goal']:.0f} s.

**{stats['learned']:.0%} of seeds learned within {config.goal_trials} trials**, at trial
{common.fmt(stats['median'])} (median; quartiles {common.fmt(stats['q1'])}–{common.fmt(stats['q3'])},
latest {common.fmt(stats['max'])}; — is beyond the budget){failure_text}.
{len(ever) / len(goal):.0%} reached it at least once, and {first_text}.
"""


def report(results):
    """The markdown: the continuous and the goal sections."""
    return continuous_report(results) + "\n" + goal_report(results)


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): "a few seconds of simulated
    time" under each judgement, and the trials by which the goal is learned."""
    config, seeds = results["config"], len(results["seeds"])
    rows = []
    for judgement, stats in results["continuous_stats"].items():
        holds = stats["median"] <= FEW_SECONDS
        rows.append(summary.row(
            "Continuous reinforcement: learns to balance in a few seconds of simulated "
            f"time — {common.JUDGEMENT_NAMES[judgement][:3]} judgement",
            f"\"a few seconds\" (read as ≤ {FEW_SECONDS:g} s)",
            common.fmt(stats["median"]) + ("" if math.isinf(stats["median"]) else " s"),
            summary.quartiles(stats["q1"], stats["q3"], stats["balanced"], unit=" s"),
            seeds, config.continuous_trials, "holds" if holds else "does not hold"))
    goal = results["goal_stats"]
    rows.append(summary.row(
        f"Goal reinforcement: learns to reach the goal ({LEARNED_HITS} of the last "
        f"{LEARNED_WINDOW} trials reach it)",
        "none: the chapter describes the task, not a result",
        f"trial {common.fmt(goal['median'])}",
        f"quartiles {common.fmt(goal['q1'])}–{common.fmt(goal['q3'])}; "
        f"{goal['learned']:.0%} learned", seeds, config.goal_trials,
        "half or more learn" if goal["learned"] >= 0.5 else "fewer than half learn"))
    return rows


def plot(results, path):
    """Left: ECDF of learning time before the first 600 s trial; right: of the trial by
    which the goal was learned."""
    plt = common.pyplot()

    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    n = len(results["seeds"])
    for judgement, style in (("learning", "-"), ("greedy", "--")):
        seconds, balanced = results["times"][judgement]
        values = np.sort(seconds[balanced])
        axes[0].step(np.concatenate([[0], values]),
                     np.concatenate([[0], np.arange(1, values.size + 1) / n]), style,
                     where="post", label=common.JUDGEMENT_NAMES[judgement])
    axes[0].axvline(FEW_SECONDS, color="C3", ls=":", label=f"'a few seconds' ({FEW_SECONDS:g} s)")
    axes[0].set_xscale("symlog", linthresh=1.0)
    axes[0].set_xlabel("simulated learning time before the first 600 s trial [s]")
    axes[0].set_ylabel("share of seeds")
    axes[0].set_ylim(0, 1)
    axes[0].legend(fontsize=7)
    axes[0].set_title("continuous reinforcement")
    learned = np.sort([r["learned_trial"] for r in results["goal_rows"] if r["learned"]])
    axes[1].step(np.concatenate([[0], learned]),
                 np.concatenate([[0], np.arange(1, learned.size + 1) / n]), where="post")
    axes[1].set_xlim(0, results["config"].goal_trials)
    axes[1].set_xlabel(f"trial by which {LEARNED_HITS} of the last {LEARNED_WINDOW} "
                       f"reached the goal")
    axes[1].set_ylabel("share of seeds learned")
    axes[1].set_ylim(0, 1)
    axes[1].set_title("goal reinforcement")
    common.save_figure(figure, path)


def write(results, out):
    """Writes continuous.csv, goal.csv (one row per trial and seed), goal_seeds.csv,
    the figure, summary.json and report.md."""
    out = pathlib.Path(out)
    for name in ("continuous", "goal"):
        header, rows = common.record_rows(results[name])
        io.write_csv_atomic(out / f"{name}.csv", header, rows)
    goal = results["goal_rows"]
    io.write_csv_atomic(out / "goal_seeds.csv", list(goal[0]),
                        [["" if v is None else (int(v) if isinstance(v, bool) else v)
                          for v in row.values()] for row in goal])
    plot(results, out / "reinforcement.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
