"""Policy stabilization of SVI on Howard's taxicab (Figure 1-2), one configuration on
many seeds.

SVI (Figure 1-1) runs B seeds in lockstep; a run's policy stabilization time is the
iteration at which its greedy policy η first takes a value that then holds for
`window` iterations. `measure` is the experiment's core, shared with
`rl.experiments.figure_1_2`; `run_seeds` is one job of a sweep (`rl.runners.sweep`).

    results = run_seeds(StabilizationConfig(greedy_probability=0.5), seeds=range(100))
    results[0]["time"]       # seed 0's stabilization time (None: never within the steps)
"""

import dataclasses

import tasks
from rl.tabular import planning
from rl.tabular.metrics import PolicyStabilization, policy_matches
from rl.tabular.svi import SVI, SVIConfig
from tasks.checks import check_count, is_real

CHUNK = 1024    # iterations between progress reports


@dataclasses.dataclass(frozen=True)
class StabilizationConfig:
    """One point of Figure 1-2; defaults are the chapter's (ξ = 0.85, γ = 0.4, β = 0.1).

    Attributes:
      greedy_probability: ξ (exploration 1 − ξ).
      discount: γ; learning_rate: β.
      steps: SVI iterations; window: iterations a policy must hold to be stable.
    """

    greedy_probability: float = 0.85
    discount: float = 0.4
    learning_rate: float = 0.1
    steps: int = 20_000
    window: int = 500

    def __post_init__(self):
        if not (is_real(self.greedy_probability) and 0 <= self.greedy_probability <= 1):
            raise ValueError(f"greedy_probability ξ must lie in [0, 1], got "
                             f"{self.greedy_probability!r}")
        SVIConfig(discount=self.discount, learning_rate=self.learning_rate)
        check_count("window", self.window)
        check_count("steps", self.steps, minimum=self.window)


def measure(learner, optimal, steps, window, progress=None):
    """Runs `learner` (an `SVI`) for `steps` iterations, watching its policies.

    Returns:
      a dict of per-run arrays: stabilized, time, stable_policy, stable_optimal
      (the earliest stable policy is `optimal`), final_policy, final_optimal.
      `progress`, if given, is called with the iterations of each chunk.
    """
    stabilization = PolicyStabilization(learner.policy, window=window)
    for start in range(0, steps, CHUNK):
        chunk = min(CHUNK, steps - start)
        learner.run(chunk, observers=[stabilization])
        if progress is not None:
            progress(chunk)
    return {
        "stabilized": stabilization.stabilized,
        "time": stabilization.time,
        "stable_policy": stabilization.policy,
        "stable_optimal": stabilization.stabilized & policy_matches(stabilization.policy,
                                                                     optimal),
        "final_policy": learner.policy,
        "final_optimal": policy_matches(learner.policy, optimal),
    }


def run_seeds(config, seeds):
    """`config` on `seeds` (one run each, one batch): a dict per seed, in order, with its
    stabilization time (None if never stable), whether its earliest stable policy and
    its final policy are optimal."""
    if not isinstance(config, StabilizationConfig):
        raise TypeError(f"config must be a StabilizationConfig, got {type(config).__name__}")
    seeds = [check_count("seed", s, minimum=0) for s in seeds]
    env = tasks.load("howard", "taxicab")
    optimal = planning.policy_iteration(env.transitions, env.rewards, config.discount,
                                        env.available).policy
    learner = SVI(env.transitions, env.rewards, env.available,
                  greedy_probability=config.greedy_probability, seed=seeds,
                  config=SVIConfig(discount=config.discount, learning_rate=config.learning_rate))
    out = measure(learner, optimal, config.steps, config.window)
    return [{"seed": seed,
             "time": int(out["time"][i]) if out["stabilized"][i] else None,
             "stable_optimal": bool(out["stable_optimal"][i]),
             "final_optimal": bool(out["final_optimal"][i])}
            for i, seed in enumerate(seeds)]
