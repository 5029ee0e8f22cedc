"""Figure 1-2: policy stabilization time against exploration on Howard's taxicab.

SVI (Figure 1-1) with γ = 0.4 and β = 0.1, for exploration 1 − ξ on a grid from 0 to 1,
many runs per point, all in one batch. A run's policy stabilization time is the
iteration at which its greedy policy η first takes a value that then holds for 500
iterations (its earliest stable policy, `stabilization.measure`). The report checks
the chapter's claims against the measurements.

    results = run(Figure12Config(points=3, runs_per_point=4, steps=1500))
    write(results, "out/figure_1_2")     # runs.csv, figure_1_2.png, report.md
"""

import dataclasses
import pathlib

import numpy as np

from rl.common import io
from rl.experiments import common, markdown, stabilization, summary, taxicab
from rl.tabular.svi import SVIConfig
from tasks.checks import check_count

LOW_GREEDY = 0.7        # the chapter: for ξ < 0.7 the earliest stable policy is optimal
SCARCE = 0.3            # the chapter: under 30% exploration settles on a suboptimal policy


@dataclasses.dataclass(frozen=True)
class Figure12Config:
    """The experiment; defaults are the chapter's (γ = 0.4, β = 0.1, window 500).

    Attributes:
      discount: γ; learning_rate: β.
      points: exploration levels 1 − ξ, evenly from 0 to 1; runs_per_point: runs at each.
      steps: SVI iterations; window: iterations a policy must hold to be stable.
      seed: the batch's seed.
    """

    discount: float = 0.4
    learning_rate: float = 0.1
    points: int = 21
    runs_per_point: int = 100
    steps: int = 20_000
    window: int = 500
    seed: int = 0

    def __post_init__(self):
        SVIConfig(discount=self.discount, learning_rate=self.learning_rate)
        check_count("points", self.points, minimum=2, maximum=taxicab.MAX_RUNS // 2)
        check_count("runs_per_point", self.runs_per_point,
                    maximum=taxicab.MAX_RUNS // self.points)
        check_count("window", self.window)
        check_count("steps", self.steps, minimum=self.window)
        check_count("seed", self.seed, minimum=0)

    @property
    def exploration(self):
        """The grid of 1 − ξ, from 0 to 1."""
        return np.linspace(0.0, 1.0, self.points)


def run(config, progress=None):
    """Runs every point's runs in one batch; returns a dict of results.

    Args:
      config: a `Figure12Config`.
      progress: None, or a callable on the iterations of each chunk as it is done.

    Returns:
      {"config", "exploration" (per run), `stabilization.measure`'s per-run arrays,
      "optimal" (η* by policy iteration), "action_names", "summary" (`summarize`)}.
    """
    if not isinstance(config, Figure12Config):
        raise TypeError(f"config must be a Figure12Config, got {type(config).__name__}")
    env, plan = taxicab.solved(config.discount)
    exploration = np.repeat(config.exploration, config.runs_per_point)
    learner = taxicab.svi(env, config, 1.0 - exploration)
    measured = stabilization.measure(learner, plan.policy, config.steps, config.window,
                                     progress=progress)
    results = {"config": config, "exploration": exploration, **measured,
               "optimal": plan.policy, "action_names": np.array(env.action_names)}
    results["summary"] = summarize(config, results)
    return results


def summarize(config, results):
    """Per grid point: median and quartiles of stabilization time, with runs that
    never stabilized counted at the horizon (so they are not dropped), and the
    shares of runs that stabilized and whose earliest stable policy is optimal."""
    time = np.where(results["stabilized"], results["time"], config.steps)
    rows = []
    for point in config.exploration:
        at = np.isclose(results["exploration"], point)
        optimal_times = results["time"][at & results["stable_optimal"]]
        rows.append({
            "exploration": point,
            "stabilized": results["stabilized"][at].mean(),
            "median": np.median(time[at]),
            "q25": np.percentile(time[at], 25),
            "q75": np.percentile(time[at], 75),
            "median_optimal": np.median(optimal_times) if optimal_times.size else np.nan,
            "stable_optimal": results["stable_optimal"][at].mean(),
            "final_optimal": results["final_optimal"][at].mean(),
        })
    return rows


def average_ranks(values):
    """Ranks 1..n of `values`, ties sharing the mean of their ranks (for Spearman's ρ)."""
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    upper = np.cumsum(counts)
    return ((upper - counts + 1 + upper) / 2)[inverse]


def plot(results, path):
    """Median and interquartile range of stabilization time against exploration, and the
    share of runs whose earliest stable policy is optimal."""
    plt = common.pyplot()
    config, summary = results["config"], results["summary"]
    x = 100 * np.array([row["exploration"] for row in summary])
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.fill_between(x, [r["q25"] for r in summary], [r["q75"] for r in summary],
                    alpha=0.25, color="C0", label="interquartile range")
    ax.plot(x, [r["median"] for r in summary], "o-", color="C0", label="median")
    ax.set_yscale("symlog", linthresh=10)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("exploration 1 − ξ (%)")
    ax.set_ylabel("policy stabilization time (iterations)")
    share = ax.twinx()
    share.plot(x, [100 * r["stable_optimal"] for r in summary], "s--", color="C3",
               label="earliest stable policy optimal")
    share.set_ylabel("runs whose earliest stable policy is optimal (%)", color="C3")
    share.set_ylim(-3, 103)
    lines = ax.get_legend_handles_labels()
    more = share.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="lower right", fontsize=8)
    ax.set_title(f"Figure 1-2: SVI on the taxicab, γ = {config.discount}, "
                 f"β = {config.learning_rate}, {config.runs_per_point} runs per point",
                 fontsize=9)
    common.save_figure(fig, path)


def _verdict(holds, fails):
    return "holds" if holds else ("does not hold" if fails else "partly holds")


def claim_checks(results):
    """The chapter's four claims, each measured: {name: {"share" or "rank", "verdict"}}
    (shares of runs whose earliest stable policy is optimal; Spearman's ρ of exploration
    against stabilization time, a never-stabilized run counting at the horizon)."""
    config, points = results["config"], results["summary"]
    explore, optimal_share = results["exploration"], results["stable_optimal"]
    low, scarce = 1 - explore < LOW_GREEDY - 1e-9, explore < SCARCE - 1e-9
    high = ~low
    time = np.where(results["stabilized"], results["time"], config.steps)
    rank = np.corrcoef(average_ranks(explore), average_ranks(time))[0, 1]
    low_points = [r["stable_optimal"] for r in points
                  if 1 - r["exploration"] < LOW_GREEDY - 1e-9]
    low_share, high_share = optimal_share[low].mean(), optimal_share[high].mean()
    scarce_share = optimal_share[scarce].mean()
    return {
        "low": {"share": low_share, "runs": int(low.sum()), "points": low_points,
                "verdict": _verdict(min(low_points) >= 0.9, low_share < 0.5)},
        "high": {"share": high_share, "runs": int(high.sum()),
                 "verdict": _verdict(high_share < 0.5, high_share > 0.9)},
        "scarce": {"share": scarce_share, "runs": int(scarce.sum()),
                   "final": results["final_optimal"][scarce].mean(),
                   "verdict": _verdict(scarce_share < 0.5, scarce_share > 0.9)},
        "speed": {"rank": rank, "verdict": _verdict(rank < -0.1, rank > 0.1)},
    }


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): the chapter's four claims."""
    checks, runs = claim_checks(results), int(results["exploration"].size)
    low, high, scarce = checks["low"], checks["high"], checks["scarce"]
    return [
        summary.row("Figure 1-2: for ξ < 0.7 the earliest stable policy is optimal",
                    "the chapter: optimal", f"optimal in {low['share']:.1%} of runs",
                    f"per point {min(low['points']):.0%}–{max(low['points']):.0%}; "
                    f"{low['runs']} runs", runs, None, low["verdict"]),
        summary.row("Figure 1-2: for ξ ≥ 0.7 the earliest stable policy is often not optimal",
                    "the chapter: not optimal", f"optimal in {high['share']:.1%} of runs",
                    f"{high['runs']} runs", runs, None, high["verdict"]),
        summary.row("Figure 1-2: under 30% exploration SVI settles on a suboptimal policy",
                    "the chapter: suboptimal", f"suboptimal in {1 - scarce['share']:.1%} "
                    "of runs", f"{scarce['runs']} runs; optimal at the horizon in "
                    f"{scarce['final']:.1%}", runs, None, scarce["verdict"]),
        summary.row("Figure 1-2: more exploration speeds stabilization",
                    "the chapter: faster with more exploration",
                    f"Spearman's ρ {checks['speed']['rank']:+.2f}",
                    "exploration against stabilization time over every run", runs, None,
                    checks["speed"]["verdict"]),
    ]


def report(results):
    """The chapter's claims, each with the measurement that checks it and a verdict."""
    config, points = results["config"], results["summary"]
    names = results["action_names"]
    explore = results["exploration"]
    never = int((~results["stabilized"]).sum())
    checks = claim_checks(results)
    low, high, scarce, rank = (checks["low"], checks["high"], checks["scarce"],
                               checks["speed"]["rank"])
    first, middle, last = points[0], points[len(points) // 2], points[-1]
    table = markdown.table(
        ["exploration 1 − ξ", "median stabilization time", "interquartile range", "stabilized",
         "earliest stable policy optimal", "greedy policy optimal at the end"],
        [[f"{100 * r['exploration']:.0f}%", f"{r['median']:.0f}",
          f"{r['q25']:.0f}–{r['q75']:.0f}", f"{100 * r['stabilized']:.0f}%",
          f"{100 * r['stable_optimal']:.0f}%", f"{100 * r['final_optimal']:.0f}%"]
         for r in points])
    return f"""## Figure 1-2: policy stabilization on the taxicab

SVI with γ = {config.discount}, β = {config.learning_rate}, {config.points} exploration levels
1 − ξ from 0 to 1, {config.runs_per_point} runs each ({explore.size} runs in one batch),
{config.steps} iterations, stabilization window {config.window}, seed {config.seed}. The
optimal policy (policy iteration) is ({" ".join(names[results["optimal"]])}) in states
(1, 2, 3). {never} runs never held a policy for {config.window} iterations within the horizon;
they count as not optimal, and at the horizon in the times (the "stabilized" column).

![Figure 1-2](figure_1_2.png)

{table}

The chapter's claims, measured:

- *For ξ < 0.7 the earliest stable policy is optimal*:
  **{low["verdict"]}**. Optimal in
  {100 * low["share"]:.1f}% of the {low["runs"]} runs with ξ < 0.7; per point
  from {100 * min(low["points"]):.0f}% to {100 * max(low["points"]):.0f}%.
- *For ξ ≥ 0.7 it often is not*:
  **{high["verdict"]}**. Optimal in
  {100 * high["share"]:.1f}% of the {high["runs"]} runs with ξ ≥ 0.7.
- *Too little exploration (< 30%) appears to settle on a suboptimal policy*:
  **{scarce["verdict"]}**.
  {100 * (1 - scarce["share"]):.1f}% of those runs' earliest stable policies are
  suboptimal, while at the horizon {100 * scarce["final"]:.1f}% of them
  hold the optimal policy (the chapter: in the limit the optimal policy prevails).
- *More exploration speeds stabilization*: **{checks["speed"]["verdict"]}**. The rank
  correlation between exploration and stabilization time is {rank:+.2f}; the median time is
  {first["median"]:.0f} iterations at {100 * first["exploration"]:.0f}% exploration,
  {middle["median"]:.0f} at {100 * middle["exploration"]:.0f}% and {last["median"]:.0f} at
  {100 * last["exploration"]:.0f}%. Among runs whose earliest stable policy is optimal the median
  is {middle["median_optimal"]:.0f} at {100 * middle["exploration"]:.0f}% and
  {last["median_optimal"]:.0f} at {100 * last["exploration"]:.0f}%.
"""


def write(results, out):
    """Writes runs.csv (one row per run), figure_1_2.png, summary.json and report.md into
    `out`; returns it."""
    out = pathlib.Path(out)
    names = results["action_names"]
    io.write_csv_atomic(out / "runs.csv", [
        "run", "exploration", "greedy_probability", "stabilized", "stabilization_time",
        "earliest_stable_policy", "earliest_stable_optimal", "final_policy", "final_optimal"],
        [[run, f"{e:.4f}", f"{1 - e:.4f}", int(s), int(t),
          " ".join(names[p]) if s else "", int(o), " ".join(names[f]), int(fo)]
         for run, (e, s, t, p, o, f, fo) in enumerate(zip(
             results["exploration"], results["stabilized"], results["time"],
             results["stable_policy"], results["stable_optimal"], results["final_policy"],
             results["final_optimal"]))])
    plot(results, out / "figure_1_2.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
