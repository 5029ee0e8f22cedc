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
    sb3       Stable-Baselines3's PPO or DQN: "solved", the simulated seconds of experience
              until its deterministic policy lasts the limit from 95% of unseen starts
              (`baselines.run_seeds`; needs the baselines extra to run)

    from rl.experiments.registry import EXPERIMENTS
    spec = rl.runners.sweep.Sweep.from_toml("study.toml", EXPERIMENTS)
"""

from rl.ase_ace import ASEACEConfig
from rl.runners.experiment import Experiment
from rl.experiments import baselines, barto, cmac_fit, common, reinforcement, stabilization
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
    Experiment("sb3", baselines.BaselinesConfig, baselines.run_seeds,
               {"seconds_to_solve": "simulated seconds of experience until the deterministic "
                                    "policy lasts the limit from 95% of unseen starts",
                "failures_to_solve": "failed training episodes until then",
                "first_lasted_failures": "failures before a training episode lasted the limit"},
               judgements={"solved": "seconds_to_solve"}, budget="total_steps",
               censors={"solved": (baselines.BaselinesConfig.budget_seconds, "s")}),
)}
TUNABLE = {name: experiment for name, experiment in EXPERIMENTS.items()
           if experiment.judgements}
