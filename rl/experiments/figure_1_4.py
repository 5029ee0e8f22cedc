"""Figure 1-4 over many seeds: SVIC's time-til-failure against trial, failures before balance.

The chapter ran SVIC (Figure 1-3) once: trials 1-38 lasted under 10 s (trial 29 about
16 s) and trial 39 over ten minutes, "with only 38 failures". Here every seed of one
batch learns with `SVICConfig()`'s settings (the chapter's where it gives them, failure-only reinforcement,
an unbounded track) until it balances or the trial budget runs out, and balance is
judged two ways: (a) the learning trial itself lasts the time limit (600 s), (b) a
greedy trial (no exploration, no learning) after it does. The same seeds rerun on a
±2.4 m track. Tuned settings (`SVICConfig.preset`, the option `tuned`) may run on the
same seeds beside them, each reported under the track and judgement it was tuned for.
Every balanced trial reports how fast (peak |ẋ|) and how far (final |x|) the cart went. A value picture shows one trained seed's greedy action and
max_i CMAC_i over a (θ, θ̇) slice at ẋ = 0 beside the failure boundary.

    results = run(Figure14Config(seeds=8, max_trials=20))
    results = run(Figure14Config(tuned="chapter-a,track"))     # with the tuned rows
    write(results, "out/figure_1_4")     # trials.csv, seeds.csv, figures, report.md
"""

import contextlib
import dataclasses
import math
import pathlib
import time
import warnings

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.experiments import common, summary
from rl.runners.pool import spawn_pool
from rl.svic import SVICConfig, presets, summarize
from tasks.cartpole_logic import FAILURE_ANGLE_DEGREES
from tasks.checks import check_count, is_real

CHAPTER_BALANCED_TRIAL = 39         # trial 39 lasted over ten minutes
CHAPTER_LONG_TRIAL = (29, 16.0)     # trial 29 lasted about 16 s
CHAPTER_SHORT_SECONDS = 10.0        # trials 1-38 (but 29) lasted under 10 s


@dataclasses.dataclass(frozen=True)
class Figure14Config(SeedRange):
    """The experiment; the learner's settings are `SVICConfig`'s (the chapter's).

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1, one batch.
      max_trials: the trial budget per seed.
      time_limit: s a trial must last to balance (the chapter's 600).
      rerun_track_limit: |x| [m] of the rerun's track (Barto's 2.4); 0 for no rerun.
      learner: a JSON object of SVICConfig fields to change ("" for none).
      tuned: comma-separated names of `SVICConfig.preset`s of the chapter's task ("" for
        none), each run on the same seeds, budget and time limit beside the chapter's
        settings and reported under the track and judgement it was tuned for.
      value_points: grid points per axis of the value picture.
      workers: processes running the runs side by side (results do not depend on it;
        with 1, and `progress`, in this process).
    """

    seeds: int = 64
    first_seed: int = 0
    max_trials: int = 300
    time_limit: float = 600.0
    rerun_track_limit: float = 2.4
    learner: str = ""
    tuned: str = ""
    value_points: int = 61
    workers: int = 1

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("workers", self.workers)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("value_points", self.value_points, minimum=2)
        if not is_real(self.rerun_track_limit) or self.rerun_track_limit < 0:
            raise ValueError(f"rerun_track_limit must be a real number >= 0, "
                             f"got {self.rerun_track_limit!r}")
        self.svic_config()              # validates time_limit and learner
        for name in self.tuned_names:
            self.tuned_config(name)     # validates the preset's name and task

    def svic_config(self, track_limit=None) -> SVICConfig:
        """The learner's config; `track_limit` for the rerun."""
        overrides = common.learner_overrides(self.learner)
        return SVICConfig(**{"max_trials": self.max_trials, "time_limit": self.time_limit,
                             **overrides,
                             **({"track_limit": track_limit} if track_limit else {})})

    @property
    def tuned_names(self):
        return common.name_list(self.tuned, "tuned")

    def tuned_config(self, name) -> SVICConfig:
        """The preset `name` at this budget and time limit; ValueError unless it is of
        the chapter's task (its force and actions; any track)."""
        return common.chapter_preset(name, max_trials=self.max_trials, time_limit=self.time_limit)

    def runs(self):
        """Each run as {name, track, svic (its SVICConfig), judgements (those reported),
        preset (None for the chapter's settings)}: the chapter's track, the rerun's, then
        each tuned preset under the judgement it was tuned for."""
        both = tuple(common.JUDGEMENTS)
        out = [{"name": "unbounded", "track": "unbounded", "svic": self.svic_config(),
                "judgements": both, "preset": None}]
        if self.rerun_track_limit:
            track = track_name(self.rerun_track_limit)
            out.append({"name": track, "track": track,
                        "svic": self.svic_config(self.rerun_track_limit),
                        "judgements": both, "preset": None})
        for name in self.tuned_names:
            svic = self.tuned_config(name)
            track = track_name(svic.track_limit)
            out.append({"name": f"{track}, tuned {name}", "track": track, "svic": svic,
                        "judgements": (presets.preset(name).provenance["judgement"],),
                        "preset": name})
        return out


def track_name(track_limit):
    """A run's track: "unbounded" (None) or "track ±2.4 m"."""
    return "unbounded" if track_limit is None else f"track ±{track_limit:g} m"


def run(config, progress=None):
    """Runs every seed under each track setting; returns a dict of results.

    Args:
      config: a `Figure14Config`.
      progress: None, or a callable on each `TrialRecord` as it completes (with
        `config.workers` > 1, on none: the runs go on in other processes).
    """
    seeds = config.seed_list
    specs = config.runs()
    jobs = [(spec["svic"], seeds, config.value_points if i == 0 else None)
            for i, spec in enumerate(specs)]
    with contextlib.ExitStack() as stack:
        if config.workers == 1 or len(jobs) == 1:
            outcomes = (_train_run(job, progress) for job in jobs)
        else:
            outcomes = stack.enter_context(spawn_pool(min(config.workers, len(jobs)))).map(
                _train_run, jobs)
        results = {"config": config, "seeds": seeds, "runs": [], "wall_s": {}}
        for spec, (records, seconds, value) in zip(specs, outcomes):
            svic = spec["svic"]
            results["wall_s"][spec["name"]] = seconds
            bound = common.speed_bound(svic)
            results["runs"].append({
                **spec, "records": records,
                "stats": {j: common.judgement_stats(records, seeds, j, bound)
                          for j in common.JUDGEMENTS},
                "time_til_failure": common.time_til_failure(records, seeds, svic.max_trials,
                                                            svic.time_limit)})
            if value is not None:
                results["value"] = value
    return results


def _train_run(job, progress=None):
    """One run: (records, wall seconds, the value picture of its learner where
    `points` is given, else None)."""
    svic, seeds, points = job
    start = time.perf_counter()
    learner, records = common.train(svic, seeds, progress)
    seconds = time.perf_counter() - start
    return records, seconds, None if points is None else value_picture(learner, points)


def value_picture(learner, points=61):
    """The greedy action and max_i CMAC_i of one trained seed over (θ, θ̇) at ẋ = 0
    (and x = 0): the first seed balanced by a greedy trial, else the first seed."""
    rows = learner.summary()
    run = next((i for i, row in enumerate(rows) if row["greedy_balanced_trial"]), 0)
    policy = learner.policy(run)
    limit = math.radians(FAILURE_ANGLE_DEGREES)
    theta = np.linspace(-1.25 * limit, 1.25 * limit, points)
    theta_dot = np.linspace(-2.5, 2.5, points)
    values = np.empty((points, points, 3))
    for i, rate in enumerate(theta_dot):
        for j, angle in enumerate(theta):
            values[i, j] = policy.action_values(
                {"state": np.array([angle, rate, 0.0]), "cart_position": 0.0})
    return {"seed": learner.seeds[run], "theta": theta, "theta_dot": theta_dot,
            "action": np.argmax(values, axis=-1), "value": values.max(axis=-1)}


# -- the report -------------------------------------------------------------------------


def report(results):
    """The markdown section: the claim checked under both judgements, the cart's drift."""
    config = results["config"]
    first = results["runs"][0]
    svic = first["svic"]
    bound = common.speed_bound(svic)
    lines = []
    for entry, judgement in table_order(results["runs"]):
        stats = entry["stats"][judgement]
        within = stats["within_speed_bound"]
        lines.append(
            f"| {entry['name']} | {common.judgement_name(judgement, entry['svic'])} "
            f"| {stats['balanced']:.0%} | {common.fmt(stats['q1'])} "
            f"| {common.fmt(stats['median'])} | {common.fmt(stats['q3'])} "
            f"| **{stats['verdict']}** | {common.fmt(stats['median_peak_speed'])} "
            f"| {common.fmt(stats['median_final_position'])} "
            f"| {'—' if math.isnan(within) else f'{within:.0%}'} |")
    plain = []
    for entry, judgement in table_order(results["runs"]):
        stats = entry["stats"][judgement]
        name = common.judgement_name(judgement, entry["svic"])
        median = ("beyond the budget (fewer than half the seeds balanced)"
                  if math.isinf(stats["median"]) else common.fmt(stats["median"]))
        plain.append(
            f"- {entry['name']}, judgement {name}: median "
            f"failures before balance {median}, quartiles {common.fmt(stats['q1'])} and "
            f"{common.fmt(stats['q3'])} (— is beyond the budget); {stats['balanced']:.0%} "
            f"balance within {svic.max_trials} trials. \"Balances after 38 failures\" "
            f"**{stats['verdict']}**.")
    value = results["value"]
    wall = ", ".join(f"{name} {seconds:.0f} s" for name, seconds in results["wall_s"].items())
    note = tuned_note(results["runs"])
    budget_note = ("" if config.max_trials >= 300 else
                   f" (a trial budget of {config.max_trials}, below the default 300, "
                   "to keep the reproduction within its time)")
    return f"""## Figure 1-4 over {config.seeds} seeds: does SVIC balance after 38 failures?

`scripts/figure_1_4.py`: SVIC (Figure 1-3) with `SVICConfig()`'s settings: the chapter's ξ = {svic.greedy_probability}
and {svic.num_storage} storage elements per CMAC; β = {svic.learning_rate} and γ = {svic.discount}, which the chapter does not give,
{svic.num_partitions} partitions of {"×".join(map(str, svic.resolution))} regions over
(θ, θ̇, ẋ) in ±({svic.upper[0]:.3g} rad, {svic.upper[1]:g} rad/s, {svic.upper[2]:g} m/s),
failure-only reinforcement; seeds {config.first_seed}–{config.first_seed + config.seeds - 1} in
one batch, at most {svic.max_trials} trials each{budget_note}; a seed stops at its first trial
balanced by both judgements. Balance is a trial lasting {svic.time_limit:g} s. The chapter's run
balanced on trial 39, after 38 failures. Quartiles are order statistics over all seeds, an
unbalanced seed counting as more than any budget (— where a quartile is not reached). The
velocity bound is the CMAC box's ẋ bound, ±{bound:g} m/s: a balanced seed whose cart went faster
balanced with its velocity input clipped at the box's edge.{note} Times: {wall}.

![time-til-failure](figure_1_4.png)

| track | balance judged by | balanced | Q1 | median failures | Q3 | "after 38 failures" | median peak \\|ẋ\\| [m/s] | median final \\|x\\| [m] | within ±{bound:g} m/s |
|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(lines)}

{chr(10).join(plain)}

![ECDF of failures before balance](ecdf.png)

The chapter's track is unbounded, so a balanced trial may run the cart far away; the table gives
how fast and how far for the first balanced trial of each seed (both judgements), the figure
below every one of them.

![cart drift](cart.png)

Value picture: seed {value['seed']}'s greedy action and max_i CMAC_i over (θ, θ̇) at ẋ = 0 after
training, with the failure boundary |θ| = 12° dashed.

![value picture](value.png)
"""


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): "balances after 38 failures"
    under each run and judgement, in the report's order."""
    config = results["config"]
    rows = []
    for entry, judgement in table_order(results["runs"]):
        stats = entry["stats"][judgement]
        letter = "(a) learning trial" if judgement == "learning" else "(b) greedy trial"
        rows.append(summary.row(
            f"Figure 1-4: SVIC balances after 38 failures — {entry['name']}, {letter}",
            "38 failures (the chapter's one run)", common.fmt(stats["median"]),
            summary.quartiles(stats["q1"], stats["q3"], stats["balanced"]),
            len(results["seeds"]), config.max_trials, stats["verdict"]))
    return rows


def table_order(runs):
    """(entry, judgement) of each table row: each of the chapter's runs under each
    judgement, followed by the tuned runs of its track and judgement."""
    chapter = [e for e in runs if e["preset"] is None]
    tuned = [e for e in runs if e["preset"] is not None]
    order = []
    for entry in chapter:
        for judgement in entry["judgements"]:
            order.append((entry, judgement))
            order += [(t, judgement) for t in tuned
                      if t["track"] == entry["track"] and judgement in t["judgements"]]
    shown = {id(e) for e, _ in order}
    return order + [(t, j) for t in tuned if id(t) not in shown for j in t["judgements"]]


def tuned_note(runs):
    """What the tuned rows are, or "" without them."""
    parts = []
    for name in (e["preset"] for e in runs if e["preset"] is not None):
        found = presets.preset(name)
        parts.append(f"`{name}` ({found.description.rstrip('.')}; tuned on seeds "
                     f"{found.tuning_seeds()}, {found.provenance['trials']} trials)")
    return ("\n\nThe tuned rows run `SVICConfig.preset(NAME)` on the same seeds, budget and "
            "time limit, under the judgement it was tuned for: " + "; ".join(parts) + "."
            if parts else "")


# -- the figures --------------------------------------------------------------------------


def plot_time_til_failure(results, path, individual=5):
    """Median and interquartile band of time-til-failure against trial, per run, a few
    seeds drawn thin, and the chapter's run marked."""
    plt = common.pyplot()

    figure, axes = plt.subplots(1, len(results["runs"]), figsize=(6 * len(results["runs"]), 4.2),
                                squeeze=False, sharey=True)
    for ax, entry in zip(axes[0], results["runs"]):
        ttf = entry["time_til_failure"]
        trials = np.arange(1, ttf.shape[1] + 1)
        for row in ttf[:individual]:
            ax.plot(trials, row, lw=0.5, alpha=0.5, color="grey")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            q1, median, q3 = np.nanpercentile(ttf, [25, 50, 75], axis=0)
        ax.fill_between(trials, q1, q3, alpha=0.3, color="C0", label="interquartile band")
        ax.plot(trials, median, color="C0", lw=2,
                label=f"learning trials: median over {ttf.shape[0]} seeds")
        greedy = common.time_til_failure(entry["records"], results["seeds"], ttf.shape[1],
                                         entry["svic"].time_limit, "greedy")
        if np.isfinite(greedy).any():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                ax.plot(trials, np.nanmedian(greedy, axis=0), color="C2", lw=1.5, ls="--",
                        label="greedy trial after each: median")
        ax.fill_between([1, CHAPTER_BALANCED_TRIAL - 1], 0.02, CHAPTER_SHORT_SECONDS,
                        color="C3", alpha=0.12, label="chapter: trials 1–38 under 10 s")
        ax.plot(*CHAPTER_LONG_TRIAL, "v", color="C3", label="chapter: trial 29, about 16 s")
        ax.plot(CHAPTER_BALANCED_TRIAL, entry["svic"].time_limit, "^", color="C3", ms=9,
                label="chapter: trial 39, over 600 s")
        ax.set_yscale("log")
        ax.set_xlabel("trial")
        ax.set_title(entry["name"])
    axes[0, 0].set_ylabel("time-til-failure [s]")
    axes[0, 0].legend(fontsize=7, loc="lower right")
    figure.suptitle("Figure 1-4 over seeds (a seed balanced by a judgement holds the time limit after)")
    common.save_figure(figure, path)


def plot_ecdf(results, path):
    """The ECDF of failures before balance, both judgements, each run."""
    plt = common.pyplot()

    figure, ax = plt.subplots(figsize=(6, 4))
    seeds = results["seeds"]
    for i, entry in enumerate(results["runs"]):
        for judgement, style in (("learning", "-"), ("greedy", "--")):
            if judgement not in entry["judgements"]:
                continue
            count, balanced = common.failures(entry["records"], seeds, judgement)
            values = np.sort(count[balanced])
            share = np.arange(1, values.size + 1) / len(seeds)
            ax.step(np.concatenate([[0], values]), np.concatenate([[0], share]), style,
                    where="post", color=f"C{i}",
                    label=f"{entry['name']}, {judgement} ({balanced.mean():.0%})")
    ax.axvline(common.CLAIM_FAILURES, color="C3", lw=1, ls=":", label="chapter: 38")
    ax.set_xlabel("failures before balance")
    ax.set_ylabel("share of seeds balanced")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7)
    common.save_figure(figure, path)


def plot_cart(results, path):
    """Peak |ẋ| against final |x| of every balanced trial, each run."""
    plt = common.pyplot()

    figure, ax = plt.subplots(figsize=(6, 4))
    for i, entry in enumerate(results["runs"]):
        for judgement, marker in (("learning", "o"), ("greedy", "x")):
            prefix = common.JUDGEMENTS[judgement]
            points = [(getattr(r, f"{prefix}peak_speed"), getattr(r, f"{prefix}final_position"))
                      for r in entry["records"] if getattr(r, f"{prefix}balanced")]
            if points:
                speed, position = np.array(points).T
                ax.scatter(position + 1e-3, speed, marker=marker, s=14, color=f"C{i}",
                           label=f"{entry['name']}, {judgement}")
    bound = common.speed_bound(results["runs"][0]["svic"])
    ax.axhline(bound, color="k", lw=0.8, ls=":", label=f"CMAC's ẋ bound {bound:g} m/s")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("final |x| [m]")
    ax.set_ylabel("peak |ẋ| [m/s]")
    ax.set_title("balanced trials: how far and how fast the cart went")
    ax.legend(fontsize=7)
    common.save_figure(figure, path)


def plot_value(results, path):
    """The value picture: greedy action and max_i CMAC_i over (θ, θ̇) at ẋ = 0."""
    plt = common.pyplot()
    from matplotlib.colors import ListedColormap

    value = results["value"]
    degrees = np.degrees(value["theta"])
    extent = (degrees[0], degrees[-1], value["theta_dot"][0], value["theta_dot"][-1])
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    image = axes[0].imshow(value["action"], origin="lower", aspect="auto", extent=extent,
                           cmap=ListedColormap(["C0", "C1", "lightgrey"]), vmin=-0.5, vmax=2.5)
    bar = figure.colorbar(image, ax=axes[0], ticks=[0, 1, 2])
    bar.ax.set_yticklabels(["+20 N", "−20 N", "0 N"])
    axes[0].set_title(f"greedy action, seed {value['seed']}")
    image = axes[1].imshow(value["value"], origin="lower", aspect="auto", extent=extent,
                           cmap="viridis")
    figure.colorbar(image, ax=axes[1])
    axes[1].set_title("max_i CMAC_i(θ, θ̇, ẋ = 0)")
    for ax in axes:
        for sign in (-1, 1):
            ax.axvline(sign * FAILURE_ANGLE_DEGREES, color="r", ls="--", lw=1)
        ax.set_xlabel("θ [°]")
        ax.set_ylabel("θ̇ [rad/s]")
    common.save_figure(figure, path)


def write(results, out):
    """Writes trials.csv, seeds.csv, the figures, summary.json and report.md into `out`;
    returns it."""
    out = pathlib.Path(out)
    header, rows = None, []
    for entry in results["runs"]:
        header, part = common.record_rows(entry["records"], run=entry["name"])
        rows += part
    io.write_csv_atomic(out / "trials.csv", header, rows)
    seed_rows, seed_header = [], None
    for entry in results["runs"]:
        for row in summarize(entry["records"], results["seeds"]):
            seed_header = ["run", *row]
            seed_rows.append([entry["name"], *("" if v is None else v for v in row.values())])
    io.write_csv_atomic(out / "seeds.csv", seed_header, seed_rows)
    io.write_json_atomic(out / "learner.json",
                         {entry["name"]: entry["svic"].to_dict() for entry in results["runs"]})
    plot_time_til_failure(results, out / "figure_1_4.png")
    plot_ecdf(results, out / "ecdf.png")
    plot_cart(results, out / "cart.png")
    plot_value(results, out / "value.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
