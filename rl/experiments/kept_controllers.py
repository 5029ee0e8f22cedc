"""Kept controllers: does a seed's greedy policy still balance as learning goes on after
its first balanced judgement?

A run that stops only when every judgement has passed may learn on long after its first
balanced judgement (under a constant ξ, judgement (a) may never pass), so what it ends
with need not be the policy that balanced. Here every seed of one batch
learns for max_trials trials (`stop_when_balanced=False`), under the chapter's
settings and under each tuned preset of the chapter's task (`tuned`) on the same
seeds. A run's greedy policy η(x) = argmax_i CMAC_i(x) is snapshot at its first
balanced judgement, the one its settings are judged by: (b) for the chapter's
settings (the weights its greedy trial ran with), (a) or (b) for a preset as its
study chose (under (a), the weights after the learning trial that lasted;
`rl.experiments.training.seed_weights`, as `rl.svic.policy_files.KeptPolicies` keeps them),
then after every `every` trials after it and after its last. Each snapshot runs
from `starts` unseen starts of its seed for `eval_time_limit` s (`rl.svic.evaluation`:
every snapshot of a seed from the same starts, whichever settings), and the report
gives how the share of starts it lasts moves with the trials after balance: median
and quartiles over the seeds that balanced, against the target that a kept
controller lasts from at least 95%.

    results = run(KeptControllersConfig(seeds=4, max_trials=20, starts=8, tuned="track"))
    write(results, "out/kept_controllers")   # snapshots.csv, seeds.csv, kept.png, report.md
"""

import dataclasses
import pathlib
import time

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.svic import evaluation
from rl.svic.evaluation import TARGET_SHARE
from rl.experiments import common, markdown, summary
from rl.experiments.training import seed_weights
from rl.svic.policy_files import JUDGEMENT_FIELDS, JUDGEMENT_LETTERS
from rl.svic import SVIC, SVICConfig, presets
from tasks.cartpole_logic import CONTROL_TIMESTEP
from tasks.checks import check_count, positive_number

FIXED = ("max_trials", "stop_when_balanced", "greedy_trials")   # the experiment sets these
CHAPTER = "chapter's settings"      # the name of the run on SVICConfig()'s settings


@dataclasses.dataclass(frozen=True)
class KeptControllersConfig(SeedRange):
    """The experiment; the learner's settings are `SVICConfig`'s (the chapter's), and
    those of the tuned presets beside them.

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1, one batch
        per settings.
      max_trials: learning trials of every seed (it learns on after balance).
      time_limit: s a trial must last to balance, every run's (the chapter's 600).
      every: k, the trials between snapshots after the first balanced judgement.
      starts: N, unseen starts per snapshot.
      eval_time_limit: s a snapshot must last from a start.
      learner: a JSON object of SVICConfig fields to change in the chapter's settings ("" for
        none); max_trials, stop_when_balanced and greedy_trials are the experiment's.
      tuned: comma-separated names of `SVICConfig.preset`s of the chapter's task judged by
        (a) or (b) ("" for none), each run on the same seeds and budget, its snapshots
        from its study's judgement.
    """

    seeds: int = 64
    first_seed: int = 0
    max_trials: int = 60
    time_limit: float = 600.0
    every: int = 5
    starts: int = 32
    eval_time_limit: float = 120.0
    learner: str = ""
    tuned: str = ""

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("every", self.every)
        check_count("starts", self.starts)
        positive_number("eval_time_limit", self.eval_time_limit)
        self.runs()                     # validates learner and tuned

    def svic_config(self) -> SVICConfig:
        """The chapter's settings with the overrides, learning on to max_trials with
        greedy trials."""
        overrides = common.learner_overrides(self.learner)
        fixed = sorted(set(overrides) & set(FIXED))
        if fixed:
            raise ValueError(f"learner: {fixed} are set by the experiment (max_trials is its "
                             "own field; it learns on after balance and judges by greedy trials)")
        return SVICConfig(**{"time_limit": self.time_limit, **overrides,
                             "max_trials": self.max_trials,
                             "stop_when_balanced": False, "greedy_trials": True})

    def runs(self):
        """Each run as {name, svic (its SVICConfig), judgement (its snapshots'), preset
        (None for the chapter's settings)}: the chapter's settings, then each tuned preset."""
        out = [{"name": CHAPTER, "svic": self.svic_config(), "judgement": "greedy",
                "preset": None}]
        for name in common.name_list(self.tuned, "tuned"):
            judgement = presets.preset(name).provenance["judgement"]
            if judgement not in JUDGEMENT_FIELDS:
                raise ValueError(f"tuned: preset {name!r} is judged by {judgement!r}, not by "
                                 f"a trial that lasts the time limit ({sorted(JUDGEMENT_FIELDS)})")
            svic = common.chapter_preset(name, max_trials=self.max_trials,
                                         time_limit=self.time_limit, stop_when_balanced=False,
                                         greedy_trials=judgement == "greedy")
            out.append({"name": f"tuned {name}", "svic": svic, "judgement": judgement,
                        "preset": name})
        return out

    def total_steps(self):
        """What `run` reports progress in: per run the trials, then the evaluation's 0.02 s
        steps."""
        return len(self.runs()) * (self.seeds * self.max_trials
                                   + round(self.eval_time_limit / CONTROL_TIMESTEP))


def run(config, progress=None):
    """Trains, snapshots and evaluates each run; returns a dict of results.

    Args:
      config: a `KeptControllersConfig`.
      progress: None, or called once per trial record, then once per evaluation step,
        run after run.
    """
    seeds = config.seed_list
    start_wall = time.perf_counter()
    runs = [{**spec, **_run_one(config, spec, seeds, progress)} for spec in config.runs()]
    return {"config": config, "seeds": seeds, "runs": runs,
            "wall_s": time.perf_counter() - start_wall}


def _run_one(config, spec, seeds, progress):
    """One run's records, first balanced trials, evaluated snapshots, curve and CPU time."""
    svic, field = spec["svic"], JUDGEMENT_FIELDS[spec["judgement"]]
    tick = (lambda _: None) if progress is None else progress
    start_cpu = time.process_time()
    learner = SVIC(svic, seeds)
    first, snapshots, weights = {}, [], []
    for record in learner.train():
        seed = record.seed
        if seed not in first and getattr(record, field):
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
    if snapshots:
        result = evaluation.evaluate(svic, [s["seed"] for s in snapshots],
                                     np.stack(weights, axis=-3), starts=config.starts,
                                     time_limit=config.eval_time_limit, progress=tick)
        for snapshot, share, seconds in zip(snapshots, result.share, result.seconds):
            snapshot.update(share=float(share), mean_s=round(float(seconds.mean()), 3))
    return {"records": list(learner.records), "first_balanced": {s: first.get(s) for s in seeds},
            "snapshots": snapshots, "curve": curve(snapshots, config.every),
            "cpu_s": {"training": training_cpu,
                      "evaluation": time.process_time() - start_cpu - training_cpu}}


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
    """(share of all starts lasted, seeds, seeds at `TARGET_SHARE`) of the snapshots
    `which` picks."""
    shares = np.array([s["share"] for s in snapshots if which(s)])
    return (float(shares.mean()) if shares.size else float("nan"), int(shares.size),
            int((shares >= TARGET_SHARE).sum()))


# -- the report -------------------------------------------------------------------------


def report(results):
    """The markdown: the settings, each run's curve as a table, kept against final, the
    target."""
    config, seeds, runs = results["config"], results["seeds"], results["runs"]
    chapter = runs[0]["svic"]
    learner = config.learner or "none"
    settings = [f"the chapter's `SVICConfig()` (learner overrides: {learner}; ξ = "
                f"{chapter.greedy_probability})"]
    settings += [f"the tuned preset `{r['preset']}`" for r in runs[1:]]
    sections, summary, verdicts = [], [], []
    for entry in runs:
        sections.append(_run_report(entry, seeds))
        snapshots = entry["snapshots"]
        kept_share, kept_n, kept_good = pooled(snapshots, lambda s: s["trials_after_balance"] == 0)
        final_share, final_n, final_good = pooled(snapshots, lambda s: s["final"])
        letter = JUDGEMENT_LETTERS[entry["judgement"]]
        summary += [f"| {entry['name']} | kept ({letter}, first balanced) | {kept_n} | "
                    f"{_percent(kept_share)} | {kept_good} |",
                    f"| {entry['name']} | final (after trial {config.max_trials}) | {final_n} | "
                    f"{_percent(final_share)} | {final_good} |"]
        verdict = "met" if kept_n and kept_share >= TARGET_SHARE else "not met"
        verdicts.append(f"{entry['name']} {_percent(kept_share)} (**{verdict}**; {kept_good} "
                        f"of {kept_n} kept controllers at {TARGET_SHARE:.0%} on their own, "
                        f"against {final_good} of {final_n} final ones)")
    body = "\n\n".join(sections)
    rows = "\n".join(summary)
    return f"""## Kept controllers: does a balanced greedy policy survive further learning?

`scripts/kept_controllers.py`: SVIC on seeds {seeds[0]}–{seeds[-1]}, one batch per
settings, under {", ".join(settings)}. Every seed learns for {config.max_trials}
trials (it learns on after balance). Each balanced seed's greedy policy was snapshot at
its first balanced judgement (the kept controller), after every {config.every} trials
after it and after trial {config.max_trials} (the final one), and run from
{config.starts} unseen starts of its seed (`rl.svic.evaluation`; the same starts for every
snapshot of a seed, whichever settings) for {config.eval_time_limit:g} s. Shares are of
those starts that lasted {config.eval_time_limit:g} s; quartiles are over the seeds
evaluated at that point (a seed drops out when its budget ends). Wall time
{results['wall_s']:.0f} s.

![share against trials after balance](kept.png)

{body}

| settings | policy | seeds | share of all starts | seeds ≥ {TARGET_SHARE:.0%} |
|---|---|---:|---:|---:|
{rows}

Target: a kept controller lasts {config.eval_time_limit:g} s from at least
{TARGET_SHARE:.0%} of unseen starts. Pooled over the kept controllers: {"; ".join(verdicts)}.
"""


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): per run, the kept and the
    final controllers' share of unseen starts lasted, against the 95% target."""
    config, rows = results["config"], []
    for entry in results["runs"]:
        letter = JUDGEMENT_LETTERS[entry["judgement"]]
        for policy, which in ((f"kept ({letter}, first balanced)",
                               lambda s: s["trials_after_balance"] == 0),
                              (f"final (after trial {config.max_trials})", lambda s: s["final"])):
            shares = np.array([s["share"] for s in entry["snapshots"] if which(s)])
            share, count, good = pooled(entry["snapshots"], which)
            spread = ("no seed balanced" if not count else
                      "median {:.0%}, quartiles {:.0%}–{:.0%} over {} seeds; {} at ≥ {:.0%}".format(
                          *np.percentile(shares, [50, 25, 75]), count, good, TARGET_SHARE))
            rows.append(summary.row(
                f"Kept controllers: {entry['name']}, the {policy} greedy policy lasts "
                f"{config.eval_time_limit:g} s from unseen starts",
                f"the lab's target: ≥ {TARGET_SHARE:.0%} of {config.starts} starts",
                _percent(share) + " of all starts", spread, len(results["seeds"]),
                config.max_trials,
                "met" if count and share >= TARGET_SHARE else "not met"))
    return rows


def _run_report(entry, seeds):
    """One run's paragraph and curve table."""
    svic, cpu = entry["svic"], entry["cpu_s"]
    balanced = sum(t is not None for t in entry["first_balanced"].values())
    table = markdown.table(
        ["trials after first balance", "seeds", "Q1", "median share", "Q3",
         f"seeds ≥ {TARGET_SHARE:.0%}"],
        [[r["trials_after_balance"], r["seeds"], f"{r['q1']:.0%}", f"{r['median']:.0%}",
          f"{r['q3']:.0%}", r["at_target"]] for r in entry["curve"]], align="rrrrrr")
    judged = common.judgement_name(entry["judgement"], svic).replace(
        "the time limit", f"{svic.time_limit:g} s")
    return f"""### {entry['name']}

Judged by {judged}: {balanced} of {len(seeds)} seeds balanced within the budget.
CPU time: training {cpu['training']:.0f} s, evaluation {cpu['evaluation']:.0f} s.

{table}"""


def _percent(share):
    return "—" if np.isnan(share) else f"{share:.0%}"


def plot(results, path):
    """Share of unseen starts lasted against trials after first balance, a colour per
    run: each seed thin, the median and interquartile band over seeds."""
    plt = common.pyplot()

    figure, ax = plt.subplots(figsize=(8, 4))
    every = results["config"].every
    for index, entry in enumerate(results["runs"]):
        color = f"C{index}"
        by_seed = {}
        for s in entry["snapshots"]:
            if s["trials_after_balance"] % every == 0:
                by_seed.setdefault(s["seed"], []).append((s["trials_after_balance"], s["share"]))
        for points in by_seed.values():
            ax.plot(*np.array(points).T, lw=0.5, alpha=0.2, color=color)
        curve_rows = entry["curve"]
        if curve_rows:
            offsets = [r["trials_after_balance"] for r in curve_rows]
            ax.fill_between(offsets, [r["q1"] for r in curve_rows],
                            [r["q3"] for r in curve_rows], alpha=0.2, color=color)
            ax.plot(offsets, [r["median"] for r in curve_rows], color=color, lw=2, marker="o",
                    label=f"{entry['name']}: median, quartiles ({curve_rows[0]['seeds']} "
                          "seeds at 0)")
    ax.axhline(TARGET_SHARE, color="black", ls=":", lw=1, label=f"target {TARGET_SHARE:.0%}")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("learning trials after the first balanced judgement")
    ax.set_ylabel(f"share of starts lasting {results['config'].eval_time_limit:g} s")
    ax.set_title("greedy policy from unseen starts as learning goes on")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    common.save_figure(figure, path)


def write(results, out):
    """Writes trials.csv, snapshots.csv, seeds.csv (each with its run's settings in the
    first column), learner.json, kept.png, summary.json and report.md into `out`;
    returns it."""
    out = pathlib.Path(out)
    header, rows = None, []
    for entry in results["runs"]:
        header, part = common.record_rows(entry["records"], settings=entry["name"])
        rows += part
    io.write_csv_atomic(out / "trials.csv", header, rows)
    columns = ["seed", "first_balanced_trial", "trial", "trials_after_balance", "final",
               "share", "mean_s"]
    snapshot_rows, seed_rows = [], []
    for entry in results["runs"]:
        snapshot_rows += [[entry["name"], *(int(s[c]) if c == "final" else s[c]
                                            for c in columns)] for s in entry["snapshots"]]
        for seed in results["seeds"]:
            own = [s for s in entry["snapshots"] if s["seed"] == seed]
            kept = next((s["share"] for s in own if s["trials_after_balance"] == 0), "")
            final = next((s["share"] for s in own if s["final"]), "")
            first = entry["first_balanced"][seed]
            seed_rows.append([entry["name"], seed, "" if first is None else first, kept, final])
    io.write_csv_atomic(out / "snapshots.csv", ["settings", *columns], snapshot_rows)
    io.write_csv_atomic(out / "seeds.csv", ["settings", "seed", "first_balanced_trial",
                                            "kept_share", "final_share"], seed_rows)
    io.write_json_atomic(out / "learner.json",
                         {entry["name"]: entry["svic"].to_dict() for entry in results["runs"]})
    plot(results, out / "kept.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
