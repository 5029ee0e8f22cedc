"""The summary of a sweep (`rl.runners.sweep`): for every job and for every value of each swept
setting, the median and quartiles over seeds of the experiment's metrics, and the
failed jobs with their errors.

A seed that never reached a metric (None: an SVIC seed that never balanced, an SVI
run never stable) counts as beyond every value, so quartiles are order statistics
that read "—" where fewer seeds than that reached it (`rl.common.stats.censored_quantiles`).
A setting's row pools the seeds of every job with that value.

    summary = summarize(sweep, rl.runners.sweep.load(out, sweep))
    write(summary, out)     # summary.md, summary.csv, sweep_<setting>.png
"""

import pathlib

import numpy as np

from rl.common import io
from rl.common.stats import censored_quantiles
from rl.experiments import common
from rl.runners.sweep import value_label


def _stats(values):
    """(Q1, median, Q3, share reached, seeds) of per-seed values, None as not reached."""
    reached = np.array([v is not None for v in values])
    count = np.array([np.inf if v is None else v for v in values], dtype=float)
    return (*censored_quantiles(count, reached), float(reached.mean()), len(values))


def summarize(sweep, records):
    """The summary of `records` (`rl.runners.sweep.load`) of `sweep`: a dict of per-job and
    per-setting statistics, the failed jobs and the jobs not yet run."""
    metrics = sweep.experiment.metrics
    by_key = {r["key"]: r for r in records}
    jobs, missing = [], []
    for job in sweep.jobs():
        record = by_key.get(job.key)
        if record is None:
            missing.append(job.name)
            continue
        ok = record["status"] == "ok"
        jobs.append({"name": job.name, "params": job.params, "status": record["status"],
                     "error": record["error"], "wall_s": record["wall_s"],
                     "values": {m: [seed[m] for seed in record["results"]] if ok else []
                                for m in metrics}})
    done = [j for j in jobs if j["status"] == "ok"]
    for job in done:
        job["stats"] = {m: _stats(job["values"][m]) for m in metrics}
    parameters = {}
    for parameter in sweep.parameters:
        groups = {}
        for job in done:
            groups.setdefault(value_label(job["params"][parameter]), []).append(job)
        parameters[parameter] = [
            {"value": value, "jobs": len(group),
             "stats": {m: _stats([v for j in group for v in j["values"][m]]) for m in metrics}}
            for value, group in groups.items()]
    return {"sweep": sweep, "metrics": metrics, "jobs": jobs, "parameters": parameters,
            "failed": [j for j in jobs if j["status"] != "ok"], "missing": missing}


def _cells(stats):
    q1, median, q3, reached, _ = stats
    if np.isinf(q1):
        return f"— | {reached:.0%}"
    return f"{common.fmt(median)} ({common.fmt(q1)}–{common.fmt(q3)}) | {reached:.0%}"


def _table(first, rows, metrics):
    head = " | ".join(f"{m}: median (quartiles) | reached" for m in metrics)
    lines = [f"| {first} | seeds | {head} |", "|---|---|" + "---|---|" * len(metrics)]
    for label, stats in rows:
        seeds = next(iter(stats.values()))[4]
        lines.append(f"| {label} | {seeds} | "
                     + " | ".join(_cells(stats[m]) for m in metrics) + " |")
    return "\n".join(lines)


def report(summary):
    """The markdown section: the jobs, a table and a plot per swept setting, failures."""
    sweep, metrics = summary["sweep"], summary["metrics"]
    parts = [f"## Sweep: {sweep.experiment.name}, {len(sweep.jobs())} configurations × "
             f"{len(sweep.seeds)} seeds", "",
             "Metrics (per seed; \"reached\" is the share of seeds with a value, — is "
             "beyond what was reached): "
             + "; ".join(f"`{m}`, {text}" for m, text in metrics.items()) + "."]
    if len(summary["parameters"]) != 1:     # with one swept setting its table is this one
        parts += ["", _table("job", [(j["name"], j["stats"]) for j in summary["jobs"]
                                     if j["status"] == "ok"], metrics)]
    for parameter, rows in summary["parameters"].items():
        parts += ["", f"### By {parameter} (seeds of every job with the value pooled)", "",
                  _table(parameter, [(r["value"], r["stats"]) for r in rows], metrics), "",
                  f"![{parameter}](sweep_{parameter}.png)"]
    parts += ["", "### Failed jobs", ""]
    parts += ([f"- {j['name']}: `{j['error']}` (traceback in results.jsonl)"
               for j in summary["failed"]] or ["- none."])
    if summary["missing"]:
        parts += ["", f"Not run yet: {', '.join(summary['missing'])}."]
    return "\n".join(parts) + "\n"


def plot(summary, parameter, path):
    """Median and quartiles of each metric against the values of `parameter`."""
    plt = common.pyplot()
    rows, metrics = summary["parameters"][parameter], summary["metrics"]
    figure, axes = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics),
                                                          0.3 * len(rows) + 1.6),
                                squeeze=False)
    y = np.arange(len(rows))
    for ax, metric in zip(axes[0], metrics):
        q1, median, q3 = (np.array([r["stats"][metric][i] for r in rows]) for i in range(3))
        shown = np.isfinite(median)    # then Q1 is too; an infinite Q3 is drawn at the median
        q1, median, q3 = q1[shown], median[shown], np.where(np.isfinite(q3), q3, median)[shown]
        ax.errorbar(median, y[shown], xerr=[median - q1, q3 - median], fmt="o", ms=4, capsize=2)
        ax.set_yticks(y, [r["value"] for r in rows], fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(metric)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(parameter)
    figure.suptitle(f"{summary['sweep'].experiment.name}: median and quartiles over seeds",
                    fontsize=9)
    common.save_figure(figure, path)


def write(summary, out):
    """Writes summary.md, summary.csv (one row per job) and a plot per swept setting
    into `out`; returns `out`."""
    out = pathlib.Path(out)
    metrics = summary["metrics"]
    header = ["job", "status", "wall_s"] + [f"{m}_{s}" for m in metrics
                                            for s in ("q1", "median", "q3", "reached")]
    rows = [[j["name"], j["status"], "" if j["wall_s"] is None else round(j["wall_s"], 3)]
            + [v for m in metrics for v in (j["stats"][m][:4] if "stats" in j else [""] * 4)]
            for j in summary["jobs"]]
    io.write_csv_atomic(out / "summary.csv", header, rows)
    for parameter, values in summary["parameters"].items():
        if values:
            plot(summary, parameter, out / f"sweep_{parameter}.png")
    io.write_text_atomic(out / "summary.md", report(summary))
    return out
