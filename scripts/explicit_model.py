"""The explicit-model approach against SVI on the taxicab, over experience.

Runs `rl.experiments.explicit_model` (100 runs of SVI with ξ = 0.85 and, from the same
transitions, an estimated model (ρ̂, R̂) solved by value iteration; each policy's value
loss against the optimum at 40 checkpoints) and writes explicit_model.png, curves.csv,
config.json and report.md into the run directory.
"""

import cli
from rl.experiments import explicit_model


def main(argv=None):
    config, out = cli.parse_config(explicit_model.ExplicitModelConfig, __doc__,
                                   "out/explicit_model", argv)
    return cli.run_experiment(explicit_model, config, out, len(config.checkpoint_steps),
                              "checkpoint")


if __name__ == "__main__":
    cli.main_interruptible(main)
