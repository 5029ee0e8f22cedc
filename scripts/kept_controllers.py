"""Kept controllers: does a seed's balanced greedy policy survive the learning after it?

Runs `rl.experiments.kept_controllers` (the chapter's settings, or those --learner
changes, seeds 0-63 in one batch learning for 60 trials each; --tuned track,chapter-a
adds tuned presets on the same seeds): every seed's greedy policy at its first balanced
judgement ((b) a greedy trial for the chapter's settings, a preset's as it was tuned)
and after every --every trials after it, each run from --starts unseen starts for
--eval-time-limit s. Writes into the run directory trials.csv, snapshots.csv (one row
per snapshot: its share of starts lasted), seeds.csv, kept.png (share against trials
after balance: median and quartiles over seeds, a colour per settings), learner.json,
config.json and report.md. The progress bar counts the trials, then the evaluation's
0.02 s steps, settings after settings.
"""

import cli
from rl.experiments import kept_controllers


def main(argv=None):
    config, out = cli.parse_config(kept_controllers.KeptControllersConfig, __doc__,
                                   "out/kept_controllers", argv,
                                   describe={"learner": cli.LEARNER_FLAG,
                                             "tuned": cli.TUNED_FLAG})
    return cli.run_experiment(kept_controllers, config, out, config.total_steps(), "step",
                              at_most=True)


if __name__ == "__main__":
    cli.main_interruptible(main)
