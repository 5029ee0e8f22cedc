"""The explicit-model controller (`rl.model_control`) on Barto's task and on the chapter's.

Each seed fits per action an affine model of its own transitions and acts on it; two
ways of using the model are compared on the same seeds (and, through
`rl.svic.seed_streams`, the same initial angles as SVIC's and ASE/ACE's): "lqr", the
action nearest the LQR force of the linear model the fits give, and "lookahead", an
exhaustive search of `horizon` steps over the per-action fits with the LQR value as
terminal cost. The tasks:

    barto          ±2.4 m track, ±10 N, two actions; balanced: a trial of 100,000 steps
    chapter        unbounded track, ±20 N, three actions, state (θ, θ̇, ẋ); 600 s
    chapter_track  the chapter's, on a ±2.4 m track, with x in the state; 600 s

A seed is judged on its learning trial (there is no exploration after the warm-up):
failures before its first trial that lasts the time limit, within `max_trials`.

    results = run(ModelControlExperimentConfig(seeds=4, max_trials=10, tasks="barto"))
    write(results, "out/model_control")     # trials.csv, seeds.csv, ecdf.png, report.md
"""

import concurrent.futures
import dataclasses
import math
import pathlib
import time

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.common.stats import censored_quantiles
from rl.experiments import common
from rl.model_control import CONTROLLERS, ModelControl, ModelControlConfig
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS
from tasks.checks import check_count

# the settings every task shares, chosen on seeds 2000-2015
SETTINGS = {"warmup_transitions": 5, "refit_interval": 50}
TASKS = {
    "barto": {"track_limit": logic.BARTO_TRACK_LIMIT, "force": logic.BARTO_FORCE,
              "num_actions": 2, "time_limit": logic.BARTO_TIME_LIMIT},
    "chapter": {"include_cart_position": False},
    "chapter_track": {"track_limit": logic.BARTO_TRACK_LIMIT},
}
TASK_NAMES = {"barto": "Barto's (±2.4 m, ±10 N, 2 actions, 100,000 steps)",
              "chapter": "the chapter's (unbounded, ±20 N, 3 actions, 600 s, no x)",
              "chapter_track": "the chapter's on a ±2.4 m track, x in the state (600 s)"}
TARGET = {"balanced": 0.95, "median": 3, "max": 5}      # share, median and most failures


@dataclasses.dataclass(frozen=True)
class ModelControlExperimentConfig(SeedRange):
    """The experiment.

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1, one batch.
      max_trials: the trial budget per seed.
      tasks: comma-separated keys of TASKS.
      controllers: comma-separated `rl.model_control.CONTROLLERS`.
      horizon: the lookahead's steps (at most what K^n <= 4096 allows: 7 with three
        actions, where a larger value is cut to 7).
      integrator: "rk4" (MuJoCo's) or "euler" (the 1983 explicit Euler).
      learner: a JSON object of ModelControlConfig fields to change ("" for none).
      workers: processes running the (task, controller) runs side by side.
    """

    seeds: int = 64
    first_seed: int = 0
    max_trials: int = 100
    tasks: str = "barto,chapter,chapter_track"
    controllers: str = "lqr,lookahead"
    horizon: int = 8
    integrator: str = "rk4"
    learner: str = ""
    workers: int = 2

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("horizon", self.horizon)
        check_count("workers", self.workers)
        self.task_list                  # validates tasks
        self.controller_list            # validates controllers
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        self.jobs()             # validates learner and every run's config

    @property
    def task_list(self):
        """The keys of TASKS to run, in the order `tasks` names them."""
        return common.name_list(self.tasks, "tasks", TASKS, at_least_one=True)

    @property
    def controller_list(self):
        """The `rl.model_control.CONTROLLERS` to run, in the order `controllers` names them."""
        return common.name_list(self.controllers, "controllers", CONTROLLERS, at_least_one=True)

    def learner_config(self, task, controller):
        """The `ModelControlConfig` of one run."""
        overrides = common.learner_overrides(self.learner, ModelControlConfig)
        if "controller" in overrides:
            raise ValueError("learner must not set controller: the controllers flag chooses them")
        fields = {**SETTINGS, **TASKS[task], "controller": controller,
                  "max_trials": self.max_trials, "integrator": self.integrator, **overrides}
        if controller == "lookahead":
            actions = fields.get("num_actions", logic.NUM_ACTIONS)
            fields.setdefault("horizon", min(self.horizon, int(math.log(4096, actions) + 1e-9)))
        return ModelControlConfig(**fields)

    def jobs(self):
        """(task, controller, ModelControlConfig) of every run."""
        return [(task, controller, self.learner_config(task, controller))
                for task in self.task_list for controller in self.controller_list]


def train(config, seeds, progress=None):
    """Runs `ModelControl` with `config` on `seeds` (one batch, one thread) to its end;
    returns the learner; `progress` (a callable on each record) if given."""
    learner = ModelControl(config, seeds, nthread=1)
    for record in learner.train():
        if progress is not None:
            progress(record)
    return learner


def run_seeds(config, seeds):
    """`config` (a `ModelControlConfig`) on `seeds` as one sweep job: a dict per seed, in
    order, of the same shape as `rl.experiments.common.run_seeds`'s (summarize's row,
    failures to balance under each judgement, the seed's trial records); the greedy
    judgement is None, as there are no greedy trials."""
    if not isinstance(config, ModelControlConfig):
        raise TypeError(f"config must be a ModelControlConfig, got {type(config).__name__}")
    learner = train(config, seeds)
    out = []
    for row in learner.summary():
        for judgement, prefix in common.JUDGEMENTS.items():
            row[f"{judgement}_failures_to_balance"] = (
                row[f"{prefix}failures"] if row[f"{prefix}balanced_trial"] is not None else None)
        row["records"] = [{**r.as_dict(), "index": i} for i, r in enumerate(learner.records)
                          if r.seed == row["seed"]]
        out.append(row)
    return out


def _job(job):
    """One run: (task, controller, config, records, fits, unsolved, CPU s, wall s)."""
    task, controller, config, seeds = job
    cpu, wall = time.process_time(), time.perf_counter()
    learner = train(config, seeds)
    return (task, controller, config, learner.records, learner.fits.tolist(),
            learner.unsolved.tolist(), time.process_time() - cpu, time.perf_counter() - wall)


def stats(records, seeds):
    """Failures before balance per seed, share balanced, censored quartiles, the most
    failures (inf if a seed never balanced), and whether the target holds."""
    count, balanced = common.failures(records, seeds, "learning")
    q1, median, q3 = censored_quantiles(count, balanced)
    most = float(count.max()) if balanced.all() else math.inf
    share = float(balanced.mean())
    met = share >= TARGET["balanced"] and median <= TARGET["median"] and (
        float(np.max(np.where(balanced, count, np.inf))) <= TARGET["max"])
    return {"failures": count, "balanced": balanced, "share": share, "q1": q1,
            "median": median, "q3": q3, "max": most, "target": bool(met)}


def run(config, progress=None):
    """Runs every (task, controller) over the seeds; returns a dict of results.

    Args:
      config: a `ModelControlExperimentConfig`.
      progress: None, or a callable called once per finished run.
    """
    seeds = config.seed_list
    jobs = [(*job, seeds) for job in config.jobs()]
    pool = None
    if config.workers == 1 or len(jobs) == 1:
        outcomes = map(_job, jobs)
    else:
        pool = concurrent.futures.ProcessPoolExecutor(min(config.workers, len(jobs)))
        outcomes = pool.map(_job, jobs)
    runs = []
    try:
        for task, controller, learner, records, fits, unsolved, cpu, wall in outcomes:
            runs.append({"task": task, "controller": controller, "config": learner,
                         "records": records, "fits": fits, "unsolved": unsolved,
                         "cpu_s": cpu, "wall_s": wall, "steps": sum(r.steps for r in records),
                         "stats": stats(records, seeds),
                         "learning": common.judgement_stats(records, seeds, "learning")})
            if progress is not None:
                progress(runs[-1])
    finally:
        if pool is not None:
            pool.shutdown()
    return {"config": config, "seeds": seeds, "runs": runs}


# -- the report -------------------------------------------------------------------------


def _rank(entry):
    s = entry["stats"]
    return (-s["share"], s["median"], float(np.mean(s["failures"])), entry["cpu_s"])


def verdicts(results):
    """Per task, which way of using the model wins (share balanced, then median and mean
    failures, then CPU time), and whether it meets the target."""
    lines = []
    tasks = dict.fromkeys(entry["task"] for entry in results["runs"])
    for task in tasks:
        own = sorted((e for e in results["runs"] if e["task"] == task), key=_rank)
        best, s = own[0], own[0]["stats"]
        others = "; ".join(
            f"{e['controller']} {e['stats']['share']:.0%}, median "
            f"{common.fmt(e['stats']['median'])}, mean {np.mean(e['stats']['failures']):.2f}, "
            f"{e['cpu_s']:.1f} s" for e in own[1:])
        tie = (len(own) > 1 and _rank(own[1])[:3] == _rank(best)[:3])
        how = "ties on failures and wins on CPU time" if tie else "wins"
        target = "meets" if s["target"] else "misses"
        lines.append(
            f"- {TASK_NAMES[task]}: **{best['controller']} {how}** ({s['share']:.0%} balanced, "
            f"median {common.fmt(s['median'])}, mean {np.mean(s['failures']):.2f}, most "
            f"{common.fmt(s['max'])} failures, {best['cpu_s']:.1f} s CPU)"
            + (f" against {others}" if others else "") + f"; it {target} the target "
            f"(≥ {TARGET['balanced']:.0%} balanced, median ≤ {TARGET['median']}, every "
            f"seed ≤ {TARGET['max']}).")
    return lines


def report(results):
    """The markdown section: the table, the verdicts, the ECDF."""
    config = results["config"]
    seeds = results["seeds"]
    rows = []
    for entry in results["runs"]:
        s, learning = entry["stats"], entry["learning"]
        learner = entry["config"]
        how = learner.controller + (f", n = {learner.horizon}"
                                    if learner.controller == "lookahead" else "")
        rows.append(
            f"| {entry['task']} | {how} | {s['share']:.0%} | {common.fmt(s['q1'])} "
            f"| {common.fmt(s['median'])} | {common.fmt(s['q3'])} | {common.fmt(s['max'])} "
            f"| {np.mean(s['failures']):.2f} "
            f"| {common.fmt(learning['median_peak_speed'])} "
            f"| {common.fmt(learning['max_final_position'])} | {sum(entry['unsolved'])} "
            f"| {entry['cpu_s']:.0f} | {entry['steps'] / max(entry['cpu_s'], 1e-9):.3g} |")
    base = ModelControlConfig(**SETTINGS)
    return f"""## The explicit-model controller: a fitted affine model, controlled optimally

`scripts/model_control.py` (`rl.model_control`): each seed fits, per action k, the model
x' ≈ x + [x, 1]·W_k to its own real transitions (least squares from running sums, ridge
λ = {base.ridge:g}), takes the linear model x' = A x + B u + c they give (A from the
fits' mean, B from their offsets against the push u = ±1, 0), solves the discrete Riccati
equation for Σ xᵀQx + R u² (Q = diag{tuple(round(w, 3) for w in base.state_weights)} over
(θ, θ̇, ẋ, x), R = {base.action_weight:g}) and acts: **lqr**, the push nearest the LQR force
−Kx; **lookahead**, an exhaustive search over n pushes on the per-action fits, stage cost
xᵀQx + R u² plus {base.failure_cost:g} for each predicted failure, terminal cost xᵀPx. It
pushes at random (the seed's exploration stream) until each action has
{base.warmup_transitions} transitions, refits every {base.refit_interval} steps and after
each trial, and never explores again.

Seeds {seeds[0]}–{seeds[-1]} (the Barto experiment's report seeds, and SVIC's initial
angles), at most {config.max_trials} trials each, {config.integrator}; a seed stops when a
trial lasts the task's time limit. Failures are those before that trial; quartiles are
order statistics, a seed never balanced counting as beyond the budget (—); "most" is the
largest count (— if a seed never balanced). Peak |ẋ| and final |x| are of the balanced
trials (median and largest); "unsolved" counts refits whose Riccati recursion diverged.
CPU seconds are the run's own process time (one batch, one thread).

| task | controller | balanced | Q1 | median failures | Q3 | most | mean | median peak \\|ẋ\\| [m/s] | largest final \\|x\\| [m] | unsolved | CPU s | steps per CPU s |
|---|---|---|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(rows)}

{chr(10).join(verdicts(results))}

![ECDF of failures before balance](ecdf.png)
"""


def plot_ecdf(results, path):
    """The ECDF of failures before balance, each task and controller."""
    plt = common.pyplot()
    figure, ax = plt.subplots(figsize=(6.5, 4))
    tasks = list(dict.fromkeys(e["task"] for e in results["runs"]))
    for entry in results["runs"]:
        s = entry["stats"]
        values = np.sort(s["failures"][s["balanced"]])
        share = np.arange(1, values.size + 1) / len(results["seeds"])
        ax.step(np.concatenate([[0], values]), np.concatenate([[0], share]),
                "-" if entry["controller"] == "lqr" else "--", where="post",
                color=f"C{tasks.index(entry['task'])}",
                label=f"{entry['task']}, {entry['controller']} ({s['share']:.0%})")
    ax.axvline(TARGET["max"], color="k", lw=1, ls=":", label=f"target: ≤ {TARGET['max']}")
    ax.set_xlabel("failures before balance")
    ax.set_ylabel("share of seeds balanced")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7)
    common.save_figure(figure, path)


def write(results, out):
    """Writes trials.csv, seeds.csv, learners.json, ecdf.png and report.md into `out`."""
    out = pathlib.Path(out)
    header, rows = None, []
    for entry in results["runs"]:
        header, part = common.record_rows(entry["records"], task=entry["task"],
                                          controller=entry["controller"])
        rows += part
    io.write_csv_atomic(out / "trials.csv", header, rows)
    seed_rows = []
    for entry in results["runs"]:
        s = entry["stats"]
        for i, seed in enumerate(results["seeds"]):
            seed_rows.append([entry["task"], entry["controller"], seed, int(s["failures"][i]),
                              int(s["balanced"][i]), entry["fits"][i], entry["unsolved"][i]])
    io.write_csv_atomic(out / "seeds.csv", ["task", "controller", "seed", "failures",
                                            "balanced", "fits", "unsolved"], seed_rows)
    io.write_json_atomic(out / "learners.json",
                         {f"{e['task']}, {e['controller']}": e["config"].to_dict()
                          for e in results["runs"]})
    plot_ecdf(results, out / "ecdf.png")
    io.write_text_atomic(out / "report.md", report(results))
    return out
