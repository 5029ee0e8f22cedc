"""What a finished study (`rl.tune`) writes into its run directory: trials.csv (every
trial), best.json (the best settings as config fields, with their provenance and their
results on the report seeds), study.png (each trial's score against trial, and the
parameters' importances) and report.md."""

import math
import pathlib

from rl.common import io

TRIALS = "trials.csv"
BEST = "best.json"
FIGURE = "study.png"


def objective_name(quantile):
    """"median", or "0.9-quantile": the quantile a study at `quantile` scores."""
    return "median" if quantile == 0.5 else f"{quantile:g}-quantile"


def score_name(quantile):
    """"median + shortfall", ...: a trial's score (`rl.tune.shortfall_score`)."""
    return f"{objective_name(quantile)} + shortfall"


def _seed_text(seeds):
    """Seeds as "a–b" where they run consecutively, else listed."""
    seeds = list(seeds)
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def _count(value, budget):
    """A quantile of failures before balance; "—" where it is the budget (censored)."""
    return "—" if value >= budget else f"{value:g}"


def _measure(tuning):
    """What the study's judgement measures, in the experiment's words."""
    return tuning.experiment.metrics[tuning.experiment.judgements[tuning.judgement]]


def _shown(value):
    """A setting for a table: floats to 4 significant digits, the rest as they are."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def trial_rows(tuning, trials):
    """The trials as CSV rows: number, state, the score, the share balanced,
    each parameter (a tuple choice as its label), seconds, worker, why a combination
    was refused, start and end."""
    header = ["number", "state", "value", "balanced", *(p.name for p in tuning.params),
              "seconds", "worker", "refused", "started", "completed"]
    rows = []
    for t in trials:
        attrs = t.user_attrs
        rows.append([t.number, t.state.name, "" if t.value is None else t.value,
                     attrs.get("balanced", ""),
                     *(t.params.get(p.name, "") for p in tuning.params),
                     attrs.get("outcome", {}).get("seconds", ""), attrs.get("worker", ""),
                     attrs.get("refused", ""),
                     t.datetime_start.isoformat() if t.datetime_start else "",
                     t.datetime_complete.isoformat() if t.datetime_complete else ""])
    return header, rows


def write_trials(tuning, trials, out):
    """Writes trials.csv into `out`."""
    return io.write_csv_atomic(pathlib.Path(out) / TRIALS, *trial_rows(tuning, trials))


def plot(results, path):
    """The score of each complete trial and the best so far against trial
    number; beside it, the parameters' importances."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    complete = [t for t in results["trials"] if t.state.name == "COMPLETE"]
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8))
    numbers = [t.number for t in complete]
    values = [t.value for t in complete]
    left.plot(numbers, values, "o", ms=4, color="C0", label="trial")
    best = [min(values[:i + 1]) for i in range(len(values))]
    left.step(numbers, best, where="post", color="C1", label="best so far")
    tuning = results["tuning"]
    experiment = tuning.experiment
    budget = experiment.censored_at(experiment.config_type(**tuning.base), tuning.judgement)
    left.axhline(budget, color="k", lw=1, ls=":",
                 label=f"budget ({budget:g} {experiment.unit(tuning.judgement)})")
    left.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    left.set_xlabel("trial")
    left.set_ylabel(f"{score_name(tuning.quantile)}, {_measure(tuning)}", fontsize=8)
    left.legend(fontsize=8)
    importances = results["importances"]
    if importances:
        names = list(importances)[::-1]
        right.barh(names, [importances[n] for n in names], color="C2")
        right.set_xlabel("importance (Optuna's PED-ANOVA)")
    else:
        right.text(0.5, 0.5, "importances need at least two complete trials\n"
                   "with different values", ha="center", va="center", fontsize=9)
        right.set_axis_off()
    figure.tight_layout()
    io.write_figure_atomic(path, figure)
    plt.close(figure)


def markdown(results):
    """report.md: what was searched, the best settings, their results on the report
    seeds beside the base settings', the figure."""
    tuning, provenance = results["tuning"], results["provenance"]
    best, base = results["report"], results["base_report"]
    states = [t.state.name for t in results["trials"]]
    budget = best["budget"]
    rows = "\n".join(f"| `{p.name}` | {p.describe()} | {_shown(results['searched'][p.name])} |"
                     for p in tuning.params)
    fixed = ", ".join(f"`{k}` = {v}" for k, v in results["settings"].items()
                      if k not in results["searched"]) or "none"
    table = "\n".join(
        f"| {name} | {r['balanced']:.0%} | {_count(r['q1'], budget)} | "
        f"{_count(r['median'], budget)} | {_count(r['q3'], budget)} |"
        for name, r in (("best", best), ("base", base)))
    counts = (f"{states.count('COMPLETE')} complete trials ({states.count('PRUNED')} "
              f"combinations the config refused, {states.count('FAIL')} failed or interrupted"
              + (f", {states.count('RUNNING')} running or left by a killed process"
                 if "RUNNING" in states else "") + ")")
    title = f"Tuning {tuning.experiment.name}: {_measure(tuning)}, {tuning.judgement} judgement"
    unit = tuning.experiment.unit(tuning.judgement)
    score = objective_name(tuning.quantile)
    return f"""# {title}

Study `{tuning.study}` in `{provenance['storage']}`: Optuna {provenance['optuna']}'s
{provenance['sampler']}, {counts}, each on the tuning seeds {_seed_text(tuning.seeds)}.
A trial's score is the {score} of {_measure(tuning)} (the {tuning.judgement}
judgement), a seed that never balanced counting as its budget of {budget:g} {unit},
plus the budget times the share of seeds short of {tuning.quantile:g} balanced (a score
past the budget), minimised; among equal scores the larger share of seeds balanced wins.
Fixed settings: {fixed}.

| parameter | searched | best |
|---|---|---|
{rows}

Best: trial {provenance['best_trial']}, {score} {_count(provenance['tuning_score'], budget)} on
the tuning seeds ({provenance['tuning_balanced']:.0%} balanced).

On the report seeds {_seed_text(best['seeds'])}, never tuned on (— : beyond the budget):

| settings | balanced | Q1 | median [{unit}] | Q3 |
|---|---|---|---|---|
{table}

![the study]({FIGURE})

`{BEST}` holds the best settings as config fields with their provenance. The same command
with a larger `--trials` adds trials to the study; other processes given the same
`--storage` and `--study` add theirs to it.
"""


def write(results, out):
    """Writes trials.csv, best.json, study.png and report.md into `out`; returns it."""
    out = pathlib.Path(out)
    write_trials(results["tuning"], results["trials"], out)
    io.write_json_atomic(out / BEST, {
        "settings": results["settings"], "searched": results["searched"],
        "provenance": results["provenance"], "report": results["report"],
        "base_report": results["base_report"],
        "importances": {k: v for k, v in results["importances"].items() if math.isfinite(v)}})
    plot(results, out / FIGURE)
    io.write_text_atomic(out / "report.md", markdown(results))
    return out
