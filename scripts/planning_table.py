"""The optimal taxicab policy against the discount γ, and the two-state threshold.

Runs `rl.experiments.planning_table` (policy iteration over a grid of γ in [0, 1), each
change of the optimal policy located by bisection, the other planners checked at each
stretch's midpoint) and writes planning.csv, config.json and report.md into the run
directory.
"""

import cli
from rl.experiments import planning_table


def main(argv=None):
    config, out = cli.parse_config(planning_table.PlanningTableConfig, __doc__, "out/planning",
                                   argv)
    return cli.run_experiment(planning_table, config, out, len(planning_table.TASKS), "task")


if __name__ == "__main__":
    cli.main_interruptible(main)
