"""Continuous and goal reinforcement: SVIC's learning time and goal reaching, over seeds.

Runs `rl.experiments.reinforcement` and writes into the run directory:
continuous.csv and goal.csv (one row per trial and seed), goal_seeds.csv,
reinforcement.png, config.json and report.md.
"""

import cli
from rl.experiments import reinforcement


def main(argv=None):
    config, out = cli.parse_config(reinforcement.ReinforcementConfig, __doc__,
                                   "out/reinforcement", argv,
                                   describe={"learner": cli.LEARNER_FLAG})
    total = config.seeds * (config.continuous_trials + config.goal_trials)
    return cli.run_experiment(reinforcement, config, out, total, "trial", at_most=True)


if __name__ == "__main__":
    cli.main_interruptible(main)
