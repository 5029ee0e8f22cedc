"""The lab's experiments by name, for the runners: a sweep (`rl.runners.sweep`) runs any of
them; a study (`rl.tune`) tunes those with judgements (`TUNABLE`).

    svi       SVI's policy stabilization (Figure 1-2)
    svic      SVIC's failures before balance: (a) "learning", the learning trial lasts the
              time limit; (b) "greedy", a greedy trial after it does (`common.run_seeds`);
              "learning_seconds", "greedy_seconds": the simulated seconds of learning
              before balance under each (censored at max_trials × time_limit)
    svic_goal SVIC on the goal task: "learned", the trial by which 8 of the last 10
              trials reached the goal (`reinforcement.goal_run_seeds`)
    cmac      a CMAC fit's test RMSE
    ase_ace   ASE/ACE on Barto's task: "learning", a trial of balance_steps (pole.c's
              100,000); "chapter", a trial of the chapter's 600 s (`barto.run_seeds`)

    from rl.experiments.registry import EXPERIMENTS
    spec = rl.runners.sweep.Sweep.from_toml("study.toml", EXPERIMENTS)
"""

from rl.ase_ace import ASEACEConfig
from rl.runners.experiment import Experiment
from rl.experiments import barto, cmac_fit, common, reinforcement, stabilization
from rl.svic import SVICConfig

EXPERIMENTS = {experiment.name: experiment for experiment in (
    Experiment("svi", stabilization.StabilizationConfig, stabilization.run_seeds,
               {"time": "policy stabilization time [iterations]"}),
    Experiment("svic", SVICConfig, common.run_seeds,
               {"learning_failures_to_balance":
                "failures before (a) the learning trial lasts the time limit",
                "greedy_failures_to_balance":
                "failures before (b) a greedy trial lasts the time limit",
                "learning_seconds_to_balance":
                "simulated seconds of learning before (a) the learning trial lasts the "
                "time limit",
                "greedy_seconds_to_balance":
                "simulated seconds of learning before (b) a greedy trial lasts the "
                "time limit"},
               judgements={"learning": "learning_failures_to_balance",
                           "greedy": "greedy_failures_to_balance",
                           "learning_seconds": "learning_seconds_to_balance",
                           "greedy_seconds": "greedy_seconds_to_balance"},
               censors={"learning_seconds": (common.simulated_budget, "s"),
                        "greedy_seconds": (common.simulated_budget, "s")}),
    Experiment("svic_goal", SVICConfig, reinforcement.goal_run_seeds,
               {"trials_to_learn": "trials until 8 of the last 10 reach the goal",
                "failures_to_learn": "failures before 8 of the last 10 trials reach the goal"},
               judgements={"learned": "trials_to_learn"}),
    Experiment("cmac", cmac_fit.CMACFitConfig, cmac_fit.run_seeds, {"rmse": "test RMSE"}),
    Experiment("ase_ace", ASEACEConfig, barto.run_seeds,
               {"learning_failures_to_balance":
                "failures before a trial lasts balance_steps (pole.c's 100,000)",
                "chapter_failures_to_balance":
                "failures before a trial lasts the chapter's 600 s"},
               judgements={"learning": "learning_failures_to_balance",
                           "chapter": "chapter_failures_to_balance"}),
)}
TUNABLE = {name: experiment for name, experiment in EXPERIMENTS.items()
           if experiment.judgements}
