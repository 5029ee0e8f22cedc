"""A training run of SVIC in a run directory: rows as they happen, checkpoints, resume,
the trained greedy policies and their evaluation.

    run_dir/config.json        the SVICConfig and the seeds
    run_dir/trials.csv         one row per trial and seed, appended and flushed as it ends
    run_dir/checkpoint.json    the learner's checkpoint (with its .npz), every N ticks
    run_dir/policies.json      the greedy policies: CMAC weights per seed (with its .npz)
    run_dir/training.png       time-til-failure against trial, Figure 1-4 style

A killed run resumes from its checkpoint: trials.csv is cut back to the rows the
checkpoint holds (the learner writes rows before it saves, so none are lost) and the
run goes on from there, so the final file equals an uninterrupted run's.
"""

import csv
import json
import os
import pathlib

import numpy as np

import tasks
from rl import io
from rl.experiments import common
from rl.policies import CHECKPOINT, POLICIES, load_policies, save_policies  # noqa: F401
from rl.svic import SVIC, SVICConfig, TrialRecord
from tasks.cartpole_logic import CONTROL_TIMESTEP

TRIALS = "trials.csv"


class TrialLog:
    """trials.csv, appended one flushed row per record; `resume` cuts it back to the
    first `count` rows."""

    def __init__(self, path, resume_count=None):
        self.path = pathlib.Path(path)
        if resume_count is None:
            self._file = open(self.path, "w", newline="")
            self._writer = csv.writer(self._file, lineterminator="\n")
            self._writer.writerow(TrialRecord._fields)
        else:
            self._truncate(resume_count)
            self._file = open(self.path, "a", newline="")
            self._writer = csv.writer(self._file, lineterminator="\n")
        self._file.flush()

    def _truncate(self, count):
        """Keeps the header and the first `count` complete rows."""
        with open(self.path, "rb") as f:
            lines = f.read().split(b"\n")
        complete = lines[:-1]            # the part after the last newline is incomplete
        if len(complete) < count + 1:
            raise ValueError(f"{self.path} holds {len(complete) - 1} rows, fewer than the "
                             f"checkpoint's {count} records")
        io.write_text_atomic(self.path, b"\n".join(complete[:count + 1]).decode() + "\n")

    def write(self, record):
        _, rows = common.record_rows([record])
        self._writer.writerow(rows[0])
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self):
        self._file.close()


def read_trials(path):
    """trials.csv back as `TrialRecord`s."""
    kinds = {name: type(value) for name, value in
             zip(TrialRecord._fields, TrialRecord(0, 0, 0, False, False, 0.0, 0.0, 0, False,
                                                  0.0, 0.0, 0))}
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            values = {}
            for name, kind in kinds.items():
                text = row[name]
                values[name] = (bool(int(text)) if kind is bool else
                                (float(text) if text else float("nan")) if kind is float
                                else int(text))
            out.append(TrialRecord(**values))
    return out


def start(run_dir, config, seeds, nthread=1):
    """A new run in `run_dir` (which must hold no checkpoint): writes config.json and
    the header of trials.csv; returns (learner, log)."""
    run_dir = pathlib.Path(run_dir)
    if (run_dir / f"{CHECKPOINT}.json").exists():
        raise ValueError(f"{run_dir} already holds a run; resume it with --resume {run_dir}")
    learner = SVIC(config, seeds, nthread=nthread)
    run_dir.mkdir(parents=True, exist_ok=True)
    io.write_json_atomic(run_dir / "config.json", {"svic": config.to_dict(),
                                                   "seeds": list(learner.seeds)})
    return learner, TrialLog(run_dir / TRIALS)


def resume(run_dir, nthread=1):
    """The run in `run_dir` from its checkpoint; trials.csv cut back to match.
    Returns (learner, log)."""
    run_dir = pathlib.Path(run_dir)
    saved = _read_config(run_dir)
    checkpoint = run_dir / f"{CHECKPOINT}.json"
    if not checkpoint.exists():
        raise ValueError(f"{run_dir} holds no checkpoint to resume ({checkpoint} is missing)")
    learner = SVIC.load(checkpoint, config=saved["svic"], seeds=saved["seeds"],
                        nthread=nthread)
    return learner, TrialLog(run_dir / TRIALS, resume_count=len(learner.records))


def _read_config(run_dir):
    path = pathlib.Path(run_dir) / "config.json"
    try:
        data = json.loads(path.read_text())
        return {"svic": SVICConfig.from_dict(data["svic"]), "seeds": list(data["seeds"])}
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path} is not a training run's config: {error}") from None


def train(run_dir, learner, log, checkpoint_every=1000, progress=None, on_tick=None):
    """Trains to the end, a row per record, checkpoints every `checkpoint_every`
    ticks (`on_tick(learner)` after each, e.g. an `rl.watching.SeedStream`); then
    saves the policies and the plot. Returns the learner."""
    run_dir = pathlib.Path(run_dir)
    try:
        for record in learner.train(checkpoint=run_dir / CHECKPOINT,
                                    checkpoint_every=checkpoint_every, on_tick=on_tick):
            log.write(record)
            if progress is not None:
                progress(record)
    finally:
        log.close()
    save_policies(run_dir / POLICIES, learner)
    plot(learner.records, learner.seeds, learner.config, run_dir / "training.png")
    return learner


def evaluate(policies, config, episodes=1, time_limit=None, first_seed=10_000):
    """Runs each policy for `episodes` trials on `tasks.load("cartpole", config.task)`
    (environment seeds first_seed + episode, apart from training's); returns rows of
    (seed, episode, steps, seconds, balanced: it lasted the time limit)."""
    task_kwargs = config.task_kwargs()
    if time_limit is not None:
        task_kwargs["time_limit"] = time_limit
    rows = []
    for seed, policy in policies.items():
        for episode in range(episodes):
            env = tasks.load("cartpole", config.task,
                             {**task_kwargs, "random": first_seed + episode})
            timestep, steps = env.reset(), 0
            while not timestep.last():
                timestep = env.step(policy(timestep.observation))
                steps += 1
            limit = round(task_kwargs["time_limit"] / CONTROL_TIMESTEP)
            rows.append({"seed": seed, "episode": episode, "steps": steps,
                         "seconds": round(steps * CONTROL_TIMESTEP, 2),
                         "balanced": steps >= limit})
    return rows


def plot(records, seeds, config, path, individual=8):
    """Time-til-failure against trial of each seed (thin) and the median."""
    plt = common.pyplot()

    seeds = list(seeds)
    ttf = common.time_til_failure(records, seeds, config.max_trials, config.time_limit)
    trials = np.arange(1, ttf.shape[1] + 1)
    figure, ax = plt.subplots(figsize=(6, 4))
    for seed, row in zip(seeds[:individual], ttf):
        ax.plot(trials, row, lw=0.6, alpha=0.6, label=f"seed {seed}" if len(seeds) <= 8 else None)
    if len(seeds) > 1:
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ax.plot(trials, np.nanmedian(ttf, axis=0), color="k", lw=2, label="median")
    ax.axhline(config.time_limit, color="grey", ls=":", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("time-til-failure [s]")
    ax.legend(fontsize=7)
    common.save_figure(figure, path)
