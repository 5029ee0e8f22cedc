"""Figure 1-4 over many seeds: SVIC's failures before balance, judged two ways.

Runs `rl.experiments.figure_1_4` (the chapter's settings, seeds 0-63 in one batch,
up to 300 trials, then again on a ±2.4 m track) and writes into the run directory:
trials.csv (one row per trial and seed), seeds.csv, figure_1_4.png, ecdf.png,
cart.png, value.png, config.json and report.md, which checks "balances after 38
failures" against the measured quartiles. --tuned chapter-a,track adds rows of tuned
settings (`SVICConfig.preset`) on the same seeds, under the judgement each was tuned for.
"""

import cli
from rl.experiments import figure_1_4

def main(argv=None):
    config, out = cli.parse_config(figure_1_4.Figure14Config, __doc__, "out/figure_1_4", argv,
                                   describe={"learner": cli.LEARNER_FLAG,
                                             "tuned": cli.TUNED_FLAG})
    total = config.seeds * config.max_trials * len(config.runs())
    return cli.run_experiment(figure_1_4, config, out, total, "trial", at_most=True)


if __name__ == "__main__":
    cli.main_interruptible(main)
