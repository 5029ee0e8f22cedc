"""CMAC demonstrations: hashing collisions, offsets, multiresolution, drift, TD(0).

    python scripts/cmac_demo.py                             # the defaults
    python scripts/cmac_demo.py --seeds 2 --out runs/cmac   # any setting, another directory

Runs `rl.experiments.cmac_demo` (each demonstration on B seeds in lockstep, one CMAC
weight set per seed; noisy samples y'(x) = y(x) + v, RMSE against y on a grid) and
writes into the run directory: config.json, one CSV of metrics per demonstration, PNG
figures and report.md (a section for out/REPORT.md), which it also prints.
"""

import cli
from rl.experiments import cmac_demo


def main(argv=None):
    """Runs every demonstration into `--out`; returns the run directory."""
    config, out = cli.parse_config(cmac_demo.DemoConfig, __doc__, "out/cmac_demo", argv)
    cli.run_experiment(cmac_demo, config, out, config.total_steps, "step", counts=True)
    print((out / "report.md").read_text())
    return out


if __name__ == "__main__":
    cli.main_interruptible(main)
