"""The explicit-model controller on Barto's task and the chapter's: failures before balance.

Runs `rl.experiments.model_control` (per seed, per action, a least-squares affine model
of the seed's own transitions, controlled by the LQR of the linear model it gives or by a
lookahead with the LQR value as terminal cost; seeds 0-63, at most 100 trials each, on
Barto's task, the chapter's and the chapter's on a ±2.4 m track) and writes into the run
directory: trials.csv, seeds.csv, learners.json, ecdf.png, config.json and report.md.
"""

import cli
from rl.experiments import model_control


def main(argv=None):
    config, out = cli.parse_config(
        model_control.ModelControlExperimentConfig, __doc__, "out/model_control", argv,
        describe={"learner": ("a JSON object of ModelControlConfig fields to change, e.g. "
                              "'{\"ridge\": 0.001}'", "{}, ModelControlConfig's defaults")})
    return cli.run_experiment(model_control, config, out, len(config.jobs()), "run")


if __name__ == "__main__":
    cli.main_interruptible(main)
