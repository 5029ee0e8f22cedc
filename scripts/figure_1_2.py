"""Figure 1-2: policy stabilization time against exploration on Howard's taxicab.

Runs `rl.experiments.figure_1_2` (SVI with γ = 0.4 and β = 0.1, exploration 1 - ξ on a
grid from 0 to 1, 100 runs per point in one batch; a run's policy stabilization time is
the iteration at which its greedy policy first takes a value that then holds for 500
iterations) and writes into the run directory: figure_1_2.png, runs.csv (one row per
run), config.json and report.md, which checks the chapter's claims against the
measurements.
"""

import cli
from rl.experiments import figure_1_2


def main(argv=None):
    config, out = cli.parse_config(figure_1_2.Figure12Config, __doc__, "out/figure_1_2", argv)
    return cli.run_experiment(figure_1_2, config, out, config.steps, "step", counts=True)


if __name__ == "__main__":
    cli.main_interruptible(main)
