"""The learners a study (`rl.tune`, `scripts/tune.py`) can tune, each with its config,
its `run_seeds` and its judgements of balance.

    svic      SVICConfig: (a) "learning", the learning trial lasts the time limit;
              (b) "greedy", a greedy trial after it does (`rl.experiments.common`)
    ase_ace   ASEACEConfig on Barto's task: "learning", a trial of balance_steps
              (pole.c's 100,000); "chapter", a trial of the chapter's 600 s
"""

from rl import tune
from rl.ase_ace import ASEACE, ASEACEConfig
from rl.experiments import common
from rl.svic import SVICConfig


def run_ase_ace_seeds(config, seeds):
    """`config` on `seeds`, as `common.run_seeds` does SVIC's: a dict per seed, in order,
    of `ASEACE.summary`'s row, its failures before balance under each judgement (None
    if it never balanced) and its trial records."""
    if not isinstance(config, ASEACEConfig):
        raise TypeError(f"config must be an ASEACEConfig, got {type(config).__name__}")
    learner = ASEACE(config, seeds)
    records = learner.run()
    out = []
    for row in learner.summary():
        row["learning_failures_to_balance"] = (
            row["failures"] if row["balanced_trial"] is not None else None)
        row["chapter_failures_to_balance"] = (
            row["chapter_failures"] if row["chapter_balanced_trial"] is not None else None)
        row["records"] = [r.as_dict() for r in records if r.seed == row["seed"]]
        out.append(row)
    return out


EXPERIMENTS = {
    "svic": tune.Experiment("svic", SVICConfig, common.run_seeds,
                            {"learning": "learning_failures_to_balance",
                             "greedy": "greedy_failures_to_balance"}),
    "ase_ace": tune.Experiment("ase_ace", ASEACEConfig, run_ase_ace_seeds,
                               {"learning": "learning_failures_to_balance",
                                "chapter": "chapter_failures_to_balance"}),
}
