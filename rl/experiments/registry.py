"""The experiments a sweep (`rl.sweep`) runs by name: "svi" (SVI's policy stabilization,
Figure 1-2), "svic" (SVIC's failures before balance) and "cmac" (a CMAC fit).

    from rl.experiments.registry import EXPERIMENTS
    spec = rl.sweep.Sweep.from_toml("study.toml", EXPERIMENTS)
"""

from rl.experiments import cmac_fit, common, stabilization
from rl.svic import SVICConfig
from rl.sweep import Experiment

EXPERIMENTS = {experiment.name: experiment for experiment in (
    Experiment("svi", stabilization.StabilizationConfig, stabilization.run_seeds,
               {"time": "policy stabilization time [iterations]"}),
    Experiment("svic", SVICConfig, common.run_seeds,
               {"learning_failures_to_balance":
                "failures before (a) the learning trial lasts the time limit",
                "greedy_failures_to_balance":
                "failures before (b) a greedy trial lasts the time limit"}),
    Experiment("cmac", cmac_fit.CMACFitConfig, cmac_fit.run_seeds, {"rmse": "test RMSE"}),
)}
