"""A ceiling for judgement (a): how often any controller lasts 600 s under 15% random actions.

Runs `rl.experiments.ceiling` (the chapter's task and ξ = 0.85, seeds 0-63; the LQR,
the LQR's next-state cost-to-go, an expectimax search and the survival table's
search, each also with the exploration off) and writes into the run directory:
trials.csv (one row per trial), survival.png, config.json and report.md, which gives
the dynamic programme's ceiling and each controller's share of 600 s trials.
"""

import cli
from rl.experiments import ceiling


def main(argv=None):
    config, out = cli.parse_config(ceiling.CeilingConfig, __doc__, "out/ceiling", argv)
    runs = len(config.controller_names) * len(config.exploration_settings())
    total = config.table_steps + runs * config.steps
    return cli.run_experiment(ceiling, config, out, total, "step")


if __name__ == "__main__":
    cli.main_interruptible(main)
