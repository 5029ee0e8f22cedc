"""SVIC's settings, varied one at a time against the chapter's, over failures to balance.

Every variant changes one thing of `SVICConfig()` (the chapter's settings) — the CMAC's
partitions, resolution, bounds and storage, β, γ, ξ, and each option (exploration
decay in steps or in trials, Watkins' λ, collision-free storage, the cart position
in the state, multiresolution CMACs, experience replay, Dyna, a track limit) — plus a few
combinations, and runs on seeds 1000-1031, a range apart from Figure 1-4's 0-63, so no
number is tuned on the seeds the figure reports. Each variant reports the quartiles
of failures before balance and the share balanced under both judgements, and the
median peak |ẋ| of its balanced greedy trials.

    results = run(StudyConfig(seeds=4, max_trials=10, variants="defaults,trace 0.8"))
    write(results, "out/svic_study")
"""

import dataclasses
import pathlib
import time

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.runners import sweep as rl_sweep
from rl.experiments import common, summary, sweep_summary
from rl.experiments.registry import EXPERIMENTS
from rl.svic import SVICConfig, TrialRecord
from tasks.checks import check_count

_BASE = SVICConfig()
_THETA = _BASE.upper[0]

# (name, what it varies, overrides of SVICConfig()); "defaults" first.
VARIANTS = (
    ("defaults", "SVICConfig()", {}),
    ("partitions 2", "partitions", {"num_partitions": 2}),
    ("partitions 8", "partitions", {"num_partitions": 8}),
    ("resolution 4", "resolution", {"resolution": (4, 4, 4)}),
    ("resolution 6", "resolution", {"resolution": (6, 6, 6)}),
    ("ẋ bound ±1.5", "bounds", {"lower": (-_THETA, -2.0, -1.5), "upper": (_THETA, 2.0, 1.5)}),
    ("θ̇ and ẋ bounds ×2", "bounds", {"lower": (-_THETA, -4.0, -6.0), "upper": (_THETA, 4.0, 6.0)}),
    ("β 0.2", "β", {"learning_rate": 0.2}),
    ("β 0.9", "β", {"learning_rate": 0.9}),
    ("γ 0.9", "γ", {"discount": 0.9}),
    ("γ 0.999", "γ", {"discount": 0.999}),
    ("ξ 0.95", "ξ", {"greedy_probability": 0.95}),
    ("ξ 1 (no exploration)", "ξ", {"greedy_probability": 1.0}),
    ("initial weights −1", "initial weights", {"initial_value": -1.0}),
    ("initial weights +1", "initial weights", {"initial_value": 1.0}),
    ("offsets asymmetric", "offsets", {"offsets": "asymmetric"}),
    ("storage 32", "storage", {"num_storage": 32}),
    ("storage 256", "storage", {"num_storage": 256}),
    ("collision-free", "storage", {"collision_free": True}),
    ("decay steps τ 100", "exploration decay", {"exploration_decay": 100.0}),
    ("decay steps τ 1000", "exploration decay", {"exploration_decay": 1000.0}),
    ("decay trials τ 10", "exploration decay",
     {"exploration_decay": 10.0, "decay_unit": "trials"}),
    ("trace 0.8", "trace λ", {"trace": 0.8}),
    ("n-step 4", "n-step returns", {"return_steps": 4}),
    ("cart position in state", "state", {"include_cart_position": True,
                                         "resolution": (4, 4, 4, 4)}),
    ("multiresolution staged", "multiresolution", {"multiresolution": "staged"}),
    ("multiresolution parallel", "multiresolution", {"multiresolution": "parallel"}),
    ("replay 1000", "replay", {"replay_size": 1000}),
    ("Dyna 5", "Dyna", {"replay_size": 1000, "replay_updates": 0, "planning_updates": 5}),
    ("track ±2.4 m", "track limit", {"track_limit": 2.4}),
    ("decay trials τ 10 + trace 0.8", "combination",
     {"exploration_decay": 10.0, "decay_unit": "trials", "trace": 0.8}),
    ("decay trials τ 10 + trace 0.8 + ẋ ±1.5", "combination",
     {"exploration_decay": 10.0, "decay_unit": "trials", "trace": 0.8,
      "lower": (-_THETA, -2.0, -1.5), "upper": (_THETA, 2.0, 1.5)}),
)

def available_variants():
    """The variants whose fields this SVICConfig has (options not yet in it are left out)."""
    names = {field.name for field in dataclasses.fields(SVICConfig)}
    return tuple(v for v in VARIANTS if set(v[2]) <= names)


@dataclasses.dataclass(frozen=True)
class StudyConfig(SeedRange):
    """The study.

    Attributes:
      seeds, first_seed: seeds first_seed, ..., first_seed + seeds - 1 (1000-1031,
        apart from Figure 1-4's).
      max_trials: the trial budget per seed and variant.
      time_limit: s a trial must last to balance (the chapter's 600).
      workers: processes running variants side by side (results do not depend on it).
      variants: comma-separated names of the variants to run ("" for all).
    """

    seeds: int = 32
    first_seed: int = 1000
    max_trials: int = 40
    time_limit: float = 600.0
    workers: int = 2
    variants: str = ""

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("workers", self.workers)
        known = [v[0] for v in available_variants()]
        unknown = [n for n in self.names if n not in known]
        if unknown:
            raise ValueError(f"variants {unknown} are not among {known}")
        for name, _, _ in self.selected():
            self.svic_config(name)

    @property
    def names(self):
        return common.name_list(self.variants, "variants")

    def selected(self):
        chosen = self.names
        return [v for v in available_variants() if not chosen or v[0] in chosen]

    def svic_config(self, name):
        overrides = next(v[2] for v in VARIANTS if v[0] == name)
        return SVICConfig(**{"max_trials": self.max_trials, "time_limit": self.time_limit,
                             **overrides})


def sweep(config):
    """The study as a sweep (`rl.runners.sweep`): one SVIC job per selected variant."""
    return rl_sweep.Sweep(EXPERIMENTS["svic"], config.seed_list,
                          {"max_trials": config.max_trials, "time_limit": config.time_limit},
                          variants=tuple((name, overrides)
                                         for name, _, overrides in config.selected()))


def run(config, progress=None):
    """Runs every selected variant on the study's seeds, `config.workers` at a time
    (`rl.runners.sweep.execute` on local processes); returns a dict of results.

    Args:
      progress: None, or a callable on each finished variant's name.
    """
    seeds = config.seed_list
    study = sweep(config)
    start = time.perf_counter()
    done = {}
    engine = rl_sweep.Engine(workers=config.workers)
    for record in rl_sweep.execute(study.experiment, study.jobs(), engine):
        if record["status"] != "ok":
            raise RuntimeError(f"variant {record['name']!r} failed: {record['error']}\n"
                               f"{record['traceback']}")
        records = sorted((r for seed in record["results"] for r in seed["records"]),
                         key=lambda r: r["index"])
        done[record["params"]["variant"]] = (record, [TrialRecord.from_dict(r) for r in records],
                                             record["wall_s"])
        if progress is not None:
            progress(record["name"])
    rows = []
    for name, varies, _ in config.selected():
        svic = config.svic_config(name)
        _, records, seconds = done[name]
        stats = {j: common.judgement_stats(records, seeds, j, common.speed_bound(svic))
                 for j in common.JUDGEMENTS}
        rows.append({"name": name, "varies": varies, "svic": svic, "records": records,
                     "stats": stats, "wall_s": seconds})
    return {"config": config, "seeds": seeds, "rows": rows, "sweep": study,
            "jobs": [done[name][0] for name, _, _ in config.selected()],
            "wall_s": time.perf_counter() - start}


def _key(row, judgement):
    """Rank: median failures (inf last), then share balanced (more first), then Q3."""
    stats = row["stats"][judgement]
    return (stats["median"], -stats["balanced"], stats["q3"])


def best(results, judgement):
    """The variants ranked by `judgement`'s median failures before balance."""
    return sorted(results["rows"], key=lambda row: _key(row, judgement))


def recommendation(results):
    """Plain sentences: which variants beat the defaults, which reach 38."""
    rows = results["rows"]
    base = next((r for r in rows if r["name"] == "defaults"), None)
    out = []
    for judgement in common.JUDGEMENTS:
        top = best(results, judgement)[0]
        text = (f"- Judgement {common.JUDGEMENT_NAMES[judgement]}: best is **{top['name']}** "
                f"(median {common.fmt(top['stats'][judgement]['median'])}, "
                f"{top['stats'][judgement]['balanced']:.0%} balanced)")
        if base is not None:
            text += (f"; the defaults: median {common.fmt(base['stats'][judgement]['median'])}, "
                     f"{base['stats'][judgement]['balanced']:.0%} balanced")
        out.append(text + ".")
    top_a, top_b = best(results, "learning")[0], best(results, "greedy")[0]
    out.append(
        f"- Recommended for the learner's defaults, by this study: **{top_b['name']}** for "
        f"failures before a greedy trial balances (b); for the learning trial itself (a) to "
        f"last, **{top_a['name']}** ({top_a['stats']['learning']['balanced']:.0%} of seeds "
        f"within the budget).")
    for judgement in common.JUDGEMENTS:
        reach = [r["name"] for r in rows if r["stats"][judgement]["median"] <= 38]
        out.append(f"- A median of at most 38 failures under {common.JUDGEMENT_NAMES[judgement]}: "
                   + (", ".join(reach) if reach else "no variant, within the budget") + ".")
    sane = [r for r in rows if r["stats"]["greedy"]["balanced"] >= 0.5]
    if sane:
        tame = min(sane, key=lambda r: r["stats"]["greedy"]["median_final_position"])
        slow = min(sane, key=lambda r: r["stats"]["greedy"]["median_peak_speed"])
        g = tame["stats"]["greedy"]
        out.append(
            f"- The cart: of the variants that balance at least half their seeds (b), "
            f"**{tame['name']}** keeps it nearest (median final |x| "
            f"{common.fmt(g['median_final_position'])} m, median {common.fmt(g['median'])} "
            f"failures, {g['balanced']:.0%} balanced) and **{slow['name']}** slowest (median "
            f"peak |ẋ| {common.fmt(slow['stats']['greedy']['median_peak_speed'])} m/s).")
    for name in ("track ±2.4 m", "cart position in state"):
        row = next((r for r in rows if r["name"] == name), None)
        if row is not None:
            g = row["stats"]["greedy"]
            out.append(f"- {name}: median final |x| {common.fmt(g['median_final_position'])} m "
                       f"but {g['balanced']:.0%} of seeds balanced (b) within the budget.")
    return "\n".join(out)


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): under each judgement, the
    defaults' and the best variant's failures before balance against the chapter's 38."""
    config, rows = results["config"], []
    count = len(results["rows"])
    for judgement in common.JUDGEMENTS:
        top = best(results, judgement)[0]
        base = next((r for r in results["rows"] if r["name"] == "defaults"), None)
        for label, entry in (("the defaults", base), (f"the best of {count} variants", top)):
            if entry is None:
                continue
            stats = entry["stats"][judgement]
            name = "" if label == "the defaults" else f" ({entry['name']})"
            rows.append(summary.row(
                f"SVIC study: {label}{name} balance after 38 failures — "
                f"{common.JUDGEMENT_NAMES[judgement][:3]} judgement",
                "38 failures (the chapter's one run)", common.fmt(stats["median"]),
                summary.quartiles(stats["q1"], stats["q3"], stats["balanced"]),
                len(results["seeds"]), config.max_trials, stats["verdict"]))
    return rows


def report(results):
    """The markdown section: one table, the plot, the recommendation."""
    config = results["config"]
    lines = []
    for row in results["rows"]:
        a, b = row["stats"]["learning"], row["stats"]["greedy"]
        lines.append(
            f"| {row['name']} | {row['varies']} | {common.fmt(a['median'])} "
            f"({common.fmt(a['q1'])}–{common.fmt(a['q3'])}) | {a['balanced']:.0%} "
            f"| {common.fmt(b['median'])} ({common.fmt(b['q1'])}–{common.fmt(b['q3'])}) "
            f"| {b['balanced']:.0%} | {common.fmt(b['median_peak_speed'])} "
            f"| {common.fmt(b['median_final_position'])} "
            f"| {common.fmt(a['median_peak_speed'])} | {row['wall_s']:.0f} |")
    budget_note = ("" if config.max_trials >= StudyConfig().max_trials else
                   f" (below the default {StudyConfig().max_trials}, to keep the "
                   "reproduction within its time)")
    skipped = [v[0] for v in VARIANTS if v not in available_variants()]
    missing = ("- not in this SVICConfig, skipped: " + ", ".join(skipped) + "."
               if skipped else "- nothing: every variant ran.")
    return f"""## SVIC parameter study: what does it take to balance after 38 failures?

`scripts/svic_study.py`: each variant changes one setting of the defaults (`SVICConfig()`;
the last rows combine the best), on seeds {config.first_seed}–{config.first_seed + config.seeds - 1}
(apart from Figure 1-4's), at most {config.max_trials} trials per seed{budget_note}, balance = a trial of
{config.time_limit:g} s. Cells: median failures before balance (quartiles; — is beyond the
budget), share of seeds balanced, for (a) the learning trial and (b) a greedy trial after it;
peak |ẋ| and final |x| are medians over balanced seeds' first balanced trial. Total {results['wall_s']:.0f} s
on {config.workers} worker(s), each variant one job of a sweep (`rl.runners.sweep`; its summary, per variant
and judgement, is summary.md beside this report).

| variant | varies | (a) failures | (a) balanced | (b) failures | (b) balanced | (b) peak \\|ẋ\\| [m/s] | (b) final \\|x\\| [m] | (a) peak \\|ẋ\\| [m/s] | s |
|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(lines)}

![study](svic_study.png)

{recommendation(results)}

Not varied:
{missing}
"""


def plot(results, path):
    """Median and quartiles of failures before balance per variant, both judgements."""
    plt = common.pyplot()

    rows = results["rows"]
    budget = results["config"].max_trials
    figure, ax = plt.subplots(figsize=(8, 0.32 * len(rows) + 1.5))
    y = np.arange(len(rows))
    for offset, (judgement, color) in zip((-0.18, 0.18), (("learning", "C0"), ("greedy", "C1"))):
        stats = [row["stats"][judgement] for row in rows]
        clip = lambda v: min(v, budget * 1.05)  # noqa: E731
        median = np.array([clip(s["median"]) for s in stats])
        low = median - np.array([clip(s["q1"]) for s in stats])
        high = np.array([clip(s["q3"]) for s in stats]) - median
        ax.errorbar(median, y + offset, xerr=[low, high], fmt="o", color=color, ms=4,
                    capsize=2, label=f"{common.JUDGEMENT_NAMES[judgement]}")
    ax.axvline(common.CLAIM_FAILURES, color="C3", ls=":", label="chapter: 38")
    ax.axvline(budget, color="grey", lw=0.8, label=f"budget {budget} (beyond: not balanced)")
    ax.set_yticks(y, [row["name"] for row in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("failures before balance (median and quartiles)")
    ax.legend(fontsize=7, loc="lower right")
    common.save_figure(figure, path)


def write(results, out):
    """Writes study.csv (one row per variant), trials.csv, the plot, summary.json and
    report.md."""
    out = pathlib.Path(out)
    header = ["variant", "varies"] + [f"{j}_{k}" for j in common.JUDGEMENTS
                                      for k in ("q1", "median", "q3", "balanced",
                                                "median_peak_speed", "median_final_position")] + ["wall_s"]
    rows = [[row["name"], row["varies"]]
            + [row["stats"][j][k] for j in common.JUDGEMENTS
               for k in ("q1", "median", "q3", "balanced", "median_peak_speed",
                         "median_final_position")]
            + [round(row["wall_s"], 2)] for row in results["rows"]]
    io.write_csv_atomic(out / "study.csv", header, rows)
    trial_rows = []
    for row in results["rows"]:
        header_t, part = common.record_rows(row["records"], variant=row["name"])
        trial_rows += part
    io.write_csv_atomic(out / "trials.csv", header_t, trial_rows)
    io.write_json_atomic(out / "variants.json",
                         {row["name"]: row["svic"].to_dict() for row in results["rows"]})
    plot(results, out / "svic_study.png")
    sweep_summary.write(sweep_summary.summarize(results["sweep"], results["jobs"]), out)
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
