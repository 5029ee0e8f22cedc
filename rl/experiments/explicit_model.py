"""The explicit-model approach against SVI on the taxicab, over experience (section 3).

Both learn from the same transitions: B runs of SVI (ξ = 0.85, the chapter's 15%
exploration) and, from the counts of what those runs experienced, an estimated model
(ρ̂, R̂) solved by value iteration (`rl.tabular.explicit_model.ModelEstimate`). At checkpoints
spaced geometrically in experience, each policy η's error is its value loss against the
optimum, mean over states of V*(x) − V^η(x), and whether it is the optimal policy.

    results = run(ExplicitModelConfig(runs=5, steps=3000, checkpoints=5))
    write(results, "out/explicit_model")     # curves.csv, explicit_model.png, report.md
"""

import dataclasses
import pathlib

import numpy as np

from rl.common import io
from rl.tabular import planning
from rl.experiments import common, markdown, summary, taxicab
from rl.tabular.explicit_model import ModelEstimate
from rl.tabular.metrics import policy_matches
from rl.tabular.svi import SVIConfig
from tasks.checks import check_count, is_real

CURVES = ("svi_loss", "model_loss", "svi_optimal", "model_optimal")
LEARNERS = (("svi", "SVI (direct)", "C0"), ("model", "explicit model", "C1"))
FIRST_CHECKPOINT = 10     # transitions per run at the first checkpoint
SHARE = 0.9               # the report: when this share of runs holds the optimal policy


@dataclasses.dataclass(frozen=True)
class ExplicitModelConfig:
    """The comparison; defaults are the chapter's taxicab settings.

    Attributes:
      discount: γ; learning_rate: β (SVI's); greedy_probability: ξ.
      runs: B, in one batch; steps: transitions per run.
      checkpoints: checkpoints from 10 transitions to `steps`, geometrically spaced
        (fewer where two round to the same step).
      seed: the batch's seed.
    """

    discount: float = 0.4
    learning_rate: float = 0.1
    greedy_probability: float = 0.85
    runs: int = 100
    steps: int = 20_000
    checkpoints: int = 40
    seed: int = 0

    def __post_init__(self):
        SVIConfig(discount=self.discount, learning_rate=self.learning_rate)
        if not is_real(self.greedy_probability) or not 0 <= self.greedy_probability <= 1:
            raise ValueError(f"greedy_probability must lie in [0, 1], "
                             f"got {self.greedy_probability!r}")
        check_count("runs", self.runs, maximum=taxicab.MAX_RUNS)
        check_count("checkpoints", self.checkpoints, minimum=2)
        check_count("steps", self.steps, minimum=self.checkpoints)
        check_count("seed", self.seed, minimum=0)

    @property
    def checkpoint_steps(self):
        """The checkpoints, in transitions per run."""
        return np.unique(np.geomspace(FIRST_CHECKPOINT, self.steps,
                                      self.checkpoints).astype(int))


def value_loss(env, policies, discount, optimal_values):
    """Mean over states of V*(x) − V^η(x), one per policy."""
    return np.array([
        np.mean(optimal_values - planning.value_determination(
            env.transitions, env.rewards, policy, discount, env.available))
        for policy in policies])


def run(config, progress=None):
    """Runs SVI and the model estimate side by side; returns a dict of results.

    Args:
      config: an `ExplicitModelConfig`.
      progress: None, or a callable on each checkpoint (transitions per run) as it is done.

    Returns:
      {"config", "checkpoints", "curves"}: curves maps each of `CURVES` to an array
      (checkpoints, runs) of value losses or of whether the policy is optimal.
    """
    if not isinstance(config, ExplicitModelConfig):
        raise TypeError(f"config must be an ExplicitModelConfig, got {type(config).__name__}")
    env, optimum = taxicab.solved(config.discount)
    learner = taxicab.svi(env, config, config.greedy_probability, num_runs=config.runs)
    model = ModelEstimate(config.runs, env.num_states, env.num_actions)
    checkpoints = config.checkpoint_steps
    curves = {name: [] for name in CURVES}
    for checkpoint in checkpoints:
        learner.run(int(checkpoint) - learner.steps, observers=[model])
        for name, policies in (("svi", learner.policy),
                               ("model", model.plan(config.discount, env.available))):
            curves[f"{name}_loss"].append(
                value_loss(env, policies, config.discount, optimum.values))
            curves[f"{name}_optimal"].append(policy_matches(policies, optimum.policy))
        if progress is not None:
            progress(int(checkpoint))
    return {"config": config, "checkpoints": checkpoints,
            "curves": {name: np.array(value) for name, value in curves.items()}}


def plot(results, path):
    """Value loss (mean and interquartile band) and the share of optimal runs against
    experience, both learners."""
    plt = common.pyplot()
    config, checkpoints, curves = results["config"], results["checkpoints"], results["curves"]
    fig, (loss, share) = plt.subplots(1, 2, figsize=(10, 4))
    for name, label, color in LEARNERS:
        values = curves[f"{name}_loss"]
        loss.plot(checkpoints, values.mean(axis=1), color=color, label=f"{label}, mean")
        loss.fill_between(checkpoints, np.percentile(values, 25, axis=1),
                          np.percentile(values, 75, axis=1), color=color, alpha=0.2)
        share.plot(checkpoints, 100 * curves[f"{name}_optimal"].mean(axis=1), color=color,
                   label=label)
    loss.set_xscale("log")
    loss.set_yscale("symlog", linthresh=1e-2)
    loss.set_ylim(bottom=0)
    loss.set_xlabel("experience (transitions per run)")
    loss.set_ylabel("value loss, mean over states of V* − V^η")
    loss.legend(fontsize=8)
    share.set_xscale("log")
    share.set_xlabel("experience (transitions per run)")
    share.set_ylabel("runs whose policy is optimal (%)")
    share.set_ylim(-3, 103)
    share.legend(fontsize=8)
    fig.suptitle(f"Explicit model vs SVI on the taxicab: γ = {config.discount}, "
                 f"ξ = {config.greedy_probability}, {config.runs} runs", fontsize=10)
    common.save_figure(fig, path)


def first_reaching(checkpoints, shares, level):
    """The first checkpoint at which `shares` reaches `level`, as report text."""
    hit = np.flatnonzero(shares >= level)
    return f"{checkpoints[hit[0]]}" if hit.size else f"not within {checkpoints[-1]}"


def report(results):
    """The markdown section: both learners' loss and share optimal over experience."""
    config, checkpoints, curves = results["config"], results["checkpoints"], results["curves"]
    svi_share = curves["svi_optimal"].mean(axis=1)
    model_share = curves["model_optimal"].mean(axis=1)
    table = markdown.table(
        ["transitions per run", "SVI: value loss", "SVI: optimal", "explicit model: value loss",
         "explicit model: optimal"],
        [[c, f"{curves['svi_loss'][i].mean():.4f}", f"{100 * svi_share[i]:.0f}%",
          f"{curves['model_loss'][i].mean():.4f}", f"{100 * model_share[i]:.0f}%"]
         for i, c in enumerate(checkpoints) if i % 4 == 0 or i == len(checkpoints) - 1])
    return f"""## Explicit model against SVI (section 3)

{config.runs} runs of SVI (γ = {config.discount}, β = {config.learning_rate},
ξ = {config.greedy_probability}) and, from the same transitions, the explicit-model approach:
ρ̂ and R̂ estimated from counts and solved by value iteration (untried pairs planned as a stay
with reward 0). Error of a policy η: mean over states of V*(x) − V^η(x).

![explicit model vs SVI](explicit_model.png)

{table}

{SHARE:.0%} of runs hold the optimal policy after {first_reaching(checkpoints, model_share, SHARE)}
transitions with the explicit model and after {first_reaching(checkpoints, svi_share, SHARE)} with SVI.
At {checkpoints[-1]} transitions: explicit model optimal in {100 * model_share[-1]:.0f}% of runs
(mean loss {curves['model_loss'][-1].mean():.4f}), SVI in {100 * svi_share[-1]:.0f}% (mean loss
{curves['svi_loss'][-1].mean():.4f}).
"""


def summary_rows(results):
    """The claims table's row (`rl.experiments.summary`): the transitions each approach
    needs before `SHARE` of the runs hold the optimal policy, from the same experience."""
    config, checkpoints, curves = results["config"], results["checkpoints"], results["curves"]
    shares = {name: curves[f"{name}_optimal"].mean(axis=1) for name in ("svi", "model")}
    hits = {name: np.flatnonzero(share >= SHARE) for name, share in shares.items()}
    first = {name: checkpoints[hit[0]] if hit.size else np.inf for name, hit in hits.items()}
    verdict = ("the explicit model first" if first["model"] < first["svi"] else
               "SVI first" if first["svi"] < first["model"] else
               "neither within the budget" if np.isinf(first["svi"]) else "together")
    return [summary.row(
        f"Explicit model against SVI (section 3): transitions per run until {SHARE:.0%} of "
        "runs hold the optimal policy",
        f"SVI (direct) on the same transitions: {first_reaching(checkpoints, shares['svi'], SHARE)}",
        f"explicit model: {first_reaching(checkpoints, shares['model'], SHARE)}",
        f"at {checkpoints[-1]} transitions optimal: explicit model {shares['model'][-1]:.0%}, "
        f"SVI {shares['svi'][-1]:.0%} of runs", config.runs, None, verdict)]


def write(results, out):
    """Writes curves.csv (the mean of each curve per checkpoint), explicit_model.png,
    summary.json and report.md into `out`; returns it."""
    out = pathlib.Path(out)
    curves = results["curves"]
    io.write_csv_atomic(out / "curves.csv", ["transitions", *curves], [
        [int(c), *(f"{curves[name][i].mean():.6g}" for name in curves)]
        for i, c in enumerate(results["checkpoints"])])
    plot(results, out / "explicit_model.png")
    summary.write(summary_rows(results), out)
    io.write_text_atomic(out / "report.md", report(results))
    return out
