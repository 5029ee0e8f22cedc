"""What the taxicab experiments share: Howard's taxicab with its exact optimum, and SVI
(Figure 1-1) on it, many runs in one batch."""

import tasks
from rl.tabular import planning
from rl.tabular.svi import SVI, SVIConfig

MAX_RUNS = 1 << 16  # runs in one batch: SVI holds 32 KiB of draws per run


def solved(discount, task="taxicab"):
    """(env, plan): Howard's `task` and its policy iteration at γ = `discount`."""
    env = tasks.load("howard", task)
    return env, planning.policy_iteration(env.transitions, env.rewards, discount,
                                          env.available)


def svi(env, config, greedy_probability, **options):
    """SVI on `env` with `config`'s discount γ, learning rate β and seed, and ξ =
    `greedy_probability` (one per run, or one for `num_runs` runs in `options`)."""
    return SVI(env.transitions, env.rewards, env.available,
               greedy_probability=greedy_probability, seed=config.seed,
               config=SVIConfig(discount=config.discount, learning_rate=config.learning_rate),
               **options)
