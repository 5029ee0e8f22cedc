"""SVIC parameter study: each setting varied against the chapter's, failures to balance.

Runs `rl.experiments.svic_study` on seeds 1000-1031 (never Figure 1-4's) and writes
into the run directory: study.csv (one row per variant), trials.csv (one row per
trial, seed and variant), svic_study.png, variants.json, config.json and report.md.
"""

import cli
from rl.experiments import svic_study


def main(argv=None):
    names = [variant[0] for variant in svic_study.available_variants()]
    config, out = cli.parse_config(svic_study.StudyConfig, __doc__, "out/svic_study", argv,
                                   describe={"variants": (
                                       "comma-separated variant names, e.g. "
                                       "'defaults,trace 0.8'", f"all {len(names)}: "
                                       f"{'; '.join(names)}")})
    return cli.run_experiment(svic_study, config, out, len(config.selected()), "variant")


if __name__ == "__main__":
    cli.main_interruptible(main)
