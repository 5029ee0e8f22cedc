"""Stable-Baselines3's PPO or DQN on Barto's task or the chapter's on a ±2.4 m track, judged as
every learner is: the experience until its deterministic policy lasts the task's limit from
95% of unseen starts.

Runs `rl.experiments.baselines` (seeds 0-7, 300,000 steps each, checked every 20,000) and
writes into the run directory: seeds.csv, checks.csv, summary.json, config.json and
report.md. Needs the baselines extra: `make baselines`.
"""

import importlib.util

import cli
from rl.experiments import baselines


def main(argv=None):
    config, out = cli.parse_config(baselines.BaselinesConfig, __doc__, "out/baselines", argv,
                                   describe={"net_arch": ("hidden layer widths, comma-separated, e.g. 64,64",
                                                         "SB3's")})
    if importlib.util.find_spec("stable_baselines3") is None:
        raise SystemExit("baselines.py: Stable-Baselines3 is not installed: make baselines")
    return cli.run_experiment(baselines, config, out, config.seeds, "seed")


if __name__ == "__main__":
    cli.main_interruptible(main)
