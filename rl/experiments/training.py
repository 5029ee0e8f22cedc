"""A training run of SVIC in a run directory: rows as they happen, checkpoints, resume,
the trained greedy policies, the policies kept at balance, and their evaluation.

    run_dir/config.json        the SVICConfig and the seeds
    run_dir/trials.csv         one row per trial and seed, appended and flushed as it ends
    run_dir/checkpoint.json    the learner's checkpoint (with its .npz), every N ticks
    run_dir/kept.json          each seed's greedy policy at its first balanced judgement
                               (with its .npz), rewritten as each is kept
    run_dir/policies.json      the final greedy policies: CMAC weights per seed (with its .npz)
    run_dir/training.png       time-til-failure against trial, Figure 1-4 style
    run_dir/evaluation.csv     `evaluate_run`: kept and final policies from unseen starts

Learning goes on after a seed balances (to max_trials, or to balance by every
judgement), and it can undo the controller; so as the records stream out of
`SVIC.train`, a seed's weights are kept the first time its record shows it balanced:
by (b), its greedy trial lasting the time limit, and by (a), its learning trial doing
so (`rl.svic.policy_files.KeptPolicies`). A record is yielded after the tick that ended its
trial, before any later tick: a seed in its greedy trial does not learn, so its
weights then are those its greedy trial ran with (and, for (a), those after its
learning trial's last update).

A killed run resumes from its checkpoint: trials.csv is cut back to the rows the
checkpoint holds (the learner writes rows before it saves, so none are lost), and
kept.json to the policies those rows show kept (each is saved before the checkpoint
that holds its record); the run goes on from there, so the final files equal an
uninterrupted run's.
"""

import csv
import json
import os
import pathlib

import numpy as np

import tasks
from rl.svic import evaluation
from rl.common import io
from rl.experiments import common
from rl.svic.policy_files import (CHECKPOINT, JUDGEMENT_FIELDS, KEPT, POLICIES, KeptPolicies,
                                  load_policy_set, save_policies)
from rl.svic import SVIC, SVICConfig, TrialRecord, cmac_weights
from tasks.cartpole_logic import CONTROL_TIMESTEP

TRIALS = "trials.csv"
EVALUATION = "evaluation.csv"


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
    """A new run in `run_dir` (which must hold no checkpoint): writes config.json, a
    kept.json that keeps none yet and the header of trials.csv; returns (learner, log)."""
    run_dir = pathlib.Path(run_dir)
    if (run_dir / f"{CHECKPOINT}.json").exists():
        raise ValueError(f"{run_dir} already holds a run; resume it with --resume {run_dir}")
    learner = SVIC(config, seeds, nthread=nthread)
    run_dir.mkdir(parents=True, exist_ok=True)
    io.write_json_atomic(run_dir / "config.json", {"svic": config.to_dict(),
                                                   "seeds": list(learner.seeds)})
    KeptPolicies(config, learner.seeds).save(run_dir / KEPT)
    return learner, TrialLog(run_dir / TRIALS)


def resume(run_dir, nthread=1):
    """The run in `run_dir` from its checkpoint; trials.csv and kept.json cut back to
    match (a run saved before kept.json existed gets one that keeps the seeds
    balancing from now on). Returns (learner, log)."""
    run_dir = pathlib.Path(run_dir)
    saved = _read_config(run_dir)
    checkpoint = run_dir / f"{CHECKPOINT}.json"
    if not checkpoint.exists():
        raise ValueError(f"{run_dir} holds no checkpoint to resume ({checkpoint} is missing)")
    learner = SVIC.load(checkpoint, config=saved["svic"], seeds=saved["seeds"],
                        nthread=nthread)
    kept = read_kept(run_dir, learner)
    kept.cut_back(learner.records)
    kept.save(run_dir / KEPT)
    return learner, TrialLog(run_dir / TRIALS, resume_count=len(learner.records))


def read_kept(run_dir, learner):
    """run_dir/kept.json, checked to be of `learner`'s config and seeds (a new, empty
    `KeptPolicies` where there is none)."""
    path = pathlib.Path(run_dir) / f"{KEPT}.json"
    if not path.exists():
        return KeptPolicies(learner.config, learner.seeds)
    kept = KeptPolicies.load(path)
    if kept.config != learner.config or kept.seeds != tuple(learner.seeds):
        raise ValueError(f"{path} holds the kept policies of another run (config or seeds "
                         "differ from the learner's)")
    return kept


def seed_weights(learner, seed):
    """A copy of seed `seed`'s CMAC weights in `learner` now, `cmac_weights`' layout less
    the seed axis: as `learner.train()` yields a record of that seed, the weights its
    greedy trial ran with."""
    return cmac_weights(learner.cmac)[..., learner.seeds.index(seed), :, :].copy()


class Keeper:
    """Keeps each seed's weights the first time a record shows it balanced, judgement by
    judgement, in `kept` (a `KeptPolicies`); the seeds `records` show balanced already
    are not kept again."""

    def __init__(self, kept, records=()):
        self.kept = kept
        self._runs = {seed: run for run, seed in enumerate(kept.seeds)}
        self._balanced = {j: {r.seed for r in records if getattr(r, JUDGEMENT_FIELDS[j])}
                          for j in kept.judgements}

    def observe(self, record, learner):
        """Keeps `learner`'s weights of `record`'s seed for each judgement that record is
        the seed's first balanced one of; call it as `learner.train()` yields `record`.
        Returns those judgements."""
        kept = []
        for judgement in self.kept.judgements:
            if getattr(record, JUDGEMENT_FIELDS[judgement]) and \
                    record.seed not in self._balanced[judgement]:
                self.kept.keep(judgement, self._runs[record.seed], record.trial,
                               seed_weights(learner, record.seed))
                self._balanced[judgement].add(record.seed)
                kept.append(judgement)
        return kept


def _read_config(run_dir):
    path = pathlib.Path(run_dir) / "config.json"
    try:
        data = json.loads(path.read_text())
        return {"svic": SVICConfig.from_dict(data["svic"]), "seeds": list(data["seeds"])}
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path} is not a training run's config: {error}") from None


def train(run_dir, learner, log, checkpoint_every=1000, progress=None, on_tick=None):
    """Trains to the end, a row per record, checkpoints every `checkpoint_every`
    ticks (`on_tick(learner)` after each, e.g. an `rl.svic.watching.SeedStream`), kept.json
    rewritten whenever a seed's policy is kept; then saves the final policies and the
    plot. Returns the learner."""
    run_dir = pathlib.Path(run_dir)
    keeper = Keeper(read_kept(run_dir, learner), learner.records)
    try:
        for record in learner.train(checkpoint=run_dir / CHECKPOINT,
                                    checkpoint_every=checkpoint_every, on_tick=on_tick):
            log.write(record)
            if keeper.observe(record, learner):
                keeper.kept.save(run_dir / KEPT)
            if progress is not None:
                progress(record)
    finally:
        log.close()
    save_policies(run_dir / POLICIES, learner)
    plot(learner.records, learner.seeds, learner.config, run_dir / "training.png")
    return learner


def evaluate_run(run_dir, starts=100, time_limit=None, nthread=1, progress=None):
    """The final and kept policies of the run in `run_dir` from `starts` unseen starts
    per seed each (`rl.svic.evaluation.evaluate`: a seed's policies share its starts), for
    `time_limit` s (default: the run's). Returns one row per seed: the trial each
    policy is of ("" where none was kept), its share of starts that lasted the time
    limit and its mean survival time [s]."""
    run_dir = pathlib.Path(run_dir)
    final = load_policy_set(run_dir / POLICIES)
    path = run_dir / f"{KEPT}.json"
    kept = KeptPolicies.load(path) if path.exists() else KeptPolicies(final.config, final.seeds)
    if kept.config != final.config or kept.seeds != final.seeds:
        raise ValueError(f"{path} holds the kept policies of another run than "
                         f"{run_dir / POLICIES}.json")
    trials = {}
    if (run_dir / TRIALS).exists():
        for r in read_trials(run_dir / TRIALS):
            trials[r.seed] = max(trials.get(r.seed, 0), r.trial)
    parts = {**{f"kept_{j}": kept.policy_set(j) for j in kept.judgements}, "final": final}
    owners = [(name, seed) for name, part in parts.items() for seed in part.seeds]
    result = evaluation.evaluate(final.config, [seed for _, seed in owners],
                                 np.concatenate([p.weights for p in parts.values()], axis=-3),
                                 starts=starts, time_limit=time_limit, nthread=nthread,
                                 progress=progress)
    measured = {owner: (float(share), round(float(mean), 3)) for owner, share, mean in
                zip(owners, result.share, result.seconds.mean(axis=1))}
    rows = []
    for seed in final.seeds:
        row = {"seed": seed, "starts": result.steps.shape[1], "time_limit_s": result.time_limit}
        for name in parts:
            trial = (trials.get(seed) if name == "final"
                     else kept.trial(name.removeprefix("kept_"), seed))
            share, mean = measured.get((name, seed), ("", ""))
            row.update({f"{name}_trial": "" if trial is None else trial,
                        f"{name}_share": share, f"{name}_mean_s": mean})
        rows.append(row)
    return rows


def write_evaluation(rows, path):
    """`evaluate_run`'s rows as a CSV at `path` (atomic)."""
    return io.write_csv_atomic(path, list(rows[0]), [list(r.values()) for r in rows])


def evaluate(policies, config, episodes=1, time_limit=None, first_seed=10_000):
    """Runs each policy for `episodes` trials on `tasks.load("cartpole", config.task)`,
    one environment at a time (environment seeds first_seed + episode, apart from
    training's); returns rows of (seed, episode, steps, seconds, balanced: it lasted
    the time limit). `evaluate_run` judges a whole run's policies, batched."""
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
