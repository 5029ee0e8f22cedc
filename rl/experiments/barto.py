"""ASE/ACE beside SVIC on Barto et al.'s own task: failures before balance, same seeds.

Barto, Sutton & Anderson (1983) balanced the pole on a ±2.4 m track (failure at
|θ| ≥ 12° or |x| ≥ 2.4 m) with two actions, ±10 N, and Sutton & Anderson's
reference program calls a trial of 100,000 steps (2000 s) balanced; it needed 79
failures. The chapter reports SVIC alone, on an unbounded track without x in the
state. Here every learner runs on that task on the same seeds (and, through
`rl.svic.seed_streams`, the same initial angles): ASE/ACE with pole.c's constants
(`rl.ase_ace`), SVIC over (θ, θ̇, ẋ) and SVIC over (θ, θ̇, ẋ, x), each judged by
the reference program's criterion (failures before a learning trial lasts 100,000
steps) with the chapter's 600 s (30,000 steps) beside it, on MuJoCo's RK4 and,
on request, on the 1983 explicit Euler integration (`integrators`).

SVIC is judged on its learning trial too, so it explores only through its CMACs'
optimistic start (ξ = 1); its settings were chosen on seeds 2000-2015, never the
reported 0-63 (`SVIC_SETTINGS`). Over (θ, θ̇, ẋ, x) it runs the tuned preset "barto"
(`rl.svic.presets`) instead where that exists (`tuned_svic`): greedy SARSA(λ) over
two offset partitions of pole.c's boxes (θ̇ in 5 regions) with the mirror fold. Beside
them runs the model-using learner, "model + LQR" (`rl.model_control`,
`controller="lqr"`): per-action affine least-squares fits of each seed's own
transitions, controlled by LQR.

    results = run(BartoConfig(seeds=4, max_trials=10))
    write(results, "out/barto")      # trials.csv, seeds.csv, ecdf.png, curve.png, report.md
"""

import contextlib
import dataclasses
import math
import pathlib
import time
import typing
import warnings

import numpy as np

from rl.ase_ace import ASEACE, ASEACEConfig, failures_before
from rl.common import io
from rl.common.seeds import SeedRange
from rl.common.stats import censored_quantiles
from rl.experiments import common, model_control, summary
from rl.model_control import ModelControl
from rl.runners.pool import spawn_pool
from rl.svic import SVIC, SVICConfig, presets
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import INTEGRATORS
from tasks.checks import check_count

REFERENCE_FAILURES = 79     # pole.c's run: 79 failures before 100,000 steps
BIN = 5                     # Barto et al.'s Figure 4 averages bins of 5 trials

_BARTO_TASK = {"track_limit": logic.BARTO_TRACK_LIMIT, "force": logic.BARTO_FORCE,
               "num_actions": 2, "time_limit": logic.BARTO_TIME_LIMIT}
_THETA = math.radians(logic.FAILURE_ANGLE_DEGREES)
# SVIC on Barto's task: the learning trial is judged, as ASE/ACE's (no greedy trials), so
# ξ = 1 and the CMACs' optimistic start explores; the cart position in the state (the
# second entry), collision-free storage (one element per region), ẋ in ±1.5 m/s, Q(λ = 0.8)
# and β = 0.2, chosen by hand on seeds 2000-2015 (100 trials, RK4; docs/results/notes.md).
_SVIC = {**_BARTO_TASK, "greedy_trials": False, "greedy_probability": 1.0, "trace": 0.8,
         "learning_rate": 0.2, "collision_free": True, "lower": (-_THETA, -2.0, -1.5),
         "upper": (_THETA, 2.0, 1.5)}
SVIC_SETTINGS = {
    "SVIC (θ, θ̇, ẋ)": _SVIC,
    "SVIC (θ, θ̇, ẋ, x)": {**_SVIC, "include_cart_position": True, "resolution": (3, 3, 3, 3)},
}
SVIC_PRESET = "barto"       # SVIC over (θ, θ̇, ẋ, x) takes this preset's settings where it exists
MODEL_LQR = "model + LQR"   # `rl.model_control`'s LQR on per-action affine fits
LEARNERS = ("ASE/ACE", *SVIC_SETTINGS, MODEL_LQR)
LEARNER_KEYS = dict(zip(("ase_ace", "svic", "svic_x", "lqr"), LEARNERS))   # for the command line


def tuned_svic():
    """Whether SVIC over (θ, θ̇, ẋ, x) runs the tuned preset `SVIC_PRESET` (it exists in
    `rl.svic.presets`) rather than the hand-chosen `SVIC_SETTINGS`."""
    return SVIC_PRESET in presets.presets()


@dataclasses.dataclass(frozen=True)
class BartoConfig(SeedRange):
    """The comparison.

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1.
      max_trials: the trial budget per seed and learner (pole.c's 100).
      integrators: comma-separated, "rk4" (MuJoCo's, the lab's) and/or "euler"
        (the 1983 explicit Euler); every learner runs on each.
      learners: comma-separated keys of LEARNER_KEYS to run ("" for all).
      workers: processes running learners side by side (results do not depend on it).
    """

    seeds: int = 64
    first_seed: int = 0
    max_trials: int = 100
    integrators: str = "rk4"
    learners: str = ""
    workers: int = 2

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        check_count("max_trials", self.max_trials)
        check_count("workers", self.workers)
        self.integrator_list            # validates integrators
        self.learner_list               # validates learners

    @property
    def learner_list(self):
        """The names (LEARNERS) of the learners to run, in LEARNERS' order."""
        keys = common.name_list(self.learners, "learners", LEARNER_KEYS)
        return [name for key, name in LEARNER_KEYS.items() if not keys or key in keys]

    @property
    def integrator_list(self):
        """The integrators to run (of `tasks.cartpole_batch.INTEGRATORS`), in order."""
        return common.name_list(self.integrators, "integrators", INTEGRATORS, at_least_one=True)

    def learner_config(self, learner, integrator):
        """The `ASEACEConfig`, `SVICConfig` or `ModelControlConfig` of `learner` (one of
        LEARNERS). SVIC over (θ, θ̇, ẋ, x) is the preset `SVIC_PRESET` where it exists
        (`tuned_svic`), on Barto's task and judged by its learning trial whatever the
        preset says; the model's LQR is `rl.experiments.model_control`'s on Barto's task."""
        if learner == "ASE/ACE":
            return ASEACEConfig(max_trials=self.max_trials, integrator=integrator)
        if learner == MODEL_LQR:
            return model_control.ModelControlExperimentConfig(
                max_trials=self.max_trials, tasks="barto", controllers="lqr",
                integrator=integrator).learner_config("barto", "lqr")
        if learner == LEARNERS[2] and tuned_svic():
            return SVICConfig.preset(SVIC_PRESET, **_BARTO_TASK, greedy_trials=False,
                                     max_trials=self.max_trials, integrator=integrator)
        return SVICConfig(**SVIC_SETTINGS[learner], max_trials=self.max_trials,
                          integrator=integrator)

    def jobs(self):
        """(learner, integrator, config) of every run."""
        return [(learner, integrator, self.learner_config(learner, integrator))
                for integrator in self.integrator_list for learner in self.learner_list]


class Trial(typing.NamedTuple):
    """One trial of one seed, as both learners record it."""

    seed: int
    trial: int
    steps: int
    failed: bool


_AGENTS = {"ASE/ACE": ASEACE, MODEL_LQR: ModelControl}


def _train(job):
    """Runs one learner on `seeds`; returns (learner, integrator, [Trial], wall seconds,
    CPU seconds of the process that ran it)."""
    learner, integrator, config, seeds = job
    start, cpu = time.perf_counter(), time.process_time()
    agent = _AGENTS.get(learner, SVIC)(config, seeds)
    for _ in agent.train():
        pass
    trials = [Trial(r.seed, r.trial, r.steps, r.failed) for r in agent.records]
    return (learner, integrator, trials, time.perf_counter() - start,
            time.process_time() - cpu)


def stats(trials, seeds, steps):
    """Failures before a trial of `steps` steps: per-seed counts, balanced flags,
    censored quartiles (an unbalanced seed beyond any budget), the most (inf unless
    every seed balanced) and share balanced."""
    pairs = [failures_before(trials, seed, steps) for seed in seeds]
    count = np.array([p[0] for p in pairs], dtype=float)
    balanced = np.array([p[1] is not None for p in pairs])
    q1, median, q3 = censored_quantiles(count, balanced)
    return {"failures": count, "balanced": balanced, "q1": q1, "median": median, "q3": q3,
            "max": float(count.max()) if balanced.all() else math.inf,
            "share": float(balanced.mean())}


def steps_until_failure(trials, seeds, max_trials, balance_steps):
    """Steps of each seed's trials, (seeds, max_trials): a seed that balanced holds
    `balance_steps` after (it stopped); one that ran out of trials is NaN after."""
    out = np.full((len(seeds), max_trials), np.nan)
    index = {seed: i for i, seed in enumerate(seeds)}
    for seed, number, steps, failed in trials:
        out[index[seed], number - 1] = steps
        if steps >= balance_steps:
            out[index[seed], number:] = balance_steps
    return out


def run(config, progress=None):
    """Runs every learner on every integration over the seeds; returns a dict of results.

    Args:
      config: a `BartoConfig`.
      progress: None, or a callable called once per finished run.
    """
    seeds = config.seed_list
    jobs = [(*job, seeds) for job in config.jobs()]
    with contextlib.ExitStack() as stack:
        if config.workers == 1 or len(jobs) == 1:
            outcomes = map(_train, jobs)
        else:
            outcomes = stack.enter_context(spawn_pool(min(config.workers, len(jobs)))).map(
                _train, jobs)
        runs = []
        for (learner, integrator, trials, seconds, cpu), job in zip(outcomes, jobs):
            steps = sum(t[2] for t in trials)
            runs.append({
                "learner": learner, "integrator": integrator, "config": job[2],
                "trials": trials, "wall_s": seconds, "cpu_s": cpu, "steps": steps,
                "balance": stats(trials, seeds, logic.BARTO_BALANCE_STEPS),
                "chapter": stats(trials, seeds, logic.CHAPTER_BALANCE_STEPS),
                "curve": steps_until_failure(trials, seeds, config.max_trials,
                                             logic.BARTO_BALANCE_STEPS)})
            if progress is not None:
                progress(runs[-1])
    return {"config": config, "seeds": seeds, "runs": runs}


def run_seeds(config, seeds):
    """ASE/ACE with `config` on `seeds` as one sweep job or tuning trial, as
    `common.run_seeds` does SVIC's: a dict per seed, in order,
    of `ASEACE.summary`'s row, its failures before balance under each judgement (None
    if it never balanced) and its trial records."""
    if not isinstance(config, ASEACEConfig):
        raise TypeError(f"config must be an ASEACEConfig, got {type(config).__name__}")
    learner = ASEACE(config, seeds)
    records = learner.run()
    out = []
    for row in learner.summary():
        row["learning_failures_to_balance"] = (
            row["failures"] if row["balanced_trial"] is not None else None)
        row["chapter_failures_to_balance"] = (
            row["chapter_failures"] if row["chapter_balanced_trial"] is not None else None)
        row["records"] = [r.as_dict() for r in records if r.seed == row["seed"]]
        out.append(row)
    return out


# -- the report -----------------------------------------------------------------------


def _verdict(runs, integrator):
    """Which learner needs the fewest failures by the median (100,000 steps)."""
    own = [r for r in runs if r["integrator"] == integrator]
    ranked = sorted(own, key=lambda r: (r["balance"]["median"], -r["balance"]["share"]))
    best, rest = ranked[0], ranked[1:]
    parts = []
    for other in rest:
        b, o = best["balance"], other["balance"]
        if math.isinf(o["median"]) and math.isinf(b["median"]):
            parts.append(f"neither it nor {other['learner']} balances half the seeds")
        elif math.isinf(o["median"]):
            parts.append(f"{other['learner']} balances fewer than half the seeds "
                         f"({o['share']:.0%} against {b['share']:.0%})")
        else:
            parts.append(f"{other['learner']} needs a median of {common.fmt(o['median'])} "
                         f"against {common.fmt(b['median'])} ({o['share']:.0%} against "
                         f"{b['share']:.0%} balanced)")
    if math.isinf(best["balance"]["median"]):
        return (f"On {integrator}, no learner balances half the seeds within the budget; "
                f"{best['learner']} balances the most ({best['balance']['share']:.0%}).")
    return (f"On {integrator}, **{best['learner']} wins**: a median of "
            f"{common.fmt(best['balance']['median'])} failures before 100,000 steps; "
            + "; ".join(parts) + ".")


def report(results):
    """The markdown section: the table, the ECDF, the learning curves, the verdict."""
    config = results["config"]
    lines = []
    for entry in results["runs"]:
        b, c = entry["balance"], entry["chapter"]
        rate = entry["steps"] / entry["wall_s"] if entry["wall_s"] else math.nan
        lines.append(
            f"| {entry['learner']} | {entry['integrator']} | {b['share']:.0%} "
            f"| {common.fmt(b['q1'])} | {common.fmt(b['median'])} | {common.fmt(b['q3'])} "
            f"| {common.fmt(b['max'])} "
            f"| {c['share']:.0%} | {common.fmt(c['q1'])} | {common.fmt(c['median'])} "
            f"| {common.fmt(c['q3'])} | {entry['cpu_s']:.0f} | {entry['wall_s']:.0f} "
            f"| {rate:.3g} |")
    verdicts = "\n".join(f"- {_verdict(results['runs'], i)}" for i in config.integrator_list)
    svic = SVICConfig(**SVIC_SETTINGS[LEARNERS[1]])
    budget_note = ("" if config.max_trials >= 100 else
                   " (below pole.c's 100, to keep the reproduction within its time; "
                   "`scripts/barto.py` runs 100)")
    integration = ""
    learners = learner_notes(config)
    if len(config.integrator_list) > 1:
        integration = "\n" + integration_note(results) + "\n"
    return f"""## ASE/ACE beside SVIC on Barto's task (±2.4 m, ±10 N, 100,000 steps)

`scripts/barto.py`: Barto, Sutton & Anderson's (1983) task — failure at |θ| ≥ 12° or
|x| ≥ 2.4 m, two actions ±10 N every 0.02 s, failure-only reinforcement — and Sutton &
Anderson's criterion, a trial of 100,000 steps (2000 s), with the chapter's 600 s (30,000
steps) beside it. Seeds {config.first_seed}–{config.first_seed + config.seeds - 1}, the same for
every learner (and the same initial angles, θ uniform in ±0.1°), at most {config.max_trials}
trials each{budget_note}; a seed stops when it balances. ASE/ACE: 162 boxes, pole.c's α = 1000, β = 0.5,
γ = 0.95, λw = 0.9, λv = 0.8 (the reference run needed {REFERENCE_FAILURES} failures). SVIC:
one CMAC per push, {svic.num_partitions} partitions of 3 regions per input over
θ in ±12°, θ̇ in ±{svic.upper[1]:g} rad/s, ẋ in ±{svic.upper[2]:g} m/s (and x in ±2.4 m), one
storage element per region (collision-free), β = {svic.learning_rate}, γ = {svic.discount},
Watkins' Q(λ = {svic.trace}), judged on its learning trial (no greedy trials) and so with
ξ = {svic.greedy_probability:g}: it explores only through the CMACs' optimistic start at 0 —
settings chosen on seeds 2000–2015 (the choice: docs/results/notes.md); over
(θ, θ̇, ẋ), the chapter's state, and over (θ, θ̇, ẋ, x).{learners} Quartiles are order
statistics over all seeds, an unbalanced seed counting as beyond the budget (—); "most" is
the largest count (— unless every seed balanced). The last three columns: the run's CPU
seconds (its process's), its wall seconds and its simulated steps per second (all seeds
together, measured in this run{", runs side by side" if config.workers > 1 else ""}).

| learner | integration | balanced (100,000) | Q1 | median failures | Q3 | most | balanced (600 s) | Q1 | median | Q3 | CPU s | s | steps/s |
|---|---|---|---|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(lines)}

{verdicts}
{integration}
![ECDF of failures before balance](ecdf.png)

Learning curves in the format of Barto et al.'s Figure 4 (time until failure against trial,
averaged over runs), here in steps, the mean over seeds in bins of {BIN} trials, log scale: a
seed that balanced holds 100,000 steps after, a seed out of trials drops out. The published
curve itself is not drawn beside ours: its data are not in this lab (neither the figure's
points nor a table of them), and redrawing it from memory would be a guess; what is compared
with the 1983 work is the reference program's one run, {REFERENCE_FAILURES} failures, in the
ECDF above.

![learning curves](curve.png)
"""


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): per integration, ASE/ACE's
    failures before 100,000 steps against pole.c's 79, then each other learner's against
    ASE/ACE's on the same seeds."""
    config, rows = results["config"], []
    seeds = len(results["seeds"])
    for integrator in config.integrator_list:
        own = [r for r in results["runs"] if r["integrator"] == integrator]
        anchor = next((r for r in own if r["learner"] == "ASE/ACE"), None)
        for entry in own:
            b = entry["balance"]
            spread = summary.quartiles(b["q1"], b["q3"], b["share"])
            if entry is anchor:
                rows.append(summary.row(
                    f"Barto's task ({integrator}): ASE/ACE's failures before 100,000 steps",
                    f"{REFERENCE_FAILURES} (Sutton & Anderson's pole.c, one run)",
                    common.fmt(b["median"]), spread, seeds, config.max_trials,
                    common.claim_verdict((b["q1"], b["median"], b["q3"]),
                                         REFERENCE_FAILURES)))
                continue
            reference, verdict = "—", "no ASE/ACE run to compare with"
            if anchor is not None:
                a = anchor["balance"]
                reference = (f"ASE/ACE on the same seeds: {common.fmt(a['median'])} "
                             f"({a['share']:.0%} balanced)")
                verdict = _against(b, a)
            rows.append(summary.row(
                f"Barto's task ({integrator}): {entry['learner']}'s failures before "
                "100,000 steps", reference, common.fmt(b["median"]), spread, seeds,
                config.max_trials, verdict))
    return rows


def _against(ours, anchor):
    """Fewer or more failures than ASE/ACE by the median (a median beyond the budget
    ranks by the share balanced)."""
    key = lambda s: (s["median"], -s["share"])  # noqa: E731
    if key(ours) == key(anchor):
        return "as ASE/ACE"
    return "fewer failures than ASE/ACE" if key(ours) < key(anchor) else \
        "more failures than ASE/ACE"


def learner_notes(config):
    """What the report says of the tuned SVIC and the model's LQR, where they run."""
    notes = []
    if LEARNERS[2] in config.learner_list:
        if tuned_svic():
            preset = presets.preset(SVIC_PRESET)
            provenance = preset.provenance
            changed = ", ".join(f"{k} {common.setting(v)}"
                                for k, v in sorted(preset.settings.items())
                                if k not in _BARTO_TASK and k != "max_trials")
            notes.append(
                f" SVIC over (θ, θ̇, ẋ, x) runs the tuned preset `{SVIC_PRESET}` "
                f"({preset.description.rstrip('.')};"
                f" study `{provenance['study']}`, {provenance['trials']} trials, tuning and "
                f"selection seeds {preset.tuning_seeds()}, {provenance['date'][:10]}): "
                f"{changed}.")
        else:
            notes.append(f" SVIC over (θ, θ̇, ẋ, x) runs the hand-chosen settings above, as "
                         f"no tuned preset `{SVIC_PRESET}` is in `rl/svic/presets/` yet.")
    if MODEL_LQR in config.learner_list:
        lqr = config.learner_config(MODEL_LQR, config.integrator_list[0])
        notes.append(
            f" {MODEL_LQR}: `rl.model_control` with `controller=\"lqr\"` — each seed fits per "
            f"push an affine model x' ≈ x + [x, 1]·W_k of its own transitions over "
            f"(θ, θ̇, ẋ, x), pushes at random until each push has "
            f"{lqr.warmup_transitions} transitions, then takes the push nearest the LQR "
            f"force of the fitted linear model, refitting every {lqr.refit_interval} steps "
            f"and after each trial (settings chosen on seeds 2000–2015; "
            f"`scripts/model_control.py` has the other tasks and the lookahead).")
    return "".join(notes)


def integration_note(results):
    """How much RK4 against the 1983 explicit Euler changes each learner's numbers."""
    by = {(r["learner"], r["integrator"]): r for r in results["runs"]}
    lines = []
    for learner in LEARNERS:
        rk4, euler = by.get((learner, "rk4")), by.get((learner, "euler"))
        if rk4 is None or euler is None:
            continue
        same = int(np.sum(rk4["balance"]["balanced"] & euler["balance"]["balanced"]))
        lines.append(
            f"- {learner}: median {common.fmt(rk4['balance']['median'])} failures on RK4, "
            f"{common.fmt(euler['balance']['median'])} on Euler; balanced "
            f"{rk4['balance']['share']:.0%} and {euler['balance']['share']:.0%} "
            f"({same} seeds balanced on both).")
    return "How much the integration matters (same seeds, same settings):\n\n" + "\n".join(lines)


# -- the figures ----------------------------------------------------------------------


def plot_ecdf(results, path):
    """The ECDF of failures before 100,000 steps, each learner and integration."""
    plt = common.pyplot()
    figure, ax = plt.subplots(figsize=(6.5, 4))
    for i, entry in enumerate(results["runs"]):
        b = entry["balance"]
        values = np.sort(b["failures"][b["balanced"]])
        share = np.arange(1, values.size + 1) / len(results["seeds"])
        color = f"C{LEARNERS.index(entry['learner'])}"
        ax.step(np.concatenate([[0], values]), np.concatenate([[0], share]),
                "-" if entry["integrator"] == "rk4" else "--", where="post", color=color,
                label=f"{entry['learner']}, {entry['integrator']} ({b['share']:.0%})")
    ax.axvline(REFERENCE_FAILURES, color="k", lw=1, ls=":", label="pole.c's run: 79")
    ax.set_xlabel("failures before a trial of 100,000 steps")
    ax.set_ylabel("share of seeds balanced")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7)
    common.save_figure(figure, path)


def plot_curves(results, path):
    """Mean steps until failure per bin of BIN trials against trial (Figure 4's format)."""
    plt = common.pyplot()
    figure, ax = plt.subplots(figsize=(6.5, 4))
    for entry in results["runs"]:
        curve = entry["curve"]
        bins = curve.shape[1] // BIN
        if bins == 0:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            means = np.nanmean(curve[:, :bins * BIN].reshape(len(curve), bins, BIN), axis=(0, 2))
        centres = BIN * np.arange(bins) + (BIN + 1) / 2
        ax.plot(centres, means, "-" if entry["integrator"] == "rk4" else "--",
                color=f"C{LEARNERS.index(entry['learner'])}", marker="o", ms=3,
                label=f"{entry['learner']}, {entry['integrator']}")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"steps until failure (mean over seeds, bins of {BIN})")
    if ax.lines:
        ax.legend(fontsize=7)
    common.save_figure(figure, path)


def write(results, out):
    """Writes trials.csv, seeds.csv, learners.json, the figures, summary.json and report.md
    into `out`."""
    out = pathlib.Path(out)
    rows = [[e["learner"], e["integrator"], *t[:3], int(t[3])]
            for e in results["runs"] for t in e["trials"]]
    io.write_csv_atomic(out / "trials.csv",
                        ["learner", "integrator", "seed", "trial", "steps", "failed"], rows)
    seed_rows = []
    for e in results["runs"]:
        for i, seed in enumerate(results["seeds"]):
            seed_rows.append([e["learner"], e["integrator"], seed,
                              int(e["balance"]["failures"][i]), int(e["balance"]["balanced"][i]),
                              int(e["chapter"]["failures"][i]), int(e["chapter"]["balanced"][i])])
    io.write_csv_atomic(out / "seeds.csv", ["learner", "integrator", "seed", "failures",
                                            "balanced", "chapter_failures", "chapter_balanced"],
                        seed_rows)
    io.write_json_atomic(out / "learners.json",
                         {f"{e['learner']}, {e['integrator']}": e["config"].to_dict()
                          for e in results["runs"]})
    plot_ecdf(results, out / "ecdf.png")
    plot_curves(results, out / "curve.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
