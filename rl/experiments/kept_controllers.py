"""Kept controllers: does a seed's greedy policy still balance as learning goes on after
its first balanced greedy trial?

With the chapter's constant ξ = 0.85 no learning trial lasts 600 s (judgement a), so
a run that stops at balance by every judgement learns on to its trial budget, and
what it ends with is not the policy that balanced. Here every seed of one batch
learns for max_trials trials (`stop_when_balanced=False`); its greedy policy η(x) =
argmax_i CMAC_i(x) is snapshot at its first balanced greedy trial (b), the weights
that trial ran with (`rl.experiments.training.seed_weights`), then after every
`every` trials after it and after its last. Each snapshot runs from `starts` unseen
starts of its seed for `eval_time_limit` s (`rl.evaluation`: every snapshot of a
seed from the same starts), and the report gives how the share of starts it lasts
moves with the trials after balance: median and quartiles over the seeds that
balanced, against the target that a kept controller lasts from at least 95%.

    results = run(KeptControllersConfig(seeds=4, max_trials=20, starts=8))
    write(results, "out/kept_controllers")   # snapshots.csv, seeds.csv, kept.png, report.md
"""

import dataclasses
import pathlib
import time

import numpy as np

from rl import evaluation, io
from rl.evaluation import TARGET_SHARE
from rl.experiments import common, markdown
from rl.experiments.training import seed_weights
from rl.svic import SVIC, SVICConfig
from tasks.cartpole_logic import CONTROL_TIMESTEP
from tasks.checks import check_count, positive_number

FIXED = ("max_trials", "stop_when_balanced", "greedy_trials")   # the experiment sets these


@dataclasses.dataclass(frozen=True)
class KeptControllersConfig:
    """The experiment; the learner's settings are `SVICConfig`'s (the chapter's).

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1, one batch.
      max_trials: learning trials of every seed (it learns on after balance).
      every: k, the trials between snapshots after the first balanced greedy trial.
      starts: N, unseen starts per snapshot.
      eval_time_limit: s a snapshot must last from a start.
      learner: a JSON object of SVICConfig fields to change ("" for none); max_trials,
        stop_when_balanced and greedy_trials are the experiment's.
    """

    seeds: int = 64
    first_seed: int = 0
    max_trials: int = 60
    every: int = 5
    starts: int = 32
    eval_time_limit: float = 120.0
    learner: str = ""

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("every", self.every)
        check_count("starts", self.starts)
        positive_number("eval_time_limit", self.eval_time_limit)
        self.svic_config()              # validates learner

    @property
    def seed_list(self):
        return list(range(self.first_seed, self.first_seed + self.seeds))

    def svic_config(self) -> SVICConfig:
        """The learner's config: the overrides, learning on to max_trials with greedy trials."""
        overrides = common.svic_overrides(self.learner)
        fixed = sorted(set(overrides) & set(FIXED))
        if fixed:
            raise ValueError(f"learner: {fixed} are set by the experiment (max_trials is its "
                             "own field; it learns on after balance and judges by greedy trials)")
        return SVICConfig(**{**overrides, "max_trials": self.max_trials,
                             "stop_when_balanced": False, "greedy_trials": True})

    def total_steps(self):
        """What `run` reports progress in: the trials, then the evaluation's 0.02 s steps."""
        return self.seeds * self.max_trials + round(self.eval_time_limit / CONTROL_TIMESTEP)


def run(config, progress=None):
    """Trains, snapshots and evaluates; returns a dict of results.

    Args:
      config: a `KeptControllersConfig`.
      progress: None, or called once per trial record, then once per evaluation step.
    """
    svic, seeds = config.svic_config(), config.seed_list
    tick = (lambda _: None) if progress is None else progress
    start_wall, start_cpu = time.perf_counter(), time.process_time()
    learner = SVIC(svic, seeds)
    first, snapshots, weights = {}, [], []
    for record in learner.train():
        seed = record.seed
        if seed not in first and record.greedy_balanced:
            first[seed] = record.trial
        offset = record.trial - first[seed] if seed in first else -1
        final = record.trial == svic.max_trials
        if offset >= 0 and (offset % config.every == 0 or final):
            snapshots.append({"seed": seed, "first_balanced_trial": first[seed],
                              "trial": record.trial, "trials_after_balance": offset,
                              "final": final})
            weights.append(seed_weights(learner, seed))
        tick(record)
    training_cpu = time.process_time() - start_cpu
    results = {"config": config, "svic": svic, "seeds": seeds, "records": list(learner.records),
               "first_balanced": {s: first.get(s) for s in seeds}, "snapshots": snapshots}
    if snapshots:
        result = evaluation.evaluate(svic, [s["seed"] for s in snapshots],
                                     np.stack(weights, axis=-3), starts=config.starts,
                                     time_limit=config.eval_time_limit, progress=tick)
        for snapshot, share, seconds in zip(snapshots, result.share, result.seconds):
            snapshot.update(share=float(share), mean_s=round(float(seconds.mean()), 3))
    results["cpu_s"] = {"training": training_cpu,
                        "evaluation": time.process_time() - start_cpu - training_cpu}
    results["wall_s"] = time.perf_counter() - start_wall
    results["curve"] = curve(snapshots, config.every)
    return results


def curve(snapshots, every):
    """Per offset 0, k, 2k, ... trials after first balance: the seeds evaluated there and
    the quartiles of their shares, and how many reached `TARGET_SHARE`."""
    rows = []
    offsets = sorted({s["trials_after_balance"] for s in snapshots
                      if s["trials_after_balance"] % every == 0})
    for offset in offsets:
        shares = np.array([s["share"] for s in snapshots if s["trials_after_balance"] == offset])
        q1, median, q3 = np.percentile(shares, [25, 50, 75])
        rows.append({"trials_after_balance": offset, "seeds": int(shares.size), "q1": float(q1),
                     "median": float(median), "q3": float(q3),
                     "at_target": int((shares >= TARGET_SHARE).sum())})
    return rows


def pooled(snapshots, which):
    """(share of all starts lasted, seeds) of the snapshots `which` picks."""
    picked = [s for s in snapshots if which(s)]
    return (float(np.mean([s["share"] for s in picked])) if picked else float("nan"),
            len(picked))


# -- the report -------------------------------------------------------------------------


def report(results):
    """The markdown: the settings, the curve as a table, kept against final, the target."""
    config, svic = results["config"], results["svic"]
    snapshots, seeds = results["snapshots"], results["seeds"]
    balanced = sum(t is not None for t in results["first_balanced"].values())
    kept_share, kept_n = pooled(snapshots, lambda s: s["trials_after_balance"] == 0)
    final_share, final_n = pooled(snapshots, lambda s: s["final"])
    kept_good = sum(s["share"] >= TARGET_SHARE for s in snapshots
                    if s["trials_after_balance"] == 0)
    final_good = sum(s["share"] >= TARGET_SHARE for s in snapshots if s["final"])
    table = markdown.table(
        ["trials after first balance", "seeds", "Q1", "median share", "Q3",
         f"seeds ≥ {TARGET_SHARE:.0%}"],
        [[r["trials_after_balance"], r["seeds"], f"{r['q1']:.0%}", f"{r['median']:.0%}",
          f"{r['q3']:.0%}", r["at_target"]] for r in results["curve"]], align="rrrrrr")
    verdict = ("met" if kept_n and kept_share >= TARGET_SHARE else "not met")
    cpu = results["cpu_s"]
    learner = config.learner or "none (the chapter's SVICConfig)"
    return f"""## Kept controllers: does a balanced greedy policy survive further learning?

`scripts/kept_controllers.py`: SVIC with `SVICConfig()`'s settings (learner overrides:
{learner}), ξ = {svic.greedy_probability}, seeds {seeds[0]}–{seeds[-1]} in one batch, every
seed learning for {svic.max_trials} trials of up to {svic.time_limit:g} s with a greedy
trial after each until one lasts {svic.time_limit:g} s (judgement b). {balanced} of
{len(seeds)} seeds balanced by a greedy trial within the budget. Each of those seeds'
greedy policy was snapshot at that trial (the kept controller), after every
{config.every} trials after it and after trial {svic.max_trials} (the final one), and
run from {config.starts}
unseen starts of its seed (`rl.evaluation`; the same starts for every snapshot of a
seed) for {config.eval_time_limit:g} s. Shares are of those starts that lasted
{config.eval_time_limit:g} s; quartiles are over the seeds evaluated at that point
(a seed drops out when its budget ends). CPU time: training {cpu['training']:.0f} s,
evaluation {cpu['evaluation']:.0f} s (wall {results['wall_s']:.0f} s).

![share against trials after balance](kept.png)

{table}

| policy | seeds | share of all starts | seeds ≥ {TARGET_SHARE:.0%} |
|---|---:|---:|---:|
| kept (first balanced greedy trial) | {kept_n} | {_percent(kept_share)} | {kept_good} |
| final (after trial {svic.max_trials}) | {final_n} | {_percent(final_share)} | {final_good} |

Target: a kept controller lasts {config.eval_time_limit:g} s from at least
{TARGET_SHARE:.0%} of unseen starts. Pooled over the kept controllers:
{_percent(kept_share)} of starts — **{verdict}**; {kept_good} of {kept_n} kept
controllers reach {TARGET_SHARE:.0%} on their own, against {final_good} of {final_n}
final ones.
"""


def _percent(share):
    return "—" if np.isnan(share) else f"{share:.0%}"


def plot(results, path):
    """Share of unseen starts lasted against trials after first balance: each seed thin,
    the median and interquartile band over seeds."""
    plt = common.pyplot()

    figure, ax = plt.subplots(figsize=(8, 4))
    by_seed = {}
    for s in results["snapshots"]:
        if s["trials_after_balance"] % results["config"].every == 0:
            by_seed.setdefault(s["seed"], []).append((s["trials_after_balance"], s["share"]))
    for points in by_seed.values():
        ax.plot(*np.array(points).T, lw=0.5, alpha=0.35, color="grey")
    curve_rows = results["curve"]
    if curve_rows:
        offsets = [r["trials_after_balance"] for r in curve_rows]
        ax.fill_between(offsets, [r["q1"] for r in curve_rows], [r["q3"] for r in curve_rows],
                        alpha=0.3, color="C0", label="interquartile band")
        ax.plot(offsets, [r["median"] for r in curve_rows], color="C0", lw=2, marker="o",
                label=f"median over seeds ({curve_rows[0]['seeds']} at 0)")
    ax.axhline(TARGET_SHARE, color="C3", ls=":", lw=1, label=f"target {TARGET_SHARE:.0%}")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("learning trials after the first balanced greedy trial")
    ax.set_ylabel(f"share of starts lasting {results['config'].eval_time_limit:g} s")
    ax.set_title("greedy policy from unseen starts as learning goes on")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    common.save_figure(figure, path)


def write(results, out):
    """Writes trials.csv, snapshots.csv, seeds.csv, learner.json, kept.png and report.md
    into `out`; returns it."""
    out = pathlib.Path(out)
    header, rows = common.record_rows(results["records"])
    io.write_csv_atomic(out / "trials.csv", header, rows)
    columns = ["seed", "first_balanced_trial", "trial", "trials_after_balance", "final",
               "share", "mean_s"]
    io.write_csv_atomic(out / "snapshots.csv", columns,
                        [[int(s[c]) if c == "final" else s[c] for c in columns]
                         for s in results["snapshots"]])
    seed_rows = []
    for seed in results["seeds"]:
        own = [s for s in results["snapshots"] if s["seed"] == seed]
        kept = next((s["share"] for s in own if s["trials_after_balance"] == 0), "")
        final = next((s["share"] for s in own if s["final"]), "")
        first = results["first_balanced"][seed]
        seed_rows.append([seed, "" if first is None else first, kept, final])
    io.write_csv_atomic(out / "seeds.csv",
                        ["seed", "first_balanced_trial", "kept_share", "final_share"], seed_rows)
    io.write_json_atomic(out / "learner.json", results["svic"].to_dict())
    plot(results, out / "kept.png")
    io.write_text_atomic(out / "report.md", report(results))
    return out
