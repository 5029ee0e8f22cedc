"""Continuous and goal reinforcement: SVIC's learning time and goal reaching, over seeds.

Runs `rl.experiments.reinforcement` and writes into the run directory:
continuous.csv and goal.csv (one row per trial and seed), goal_seeds.csv,
reinforcement.png, config.json and report.md.
"""

from tqdm import tqdm

import cli
from rl.experiments import reinforcement


def main(argv=None):
    config, out = cli.parse_config(reinforcement.ReinforcementConfig, __doc__,
                                   "out/reinforcement", argv)
    total = config.seeds * (config.continuous_trials + config.goal_trials)
    with tqdm(total=total, desc="trials (at most)", unit="trial", leave=False) as bar:
        results = reinforcement.run(config, progress=lambda record: bar.update())
    reinforcement.write(results, out)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
