"""The optimal policy against the discount γ: Howard's taxicab and section 2's two-state
example, by the exact planners.

Policy iteration on a grid of γ in [0, max_discount] finds each change of the optimal
policy η*, bisection locates it; at the midpoint of every stretch of γ value iteration
and in-place value iteration are checked against policy iteration. In the two-state
example looping costs −0.1/(1 − γ) and leaving costs −1, so η*(x1) switches from stay to
leave at γ = 0.9 exactly.

    results = run(PlanningTableConfig(grid=200))
    write(results, "out/planning")     # planning.csv, report.md
"""

import dataclasses
import pathlib

import numpy as np

import tasks
from rl.common import io
from rl.tabular import planning
from rl.experiments import markdown, summary
from tasks.checks import check_count, is_real

TASKS = ("taxicab", "two_state")
CHAPTER_DISCOUNT = 0.4      # the chapter's γ for the taxicab


@dataclasses.dataclass(frozen=True)
class PlanningTableConfig:
    """The γ grid searched for policy changes, and the bisection tolerance.

    Attributes:
      grid: discounts γ on the grid, from 0 to max_discount.
      max_discount: the grid's last γ, below 1.
      tolerance: how closely bisection locates each change of η*.
    """

    grid: int = 1000
    max_discount: float = 0.999
    tolerance: float = 1e-9

    def __post_init__(self):
        check_count("grid", self.grid, minimum=2, maximum=100_000)
        if not (is_real(self.max_discount) and 0 < self.max_discount < 1):
            raise ValueError(f"max_discount must lie in (0, 1), got {self.max_discount!r}")
        # Below about 1e-15, bisection of γ in [0, 1) could not shrink the interval further.
        if not (is_real(self.tolerance) and 1e-15 <= self.tolerance < 1e-2):
            raise ValueError(f"tolerance must lie in [1e-15, 0.01), got {self.tolerance!r}")


def optimal_policy(env, discount):
    """η* at γ = `discount`, by policy iteration, as a tuple of actions."""
    return tuple(planning.policy_iteration(env.transitions, env.rewards, discount,
                                           env.available).policy)


def policy_changes(env, config):
    """[(γ_low, γ_high, policy)]: the optimal policy on each stretch of γ."""
    grid = np.linspace(0.0, config.max_discount, config.grid)
    policies = [optimal_policy(env, g) for g in grid]
    stretches, start = [], 0.0
    for i in range(1, len(grid)):
        if policies[i] != policies[i - 1]:
            low, high = grid[i - 1], grid[i]
            while high - low > config.tolerance:
                mid = (low + high) / 2
                low, high = (mid, high) if optimal_policy(env, mid) == policies[i - 1] \
                    else (low, mid)
            stretches.append((start, high, policies[i - 1]))
            start = high
    stretches.append((start, config.max_discount, policies[-1]))
    return stretches


def planners_at(env, discount):
    """Policy iteration, value iteration and in-place value iteration at one γ."""
    args = (env.transitions, env.rewards, discount, env.available)
    return [planning.policy_iteration(*args), planning.value_iteration(*args),
            planning.asynchronous_value_iteration(*args, random=0)]


def run(config, progress=None):
    """Finds the stretches of γ of every task (`TASKS`); returns a dict of results.

    Args:
      config: a `PlanningTableConfig`.
      progress: None, or a callable on each task's name as it is done.

    Returns:
      {"config", "tasks": {task: {"state_names", "action_names", "stretches"}},
      "chapter_policy", "threshold"}; a stretch is a dict of low, high (γ), policy,
      values (V at the midpoint, policy iteration's) and agree (all planners find
      the policy there); threshold is the γ of the two-state example's last change.
    """
    if not isinstance(config, PlanningTableConfig):
        raise TypeError(f"config must be a PlanningTableConfig, got {type(config).__name__}")
    results = {"config": config, "tasks": {}}
    for task in TASKS:
        env = tasks.load("howard", task)
        stretches = []
        for low, high, policy in policy_changes(env, config):
            plans = planners_at(env, (low + high) / 2)
            stretches.append({"low": low, "high": high, "policy": policy,
                              "values": plans[0].values,
                              "agree": all(np.array_equal(p.policy, policy) for p in plans)})
        results["tasks"][task] = {"state_names": env.state_names,
                                  "action_names": env.action_names, "stretches": stretches}
        if progress is not None:
            progress(task)
    taxicab = tasks.load("howard", "taxicab")
    results["chapter_policy"] = tuple(taxicab.action_names[u] for u in
                                      optimal_policy(taxicab, CHAPTER_DISCOUNT))
    results["threshold"] = float(results["tasks"]["two_state"]["stretches"][-1]["low"])
    return results


def report(results):
    """The markdown section: each task's stretches of γ, the two-state threshold."""
    config = results["config"]
    sections = []
    for task, entry in results["tasks"].items():
        names = entry["action_names"]
        rows = [[f"{s['low']:.6f}", f"{s['high']:.6f}",
                 ", ".join(f"{entry['state_names'][x]}: {names[u]}"
                           for x, u in enumerate(s["policy"])),
                 ", ".join(f"{v:.3f}" for v in s["values"]), "yes" if s["agree"] else "NO"]
                for s in entry["stretches"]]
        sections.append(f"### `{task}`\n\n" + markdown.table(
            ["γ from", "γ to", "optimal policy", "V at the midpoint",
             "all planners agree there"], rows))
    tables = "\n\n".join(sections)
    return f"""## Exact planning: the optimal policy against γ

Policy iteration on a grid of {config.grid} discounts in [0, {config.max_discount}], each change
located by bisection to {config.tolerance:g}; at each stretch's midpoint value iteration and
in-place value iteration are checked against policy iteration. At the chapter's γ = {CHAPTER_DISCOUNT} the
taxicab's optimal policy is ({", ".join(results["chapter_policy"])}).

{tables}

Two-state example (section 2): looping costs −0.1/(1 − γ) and leaving costs −1, so the optimal
action in x1 switches from u2 (stay) to u1 (leave) at γ = 0.9 exactly; measured: γ =
{results["threshold"]:.6f}.
"""


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): section 2's threshold γ = 0.9,
    the taxicab's changes of η* with γ, and the planners' agreement (exact: no seeds)."""
    config, threshold = results["config"], results["threshold"]
    taxicab = results["tasks"]["taxicab"]["stretches"]
    agree = all(s["agree"] for entry in results["tasks"].values() for s in entry["stretches"])
    near = abs(threshold - 0.9) <= 2 * config.tolerance
    return [
        summary.row("Two-state example: η*(x1) switches from stay to leave at γ = 0.9",
                    "γ = 0.9 (section 2's arithmetic)", f"γ = {threshold:.6f}",
                    f"exact, bisection to {config.tolerance:g}", 0, None,
                    "holds" if near else "does not hold"),
        summary.row("Small variations in γ change the taxicab's optimal policy",
                    "the chapter: significant changes",
                    f"{len(taxicab)} stretches of γ in [0, {config.max_discount:g}]",
                    f"{len(taxicab) - 1} changes of η*", 0, None,
                    "holds" if len(taxicab) > 1 else "does not hold"),
        summary.row("Value iteration and in-place value iteration find policy iteration's "
                    "η*", "policy iteration's η* at each stretch's midpoint",
                    "agree" if agree else "disagree",
                    f"{sum(len(e['stretches']) for e in results['tasks'].values())} stretches",
                    0, None, "holds" if agree else "does not hold"),
    ]


def write(results, out):
    """Writes planning.csv, summary.json and report.md into `out`; returns it."""
    out = pathlib.Path(out)
    rows = [[task, f"{s['low']:.9f}", f"{s['high']:.9f}",
             " ".join(entry["action_names"][u] for u in s["policy"])]
            for task, entry in results["tasks"].items() for s in entry["stretches"]]
    io.write_csv_atomic(out / "planning.csv",
                        ["task", "discount_from", "discount_to", "policy"], rows)
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
