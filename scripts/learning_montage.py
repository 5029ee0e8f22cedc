"""The learning montage: one seed's SVIC trials, first failures to first balance, as a video.

Runs `rl.experiments.montage` (SVIC with the chapter's settings on one seed, its
learning trials recorded step by step) and writes into the run directory the montage
(a title card before each trial, long trials cut to their first and last seconds),
balancing.gif (the end of the balanced trial), trials.csv, config.json and report.md:
the chapter's Figure 1-4 as a person would watch it.

    python scripts/learning_montage.py --seed 0 --out out/montage
"""

from tqdm import tqdm

import cli
from rl.experiments import montage


def trial_done(bar, record):
    """Counts `record`'s trial; the montage ends at the first balanced one (learning or
    greedy), so that one ends the bar's total, which was the budget."""
    if record.balanced or record.greedy_balanced:
        bar.total = bar.n + 1
    bar.update()


def main(argv=None):
    config, out = cli.parse_config(montage.MontageConfig, __doc__, "out/montage", argv,
                                   describe={"learner": cli.LEARNER_FLAG})
    try:
        with tqdm(total=config.max_trials, desc="trials", unit="trial", leave=False) as bar:
            results = montage.run(config, progress=lambda record: trial_done(bar, record))
    except KeyboardInterrupt:
        raise cli.results_not_written(out) from None
    with tqdm(total=montage.frame_count(results), unit="frame", leave=False) as bar:
        montage.write(results, out, progress=bar.update)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    cli.main_interruptible(main)
