"""Deep RL beside the classic learners: Stable-Baselines3's PPO and DQN on the lab's tasks,
judged by one measure fair to every learner.

A learner has solved a task when its deterministic policy lasts the task's time limit from
at least 95% of `starts` starts it never trained on (`rl.svic.evaluation`'s unseen starts
of its seed, run on the batched simulator). What it took is the simulated experience
before that: the seconds of every training step of every sub-environment (0.02 s each)
and the failed episodes among them. SB3's learner is checked every `check_every` steps
of experience and stops when it passes; where none passes within `total_steps`, the seed is
censored there. Beside that, the failures before the first training episode that lasted the
limit, where there is one (the measure of Barto's comparison).

    results = run(BaselinesConfig(algorithm="ppo", task="barto", seeds=2, total_steps=20_000))
    write(results, "out/baselines")     # seeds.csv, checks.csv, summary.json, report.md

Settings left None are SB3's defaults; `linear_decay` decays the learning rate (and PPO's
clip range) linearly to 0, as RL Zoo's `lin_` values do. The tasks: "barto", Barto, Sutton
& Anderson's (±2.4 m, ±10 N, two actions, 2000 s); "track", the chapter's (±20 N, three
actions, 600 s) on a ±2.4 m track. Observations are the ids' `Box` (θ, θ̇, ẋ, x).
Stable-Baselines3 is the baselines extra: this module imports it only when it runs.
"""

import dataclasses
import json
import pathlib
import time
import typing

import numpy as np

from rl.common import io
from rl.common.seeds import SeedRange
from rl.common.stats import censored_quantiles
from rl.experiments import markdown, summary
from rl.svic.evaluation import TARGET_SHARE, run_from_starts, unseen_start_seeds
from tasks.cartpole_logic import CONTROL_TIMESTEP
from tasks.checks import check_count, positive_number

TASKS = {"barto": ("tasks/CartPoleBarto-v0", {}),
         "track": ("tasks/CartPoleBalance-v0", {"track_limit": 2.4})}
# The config's fields each algorithm takes as a keyword of its own (None: SB3's default).
SETTINGS = {"ppo": ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
                    "clip_range", "ent_coef"),
            "dqn": ("learning_rate", "buffer_size", "learning_starts", "batch_size", "gamma",
                    "train_freq", "gradient_steps", "target_update_interval",
                    "exploration_fraction", "exploration_final_eps")}


@dataclasses.dataclass(frozen=True)
class BaselinesConfig(SeedRange):
    """One algorithm on one task over seeds.

    Attributes:
      algorithm: "ppo" or "dqn".
      task: "barto" or "track" (`TASKS`).
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1.
      num_envs: sub-environments stepped together (`rl.baselines.vec_env.CartPoleVecEnv`).
      total_steps: steps of experience a seed may learn for, all sub-environments'.
      check_every: steps of experience between checks of the deterministic policy.
      starts: unseen starts per check.
      time_limit: s an episode lasts at most, in training and checks (None: the task's).
      net_arch: the hidden layers of the policy's (and value's) networks; () for SB3's.
      linear_decay: decay the learning rate (and PPO's clip range) linearly to 0.
      learning_rate, ...: the algorithm's settings (`SETTINGS`), None for SB3's own.
    """

    algorithm: str = "ppo"
    task: str = "barto"
    seeds: int = 8
    first_seed: int = 0
    num_envs: int = 8
    total_steps: int = 300_000
    check_every: int = 20_000
    starts: int = 20
    time_limit: float | None = None
    net_arch: tuple = ()
    linear_decay: bool = False
    learning_rate: float | None = None
    n_steps: int | None = None
    batch_size: int | None = None
    n_epochs: int | None = None
    gamma: float | None = None
    gae_lambda: float | None = None
    clip_range: float | None = None
    ent_coef: float | None = None
    buffer_size: int | None = None
    learning_starts: int | None = None
    train_freq: int | None = None
    gradient_steps: int | None = None
    target_update_interval: int | None = None
    exploration_fraction: float | None = None
    exploration_final_eps: float | None = None

    def __post_init__(self):
        if self.algorithm not in SETTINGS:
            raise ValueError(f"algorithm must be one of {sorted(SETTINGS)}, got "
                             f"{self.algorithm!r}")
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {sorted(TASKS)}, got {self.task!r}")
        for name in ("seeds", "num_envs", "total_steps", "check_every", "starts"):
            check_count(name, getattr(self, name))
        check_count("first_seed", self.first_seed, minimum=0)
        if self.time_limit is not None:
            positive_number("time_limit", self.time_limit)
        for width in self.net_arch:
            check_count("net_arch's layer", width)
        other = [name for algorithm, names in SETTINGS.items() if algorithm != self.algorithm
                 for name in names if name not in SETTINGS[self.algorithm]
                 and getattr(self, name) is not None]
        if other:
            raise ValueError(f"{self.algorithm} takes no {sorted(set(other))} (those are "
                             f"{'/'.join(a for a in SETTINGS if a != self.algorithm)}'s)")
        for name in SETTINGS[self.algorithm]:
            value = getattr(self, name)
            if value is not None:
                positive_number(name, value) if isinstance(value, float) else check_count(
                    name, value, minimum=0 if name == "learning_starts" else 1)

    def keywords(self):
        """The algorithm's keyword arguments: the settings given, the schedules, the net."""
        out = {name: getattr(self, name) for name in SETTINGS[self.algorithm]
               if getattr(self, name) is not None}
        if self.linear_decay:
            for name in ("learning_rate", "clip_range"):
                if name in SETTINGS[self.algorithm]:
                    out[name] = Linear(out.get(name, DEFAULTS[self.algorithm][name]))
        if self.net_arch:
            out["policy_kwargs"] = {"net_arch": list(self.net_arch)}
        return out

    def budget_seconds(self):
        """The simulated seconds a seed may learn for, where an unsolved seed is censored."""
        return self.total_steps * CONTROL_TIMESTEP


# SB3's own defaults of the settings `linear_decay` starts from.
DEFAULTS = {"ppo": {"learning_rate": 3e-4, "clip_range": 0.2}, "dqn": {"learning_rate": 1e-4}}


class Linear:
    """SB3's schedule of a value decaying linearly to 0 over training: progress_remaining
    runs from 1 to 0. A class (not a closure) so that a model saves and loads with it."""

    def __init__(self, start):
        self.start = start

    def __call__(self, progress_remaining):
        return progress_remaining * self.start


# A seed's row in seeds.csv and in a sweep's or a study's results.
SEED_FIELDS = ("seed", "seconds_to_solve", "failures_to_solve", "first_lasted_failures",
               "cpu_seconds")


class Seed(typing.NamedTuple):
    """What one seed's learner did."""

    seed: int
    solved_steps: int | None      # steps of experience until a check passed (None: none did)
    failures: int                 # failed training episodes until then (or in all)
    first_lasted_failures: int | None   # failures before the first episode that lasted
    cpu_seconds: float
    checks: list                  # (steps, failures, share) of every check

    @property
    def seconds_to_solve(self):
        """The simulated seconds of experience until a check passed (None: none did)."""
        return None if self.solved_steps is None else self.solved_steps * CONTROL_TIMESTEP

    @property
    def failures_to_solve(self):
        """The failed training episodes until a check passed (None: none did)."""
        return None if self.solved_steps is None else self.failures


def _judge(model, sim):
    """The share of the members of `sim` (a seed's unseen starts) from which `model`'s
    deterministic policy lasts the task's limit."""
    from tasks.gym import as_observation

    def act(observation):
        return model.predict(as_observation(observation, "box"), deterministic=True)[0]

    return float(run_from_starts(sim, act)[1].mean())


def run_seed(config, seed):
    """Trains the algorithm on one seed, checking it as it goes; returns a `Seed`."""
    import gymnasium
    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from rl.baselines.vec_env import CartPoleVecEnv
    from tasks.gym_vector import cartpole_batch

    torch.set_num_threads(1)            # one core per seed: its CPU time is its own
    start_cpu = time.process_time()
    env_id, settings = TASKS[config.task]
    if config.time_limit is not None:
        settings = {**settings, "time_limit": config.time_limit}
    envs = CartPoleVecEnv(env_id, config.num_envs, observation="box", **settings)
    sim = cartpole_batch(config.starts, unseen_start_seeds(seed, config.starts),
                         **{**gymnasium.spec(env_id).kwargs, **settings})
    algorithm = {"ppo": PPO, "dqn": DQN}[config.algorithm]
    model = algorithm("MlpPolicy", envs, seed=seed, device="cpu", **config.keywords())
    state = {"failures": 0, "first": None, "solved": None, "checks": [],
             "next": config.check_every}

    class Checks(BaseCallback):
        def _on_step(self):
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done and info["TimeLimit.truncated"]:
                    if state["first"] is None:
                        state["first"] = state["failures"]
                elif done:
                    state["failures"] += 1
            if self.num_timesteps < state["next"]:
                return True
            state["next"] += config.check_every
            share = _judge(self.model, sim)
            state["checks"].append((self.num_timesteps, state["failures"], share))
            if share >= TARGET_SHARE:
                state["solved"] = self.num_timesteps
                return False
            return True

    model.learn(config.total_steps, callback=Checks())
    envs.close()
    return Seed(seed, state["solved"], state["failures"], state["first"],
                time.process_time() - start_cpu, state["checks"])


def run_seeds(config, seeds):
    """One row per seed, for a sweep or a study (`rl.experiments.registry`'s "sb3")."""
    return [{name: getattr(result, name) for name in SEED_FIELDS}
            for result in (run_seed(config, seed) for seed in seeds)]


def run(config, progress=None):
    """Every seed of `config`, one after another; `progress(seed)` after each."""
    seeds = []
    for seed in config.seed_list:
        seeds.append(run_seed(config, seed))
        if progress is not None:
            progress(seed)
    return {"config": config, "seeds": seeds}


def summary_rows(results):
    config, seeds = results["config"], results["seeds"]
    seconds = [s.seconds_to_solve for s in seeds]
    solved = sum(s is not None for s in seconds)
    q1, median, q3 = censored_quantiles(np.array([s or 0.0 for s in seconds]),
                                        np.array([s is not None for s in seconds]))

    def shown(value):
        return f"{value:.0f} s" if np.isfinite(value) else f"> {config.budget_seconds():.0f} s"

    settings = "its settings" if config.keywords() else "SB3's defaults"
    return [summary.row(
        f"{config.algorithm.upper()} ({settings}) solves the {config.task} task: its "
        f"deterministic policy lasts the limit from {TARGET_SHARE:.0%} of unseen starts",
        "none yet: the classic learners are not judged by this measure",
        f"median {shown(median)} of experience, {solved}/{len(seeds)} seeds",
        f"Q1 {shown(q1)}, Q3 {shown(q3)}", len(seeds), None, f"{solved}/{len(seeds)} solved")]


def write(results, out):
    """seeds.csv, checks.csv, summary.json and report.md into `out`."""
    out = pathlib.Path(out)
    config, seeds = results["config"], results["seeds"]

    def cell(value, blank="", fmt=""):
        return blank if value is None else format(value, fmt)

    io.write_csv_atomic(out / "seeds.csv", SEED_FIELDS,
                        [(s.seed, cell(s.seconds_to_solve, fmt="g"), cell(s.failures_to_solve),
                          cell(s.first_lasted_failures), f"{s.cpu_seconds:.1f}")
                         for s in seeds])
    io.write_csv_atomic(out / "checks.csv", ("seed", "steps", "failures", "share"),
                        [(s.seed, steps, failures, f"{share:.4f}")
                         for s in seeds for steps, failures, share in s.checks])
    rows = summary_rows(results)
    summary.write(rows, out)
    table = markdown.table(
        ("seed", "experience to solve", "failures to solve", "failures before a training "
         "episode lasted", "CPU s"),
        [(s.seed, "—" if s.seconds_to_solve is None else f"{s.seconds_to_solve:.0f} s",
          cell(s.failures_to_solve, "—"), cell(s.first_lasted_failures, "—"),
          f"{s.cpu_seconds:.0f}") for s in seeds])
    settings = json.dumps({k: getattr(v, "start", v) for k, v in config.keywords().items()})
    text = (f"## {config.algorithm.upper()} on the {config.task} task\n\n"
            f"Stable-Baselines3's {config.algorithm.upper()}, {config.num_envs} sub-environments, "
            f"at most {config.total_steps} steps of experience per seed, checked every "
            f"{config.check_every} steps from {config.starts} unseen starts; settings "
            f"{settings if config.keywords() else 'SB3 defaults'}"
            f"{', decaying linearly' if config.linear_decay else ''}.\n\n"
            f"{rows[0]['ours']} ({rows[0]['spread']}).\n\n{table}\n")
    io.write_text_atomic(out / "report.md", text)
    return out
