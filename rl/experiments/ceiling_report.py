"""The ceiling's report (`rl.experiments.ceiling`): the dynamic programme's best chance of
lasting the time limit under exploration, each controller's share of trials beside it, what
that means for a learner's failures before balance, the claims' rows and the figure.
"""

import math

import numpy as np

from rl.experiments import common, summary
from tasks import cartpole_logic as logic

TUNING_SEEDS = (3000, 3015)     # the seeds the controllers' defaults were chosen on
TUNED = ("lqr_deadband", "expectimax_depth", "expectimax_failure_cost", "survival_depth")
CHAPTER_TRIAL = 39      # the chapter's learner lasted 600 s on its 39th trial
LAB_BUDGET = 300        # Figure14Config's trial budget


def expected_failures(share):
    """(1 − p)/p, the expected failed trials before the first success at per-trial p."""
    return math.inf if share == 0 else (1 - share) / share


def within(share, trials_count):
    """1 − (1 − p)^N, the chance of a success within N trials at per-trial p."""
    return 1 - (1 - share) ** trials_count


def place(stats, ceiling):
    """Where `ceiling` lies against a controller's Wilson interval: inside, above, below."""
    return ("inside" if stats["low"] <= ceiling <= stats["high"] else
            "above" if ceiling > stats["high"] else "below")


def _task_words(config):
    track = ("an unbounded track" if config.track_limit is None
             else f"a ±{config.track_limit:g} m track")
    actions = "+F, −F, none" if config.num_actions == 3 else "+F, −F"
    return f"±{config.force:g} N ({config.num_actions} actions: {actions}) on {track}"


def _exploring(entry, xi):
    off = entry["greedy_probability"] == 1 and xi < 1
    return "off (ξ = 1)" if off else f"ξ = {entry['greedy_probability']:g}"


def _row(entry, xi):
    s = entry["stats"]
    per = 1e5
    return (f"| {entry['controller']} | {_exploring(entry, xi)} | {s['survived']}/{s['trials']} "
            f"| **{s['share']:.0%}** | {s['low']:.0%}–{s['high']:.0%} "
            f"| {s['hazard'] * per:.3g} "
            f"({s['hazard_low'] * per:.2g}–{s['hazard_high'] * per:.2g}) "
            f"| {s['min_s']:.3g} | {s['q1_s']:.4g} | {s['median_s']:.4g} | {s['q3_s']:.4g} "
            f"| {s['cpu_per_trial_s']:.3g} |")


def _failures_words(share):
    failures = expected_failures(share)
    return "—" if math.isinf(failures) else f"{failures:.2f}"


def _meaning(name, share):
    return (f"- p = {share:.2f} ({name}): expected failures before the first {{limit}} trial "
            f"(1 − p)/p = {_failures_words(share)}; a success within 10 trials "
            f"{within(share, 10):.1%}, within {CHAPTER_TRIAL} {within(share, CHAPTER_TRIAL):.1%}, "
            f"within {LAB_BUDGET} {within(share, LAB_BUDGET):.1%}.")


def report(results):
    """The markdown section: the dynamic programme's ceiling, each controller's share of
    trials survived with and without exploration, and what it means for a learner."""
    config = results["config"]
    table = results["table"]
    xi = config.greedy_probability
    limit = f"{config.time_limit:g} s"
    best = next(r for r in results["runs"]
                if r["controller"] == results["best"] and r["greedy_probability"] == xi)
    stats = best["stats"]
    ceiling = table["ceiling"]
    unbounded = config.track_limit is None
    bound_words = ("exact up to its grid" if unbounded else
                   "an upper bound here: it leaves the track limit out")
    meaning = "\n".join(_meaning(name, share).format(limit=limit) for name, share in (
        ("the dynamic programme's ceiling", ceiling),
        (f"the best controller's share, {best['controller']}", stats["share"])))
    if within(ceiling, LAB_BUDGET) > 0.99 and ceiling >= 0.05:
        verdict = (f"The exploration caps a trial's chance of lasting {limit} at about "
                   f"{ceiling:.0%}, but it does not forbid balancing early: a learner as good "
                   f"as the best of these would fail {_failures_words(ceiling)} times on average "
                   f"before its first {limit} trial once it had learned. A "
                   f"learner that fails judgement (a) in every one of hundreds of trials is held "
                   f"back by what it learned, not by the exploration alone.")
    else:
        verdict = (f"At about {ceiling:.1%} per trial, even a perfect controller would likely "
                   f"not last {limit} within {LAB_BUDGET} trials: here the exploration itself "
                   f"bounds the judgement.")
    settings = (f"lqr deadband {config.lqr_deadband:g}·F; expectimax depth "
                f"{config.expectimax_depth}, failure cost {config.expectimax_failure_cost:g}; "
                f"survival depth {config.survival_depth} on a {config.table_angle_points}×"
                f"{config.table_rate_points} table after {config.table_steps} backups")
    defaults = type(config)()
    tuned = all(getattr(config, name) == getattr(defaults, name) for name in TUNED)
    provenance = (f"are the defaults, chosen on seeds {TUNING_SEEDS[0]}–{TUNING_SEEDS[1]}"
                  if tuned else "are set by hand, not the defaults chosen on seeds "
                  f"{TUNING_SEEDS[0]}–{TUNING_SEEDS[1]}")
    rows = "\n".join(_row(entry, xi) for entry in results["runs"])
    cpu = table["cpu_s"] + sum(float(entry["outcome"]["cpu_s"]) for entry in results["runs"])
    return f"""## A ceiling for judgement (a): lasting {limit} with {1 - xi:.0%} of the actions random

`scripts/ceiling.py`. The chapter counts SVIC as balanced when a learning trial lasts
{limit}, judgement (a); judgement (b) asks it of a greedy trial after it, with exploration
and learning off. A learning trial explores: with ξ = {xi:g} constant, a share 1 − ξ of its
actions are random. How much of the failure to balance by (a) is the exploration's, and
how much the learner's? Judgement (a) asks the learning trial itself to last {limit}
({config.steps} periods of 0.02 s). Here controllers that know the
true model take the learner's place in that trial: {_task_words(config)}, failure at
|θ| ≥ 12°. Each seed's trial starts at the initial angle and draws the exploration stream of
SVIC's first learning trial of that seed, and with probability {1 - xi:.2g} the chosen action is
replaced by a uniform one of the {config.num_actions} (which may be the one chosen), by SVIC's own
rule. Seeds {config.first_seed}–{config.first_seed + config.seeds - 1}; the settings ({settings})
{provenance}. The trials run on the MuJoCo
simulator; the controllers search the published equations (one RK4 step per period, which
predicts the simulator to within its dry friction's effect, ~1e-5).

**The ceiling.** On an unbounded track (θ, θ̇) evolve by themselves, so the least chance of
failing over every controller is a dynamic programme on that plane
(`rl.true_model.survival.SurvivalTable`, {config.table_angle_points}×{config.table_rate_points} nodes, {bound_words}).
Its best chance of lasting {limit} from upright rest is **{ceiling:.1%}**: past its first
{config.table_steps} periods {table['hazard'] * 1e5:.3g} of every 10⁵ surviving trials fail each
period ({table['cpu_s']:.0f} s of CPU). The best controller here, {best['controller']}, lasted
{limit} in {stats['share']:.0%} of its trials ({stats['low']:.0%}–{stats['high']:.0%}); the ceiling
lies {place(stats, ceiling)} that interval.

![survival](survival.png)

| controller | exploration | trials lasting {limit} | share | Wilson 95% | failures per 10⁵ periods (95%) | shortest [s] | Q1 [s] | median [s] | Q3 [s] | CPU per trial [s] |
|---|---|---|---|---|---|---|---|---|---|---|
{rows}

Times are seconds lasted, a trial that lasted {limit} counting as {limit}; failures per period
use every period lasted, so they compare controllers more finely than the share does.

**What it means for a learner.** With per-trial success p, failures before the first success
are geometric: expected (1 − p)/p, and a success within N trials has chance 1 − (1 − p)^N
(N = {CHAPTER_TRIAL}: the chapter's learner lasted 600 s on its {CHAPTER_TRIAL}th trial, after
38 failures; N = {LAB_BUDGET}: the trial budget of this lab's Figure 1-4).

{meaning}

{verdict}

The run took {cpu:.0f} s of CPU, {table['cpu_s']:.0f} s of it the dynamic programme's.
"""


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): the dynamic programme's
    ceiling set against the chapter's run (600 s on its 39th trial, exploring), and each
    explored controller's share of trials lasting the time limit against the ceiling."""
    config, table = results["config"], results["table"]
    xi, limit, seeds = config.greedy_probability, f"{config.time_limit:g} s", config.seeds
    ceiling = table["ceiling"]
    chance = within(ceiling, CHAPTER_TRIAL)
    rows = [summary.row(
        f"Ceiling: the best chance of a trial lasting {limit} with {1 - xi:.0%} of actions "
        "random (dynamic programme)",
        f"the chapter's run lasted {limit} on trial {CHAPTER_TRIAL}, exploring",
        f"{ceiling:.1%} per trial",
        f"exact up to its grid; a success within {CHAPTER_TRIAL} trials {chance:.0%}",
        0, None, "allows it" if chance >= 0.5 else "makes it unlikely")]
    for entry in results["runs"]:
        if entry["greedy_probability"] != xi:
            continue
        s = entry["stats"]
        rows.append(summary.row(
            f"Ceiling: {entry['controller']} (true model) lasts {limit} under exploration",
            f"the ceiling, {ceiling:.1%}", f"{s['share']:.0%} of trials",
            f"Wilson 95% {s['low']:.0%}–{s['high']:.0%}; {s['survived']}/{s['trials']} lasted",
            seeds, 1, f"ceiling {place(s, ceiling)} the interval"))
    return rows


def ceiling_curve(results, every=round(1 / logic.CONTROL_TIMESTEP)):
    """(seconds, best chance of lasting them) every `every` periods up to the time
    limit: the survival table's own values, then its hazard's extrapolation."""
    table = results["table"]
    solved = table["survivals"]
    steps = np.arange(0, results["config"].steps + 1, every)
    extra = np.maximum(steps - (solved.size - 1), 0)
    curve = np.where(steps < solved.size, solved[np.minimum(steps, solved.size - 1)],
                     solved[-1] * np.exp(-table["hazard"] * extra))
    return steps * logic.CONTROL_TIMESTEP, curve


def plot_survival(results, path):
    """Share of trials still up against time, each controller under exploration, and the
    dynamic programme's best chance."""
    plt = common.pyplot()
    config = results["config"]
    figure, ax = plt.subplots(figsize=(6.5, 4.2))
    times, ceiling = ceiling_curve(results, every=1)
    steps = np.arange(config.steps + 1)
    ax.plot(times, ceiling, "k--", lw=1.5, label="dynamic programme: best possible")
    explored = [r for r in results["runs"] if r["greedy_probability"] == config.greedy_probability]
    for i, entry in enumerate(explored):
        lasted = np.sort(entry["outcome"]["steps"])
        share = 1 - np.searchsorted(lasted, steps, side="right") / lasted.size
        share[-1] = entry["stats"]["share"]
        ax.step(times, share, where="post", color=f"C{i}",
                label=f"{entry['controller']} ({entry['stats']['share']:.0%})")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("share of trials still up")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"ξ = {config.greedy_probability:g}: {_task_words(config)}", fontsize=9)
    ax.legend(fontsize=7)
    common.save_figure(figure, path)
