"""A ceiling for judgement (a): how often can any controller keep the pole up for 600 s
while 15% of its actions are random?

Judgement (a) asks SVIC's learning trial itself, explored with constant ξ = 0.85, to
last 600 s (30,000 periods). Here controllers that know the true model take the
learners' place in that trial: each seed's trial starts at the initial angle and
draws the exploration stream that SVIC's first learning trial of that seed draws
(`rl.svic.streams.seed_streams`), and its chosen action goes through SVIC's choice
(`rl.svic.rules.select_actions`): with probability 1 − ξ it is replaced by a uniform
one of the K actions (which may be the one chosen). The controllers
(`rl.true_model.lookahead`, `rl.true_model.survival`):

    lqr          bang-bang by the sign of the LQR force of the exact linearisation
    lqr-next     the action whose next state has the least LQR cost-to-go
    expectimax   a depth-n search over the exploration, LQR cost-to-go at its leaves
    survival     the same search with the least chance of failing later at its leaves,
                 by dynamic programming on the (θ, θ̇) plane (`rl.true_model.survival`)

The dynamic programme also gives the ceiling itself: the least probability, over every
controller, of failing within 600 s from the upright rest state (exact up to its grid
on an unbounded track; an upper bound on survival with a track limit, which it leaves
out). Each controller also runs with the exploration off (ξ = 1 in the trial).

    results = run(CeilingConfig(seeds=4, time_limit=2.0))
    write(results, "out/ceiling")    # trials.csv, ceiling.csv, survival.png, report.md

Its report, the claims' rows and the figure are `rl.experiments.ceiling_report`'s.
"""

import dataclasses
import math
import pathlib
import time

import numpy as np
import scipy.special

from rl.common import io
from rl.common.seeds import SeedRange
from rl.experiments import ceiling_report, common, summary
from rl.true_model.lookahead import Expectimax, LQRSign
from rl.true_model.survival import SurvivalTable
from rl.svic.rules import select_actions
from rl.svic.streams import Draws, seed_streams
from tasks import cartpole_logic as logic
from tasks.cartpole_batch import CartPoleBatch
from tasks.checks import check_count, is_real

CONTROLLERS = ("lqr", "lqr-next", "expectimax", "survival")
WILSON_Z = 1.959963984540054    # the normal quantile of a 95% interval


@dataclasses.dataclass(frozen=True)
class CeilingConfig(SeedRange):
    """The trials and the controllers; the task's defaults are the chapter's.

    Attributes:
      seeds, first_seed: the seeds first_seed, ..., first_seed + seeds - 1, one batch.
      greedy_probability: ξ, the chance that the chosen action is taken (0.85).
      time_limit: s a trial must last (600, the chapter's ten minutes).
      force, num_actions, track_limit: ±F [N] with 3 actions (+F, −F, none) on an
        unbounded track (None), the chapter's; Barto's task is 10 N, 2 actions, 2.4 m.
      controllers: comma-separated names from CONTROLLERS.
      lqr_deadband: no force where |u| ≤ deadband · F (lqr, 3 actions).
      expectimax_depth, expectimax_failure_cost: the search's lookahead n and the
        cost of failing, in units of the LQR cost-to-go.
      survival_depth: the lookahead n of the search on the survival table.
      table_angle_points, table_rate_points, table_steps: the survival table's grid
        nodes over θ and θ̇ (odd) and the backups it runs before it is used.
      exploration_off: also run every controller with ξ = 1 in the trial.

    The controllers' defaults were chosen on seeds 3000-3015 (600 s, ξ = 0.85, by
    failures per period lasted): the deadband among 0, 0.25, 0.5 and 1, the depth among
    2 and 4 (failure costs 100 and 1000), the survival depth among 1-3.
    """

    seeds: int = 64
    first_seed: int = 0
    greedy_probability: float = 0.85
    time_limit: float = logic.TIME_LIMIT
    force: float = logic.FORCE
    num_actions: int = logic.NUM_ACTIONS
    track_limit: float | None = None
    controllers: str = ",".join(CONTROLLERS)
    lqr_deadband: float = 0.25
    expectimax_depth: int = 4
    expectimax_failure_cost: float = 1000.0
    survival_depth: int = 3
    table_angle_points: int = 481
    table_rate_points: int = 961
    table_steps: int = 1000
    exploration_off: bool = True

    def __post_init__(self):
        check_count("seeds", self.seeds)
        check_count("first_seed", self.first_seed, minimum=0)
        xi = self.greedy_probability
        if not is_real(xi) or not 0 <= xi <= 1:
            raise ValueError(f"greedy_probability must be in [0, 1], got {xi!r}")
        for name in ("time_limit", "force", "expectimax_failure_cost"):
            value = getattr(self, name)
            if not is_real(value) or not 0 < value < math.inf:
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if self.num_actions not in (2, 3) or isinstance(self.num_actions, bool):
            raise ValueError(f"num_actions must be 2 or 3, got {self.num_actions!r}")
        if self.track_limit is not None and (not is_real(self.track_limit)
                                             or not 0 < self.track_limit < math.inf):
            raise ValueError(f"track_limit must be None or a positive finite number, "
                             f"got {self.track_limit!r}")
        names = self.controller_names
        unknown = [name for name in names if name not in CONTROLLERS]
        if unknown or not names or len(set(names)) != len(names):
            raise ValueError(f"controllers must name distinct controllers of {CONTROLLERS}, "
                             f"got {self.controllers!r}")
        if not is_real(self.lqr_deadband) or not 0 <= self.lqr_deadband < math.inf:
            raise ValueError(f"lqr_deadband must be a finite number >= 0, "
                             f"got {self.lqr_deadband!r}")
        check_count("expectimax_depth", self.expectimax_depth, 1, 8)
        check_count("survival_depth", self.survival_depth, 1, 8)
        for name in ("table_angle_points", "table_rate_points"):
            if check_count(name, getattr(self, name), 3) % 2 == 0:
                raise ValueError(f"{name} must be odd (a node at 0), got {getattr(self, name)!r}")
        check_count("table_steps", self.table_steps)
        if not isinstance(self.exploration_off, bool):
            raise ValueError(f"exploration_off must be true or false, "
                             f"got {self.exploration_off!r}")

    @property
    def controller_names(self):
        return common.name_list(self.controllers, "controllers")

    @property
    def steps(self):
        """Control periods a trial must last (the simulator's truncation step)."""
        return math.ceil(round(self.time_limit / logic.CONTROL_TIMESTEP, 9))

    def task(self):
        return {"force": self.force, "num_actions": self.num_actions,
                "track_limit": self.track_limit}

    def exploration_settings(self):
        """The trials' ξ: the config's, then 1 (exploration off) where asked."""
        off = self.exploration_off and self.greedy_probability < 1
        return [self.greedy_probability] + ([1.0] if off else [])

    def table(self):
        return SurvivalTable(self.greedy_probability, self.force, self.num_actions,
                             angle_points=self.table_angle_points,
                             rate_points=self.table_rate_points)


def build_controller(config, name, table=None):
    """The controller `name` of CONTROLLERS with `config`'s settings (`table`, a solved
    `SurvivalTable`, for "survival")."""
    task, xi = config.task(), config.greedy_probability
    if name == "lqr":
        return LQRSign(config.lqr_deadband, **task)
    if name == "lqr-next":
        return Expectimax(1, xi, **task)
    if name == "expectimax":
        return Expectimax(config.expectimax_depth, xi,
                          failure_cost=config.expectimax_failure_cost, **task)
    if name == "survival":
        if table is None:
            raise ValueError("the survival controller needs a solved SurvivalTable")
        return Expectimax(config.survival_depth, xi, terminal=table, failure_cost=1.0, **task)
    raise ValueError(f"controller must be one of {CONTROLLERS}, got {name!r}")


def explored_actions(chosen, greedy_probability, draws, num_actions):
    """The actions taken: `chosen` (B,) where draws[:, 0] ≤ ξ, else ⌊draws[:, 1] · K⌋,
    by SVIC's own rule (`select_actions` on a one-hot of the chosen action)."""
    values = np.eye(num_actions)[np.asarray(chosen, dtype=np.int64)]
    return select_actions(values, greedy_probability, draws)[0]


def states_of(observation):
    """(x, θ, ẋ, θ̇) (B, 4) from a batch observation."""
    theta, theta_dot, x_dot = observation["state"].T
    return np.stack([observation["cart_position"], theta, x_dot, theta_dot], axis=1)


def trials(config, controller, greedy_probability, progress=None):
    """One trial per seed of `controller` under exploration ξ; returns a dict of steps
    (B,) lasted, survived (B,) bool (the time limit reached), peak |ẋ| and final |x|
    (B,), and cpu_s, the process time of the batch."""
    seeds = config.seed_list
    streams = [seed_streams(seed) for seed in seeds]
    sim = CartPoleBatch("balance", len(seeds), random=[s[0] for s in streams],
                        time_limit=config.time_limit, **config.task())
    exploration = Draws([s[2] for s in streams], 2)
    size = len(seeds)
    states = states_of(sim.reset().observation)
    alive = np.ones(size, bool)
    steps = np.zeros(size, np.int64)
    survived = np.zeros(size, bool)
    peak = np.zeros(size)
    chosen = np.zeros(size, np.int64)
    start = time.process_time()
    period = 0
    while alive.any():                  # the simulator ends each trial: failure or time
        chosen[alive] = controller(states[alive])
        actions = explored_actions(chosen, greedy_probability, exploration.take(alive),
                                   config.num_actions)
        timestep = sim.step(actions)
        states = np.where(alive[:, None], states_of(timestep.observation), states)
        peak = np.where(alive, np.maximum(peak, np.abs(states[:, 2])), peak)
        steps = np.where(alive, timestep.steps, steps)
        ended = alive & timestep.last()
        survived |= ended & timestep.truncated
        alive &= ~ended
        if ended.any():
            sim.freeze(np.flatnonzero(ended))
        period += 1
        if progress is not None:
            progress(period)
    if progress is not None:
        for rest in range(period, config.steps):
            progress(rest + 1)
    return {"steps": steps, "survived": survived, "peak_speed": peak,
            "final_position": np.abs(states[:, 0]), "cpu_s": time.process_time() - start}


def wilson_interval(successes, n, z=WILSON_Z):
    """The Wilson score interval (low, high) of a binomial share successes / n."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def poisson_interval(count, exposure, level=0.95):
    """The exact (Garwood) interval (low, high) of a rate: `count` events in `exposure`.
    Its ends are χ²_{2k}'s and χ²_{2k+2}'s quantiles halved, that is the inverse
    regularized incomplete gamma of k and k + 1 (scipy.special, seconds cheaper to import
    than scipy.stats)."""
    tail = (1 - level) / 2
    low = 0.0 if count == 0 else scipy.special.gammaincinv(count, tail)
    high = scipy.special.gammaincinv(count + 1, 1 - tail)
    return (low / exposure, high / exposure)


def trial_stats(outcome, steps):
    """Share survived with its Wilson 95% interval; quartiles of the seconds lasted (a
    survived trial counting as the time limit, so a quartile at it means ≥); the hazard,
    failures per period lasted, with its exact 95% interval."""
    survived = outcome["survived"]
    low, high = wilson_interval(int(survived.sum()), survived.size)
    failures, periods = int((~survived).sum()), int(outcome["steps"].sum())
    hazard_low, hazard_high = poisson_interval(failures, max(periods, 1))
    seconds = outcome["steps"] * logic.CONTROL_TIMESTEP
    q1, median, q3 = (float(np.quantile(seconds, q, method="inverted_cdf"))
                      for q in (0.25, 0.5, 0.75))
    return {"survived": int(survived.sum()), "trials": int(survived.size),
            "share": float(survived.mean()), "low": low, "high": high,
            "q1_s": q1, "median_s": median, "q3_s": q3,
            "min_s": float(seconds.min()), "cpu_per_trial_s": outcome["cpu_s"] / survived.size,
            "hazard": failures / max(periods, 1), "hazard_low": hazard_low,
            "hazard_high": hazard_high,
            "limit_s": steps * logic.CONTROL_TIMESTEP}


def run(config, progress=None):
    """Solves the survival table, runs every controller under exploration (and off);
    returns a dict of results.

    Args:
      config: a `CeilingConfig`.
      progress: None, or a callable on each backup of the table and each control
        period of each batch of trials.
    """
    if not isinstance(config, CeilingConfig):
        raise TypeError(f"config must be a CeilingConfig, got {type(config).__name__}")
    start = time.process_time()
    table = config.table().solve(config.table_steps, progress)
    table_cpu = time.process_time() - start
    results = {"config": config, "seeds": config.seed_list, "runs": [],
               "table": {"survivals": table.survivals, "hazard": table.hazard(),
                         "ceiling": table.survival(config.steps), "cpu_s": table_cpu}}
    for name in config.controller_names:
        controller = build_controller(config, name, table)
        for xi in config.exploration_settings():
            outcome = trials(config, controller, xi, progress)
            results["runs"].append({"controller": name, "greedy_probability": xi,
                                    "outcome": outcome,
                                    "stats": trial_stats(outcome, config.steps)})
    explored = [r for r in results["runs"] if r["greedy_probability"] == config.greedy_probability]
    best = max(explored, key=lambda r: (r["stats"]["share"], r["outcome"]["steps"].mean()))
    results["best"] = best["controller"]
    return results


def write(results, out):
    """Writes trials.csv, ceiling.csv (the dynamic programme's best chance of lasting
    each whole second), survival.png, summary.json and report.md into `out`; returns it."""
    out = pathlib.Path(out)
    header = ["controller", "greedy_probability", "seed", "steps", "seconds", "survived",
              "peak_speed", "final_position"]
    rows = []
    for entry in results["runs"]:
        o = entry["outcome"]
        for i, seed in enumerate(results["seeds"]):
            steps = int(o["steps"][i])
            rows.append([entry["controller"], entry["greedy_probability"], seed, steps,
                         round(steps * logic.CONTROL_TIMESTEP, 2),
                         int(o["survived"][i]), float(o["peak_speed"][i]),
                         float(o["final_position"][i])])
    io.write_csv_atomic(out / "trials.csv", header, rows)
    io.write_csv_atomic(out / "ceiling.csv", ["seconds", "survival"],
                        [[round(t, 2), p] for t, p in
                         zip(*ceiling_report.ceiling_curve(results))])
    ceiling_report.plot_survival(results, out / "survival.png")
    summary.write(ceiling_report.summary_rows(results), out)
    io.write_text_atomic(out / "report.md", ceiling_report.report(results))
    return out
