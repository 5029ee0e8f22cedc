"""ASE/ACE beside SVIC on Barto's task (±2.4 m, ±10 N, balanced at 100,000 steps).

Runs `rl.experiments.barto` (ASE/ACE, SVIC over (θ, θ̇, ẋ) and over (θ, θ̇, ẋ, x) — the
tuned preset "barto" where it exists — and the fitted model's LQR, seeds 0-63, at most
100 trials each; `--integrators rk4,euler` adds the 1983 explicit Euler integration) and writes into the run directory: trials.csv, seeds.csv, learners.json,
ecdf.png, curve.png, config.json and report.md.
"""

import cli
from rl.experiments import barto


def main(argv=None):
    config, out = cli.parse_config(barto.BartoConfig, __doc__, "out/barto", argv, describe={
        "integrators": f"comma-separated, of {', '.join(barto.INTEGRATORS)}, e.g. rk4,euler",
        "learners": (f"comma-separated, of {', '.join(barto.LEARNER_KEYS)}, e.g. ase_ace,lqr",
                     "all of them")})
    return cli.run_experiment(barto, config, out, len(config.jobs()), "run")


if __name__ == "__main__":
    cli.main_interruptible(main)
