"""The optimal taxicab policy against the discount γ, and the two-state threshold.

Sweeps γ over [0, 1) with policy iteration, finds each γ at which the optimal
policy changes by bisection, and does the same for section 2's two-state example.
Writes planning.csv, config.json and report.md into the run directory.
"""

import dataclasses

import numpy as np

import cli
import tasks
from rl import io, planning
from tasks.checks import check_count


@dataclasses.dataclass(frozen=True)
class PlanningTableConfig:
    """The γ grid searched for policy changes, and the bisection tolerance."""

    grid: int = 1000
    max_discount: float = 0.999
    tolerance: float = 1e-9

    def __post_init__(self):
        check_count("grid", self.grid, minimum=2, maximum=100_000)
        if not 0 < self.max_discount < 1:
            raise ValueError(f"max_discount must lie in (0, 1), got {self.max_discount!r}")
        # Below about 1e-15, bisection of γ in [0, 1) could not shrink the interval further.
        if not 1e-15 <= self.tolerance < 1e-2:
            raise ValueError(f"tolerance must lie in [1e-15, 0.01), got {self.tolerance!r}")


def optimal_policy(env, discount):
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


def main(argv=None):
    config, out = cli.parse_config(PlanningTableConfig, __doc__, "out/planning", argv)
    sections, rows = [], []
    for task in ("taxicab", "two_state"):
        env = tasks.load("howard", task)
        names = env.action_names
        table = []
        for low, high, policy in policy_changes(env, config):
            shown = ", ".join(f"{env.state_names[x]}: {names[u]}" for x, u in enumerate(policy))
            plans = planners_at(env, (low + high) / 2)
            agree = all(np.array_equal(plan.policy, policy) for plan in plans)
            table.append(f"| {low:.6f} | {high:.6f} | {shown} | "
                         f"{', '.join(f'{v:.3f}' for v in plans[0].values)} | "
                         f"{'yes' if agree else 'NO'} |")
            rows.append([task, f"{low:.9f}", f"{high:.9f}", " ".join(names[u] for u in policy)])
        sections.append(f"### `{task}`\n\n| γ from | γ to | optimal policy | V at the midpoint "
                        f"| all planners agree there |\n|---|---|---|---|---|\n"
                        + "\n".join(table))
    io.write_csv_atomic(out / "planning.csv", ["task", "discount_from", "discount_to", "policy"],
                        rows)
    taxicab = tasks.load("howard", "taxicab")
    threshold = float(rows[-1][1]) if rows[-1][0] == "two_state" else float("nan")
    report = f"""## Exact planning: the optimal policy against γ

Policy iteration on a grid of {config.grid} discounts in [0, {config.max_discount}], each change
located by bisection to {config.tolerance:g}; at each stretch's midpoint value iteration and
in-place value iteration are checked against policy iteration. At the chapter's γ = 0.4 the
taxicab's optimal policy is ({", ".join(taxicab.action_names[u] for u in optimal_policy(taxicab, 0.4))}).

{sections[0]}

{sections[1]}

Two-state example (section 2): looping costs −0.1/(1 − γ) and leaving costs −1, so the optimal
action in x1 switches from u2 (stay) to u1 (leave) at γ = 0.9 exactly; measured: γ =
{threshold:.6f}.
"""
    io.write_text_atomic(out / "report.md", report)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
