"""The explicit-model approach against SVI on the taxicab, over experience.

Both learn from the same transitions: B runs of SVI (ξ = 0.85, the chapter's 15%
exploration) and, from the counts of what those runs experienced, an estimated
model (ρ̂, R̂) solved by value iteration (section 3). At checkpoints, each
policy's error is its value loss against the optimum, mean over states of
V*(x) - V^η(x), and whether it is the optimal policy. Writes explicit_model.png,
curves.csv, config.json and report.md into the run directory.
"""

import dataclasses

import numpy as np
from tqdm import tqdm

import cli
import tasks
from rl import io, planning
from rl.explicit_model import ModelEstimate
from rl.metrics import policy_matches
from tasks.checks import check_count, is_real
from rl.svi import SVI, SVIConfig


MAX_RUNS = 1 << 16  # runs in one batch: SVI holds 32 KiB of draws per run


@dataclasses.dataclass(frozen=True)
class ExplicitModelConfig:
    """The comparison; defaults are the chapter's taxicab settings."""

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
        check_count("runs", self.runs, maximum=MAX_RUNS)
        check_count("checkpoints", self.checkpoints, minimum=2)
        check_count("steps", self.steps, minimum=self.checkpoints)
        check_count("seed", self.seed, minimum=0)


def value_loss(env, policies, discount, optimal_values):
    """Mean over states of V*(x) - V^η(x), one per policy."""
    return np.array([
        np.mean(optimal_values - planning.value_determination(
            env.transitions, env.rewards, policy, discount, env.available))
        for policy in policies])


def run(config):
    env = tasks.load("howard", "taxicab")
    optimum = planning.policy_iteration(env.transitions, env.rewards, config.discount,
                                        env.available)
    learner = SVI(env.transitions, env.rewards, env.available,
                  greedy_probability=config.greedy_probability, seed=config.seed,
                  num_runs=config.runs,
                  config=SVIConfig(discount=config.discount, learning_rate=config.learning_rate))
    model = ModelEstimate(config.runs, env.num_states, env.num_actions)
    checkpoints = np.unique(np.geomspace(10, config.steps, config.checkpoints).astype(int))
    curves = {name: [] for name in ("svi_loss", "model_loss", "svi_optimal", "model_optimal")}
    for checkpoint in tqdm(checkpoints, desc="explicit model vs SVI", unit="checkpoint"):
        learner.run(int(checkpoint) - learner.steps, observers=[model])
        for name, policies in (("svi", learner.policy),
                               ("model", model.plan(config.discount, env.available))):
            curves[f"{name}_loss"].append(
                value_loss(env, policies, config.discount, optimum.values))
            curves[f"{name}_optimal"].append(policy_matches(policies, optimum.policy))
    return checkpoints, {name: np.array(value) for name, value in curves.items()}


def plot(config, checkpoints, curves, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (loss, share) = plt.subplots(1, 2, figsize=(10, 4))
    for name, label, color in (("svi", "SVI (direct)", "C0"), ("model", "explicit model", "C1")):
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
    fig.tight_layout()
    io.write_figure_atomic(path, fig)
    plt.close(fig)


def first_reaching(checkpoints, shares, level):
    hit = np.flatnonzero(shares >= level)
    return f"{checkpoints[hit[0]]}" if hit.size else f"not within {checkpoints[-1]}"


def main(argv=None):
    config, out = cli.parse_config(ExplicitModelConfig, __doc__, "out/explicit_model", argv)
    checkpoints, curves = run(config)
    io.write_csv_atomic(out / "curves.csv", ["transitions", *curves], [
        [int(c), *(f"{curves[name][i].mean():.6g}" for name in curves)]
        for i, c in enumerate(checkpoints)])
    plot(config, checkpoints, curves, out / "explicit_model.png")
    svi_share = curves["svi_optimal"].mean(axis=1)
    model_share = curves["model_optimal"].mean(axis=1)
    report = f"""## Explicit model against SVI (section 3)

{config.runs} runs of SVI (γ = {config.discount}, β = {config.learning_rate},
ξ = {config.greedy_probability}) and, from the same transitions, the explicit-model approach:
ρ̂ and R̂ estimated from counts and solved by value iteration (untried pairs planned as a stay
with reward 0). Error of a policy η: mean over states of V*(x) − V^η(x).

![explicit model vs SVI](explicit_model.png)

| transitions per run | SVI: value loss | SVI: optimal | explicit model: value loss | explicit model: optimal |
|---|---|---|---|---|
""" + "\n".join(
        f"| {c} | {curves['svi_loss'][i].mean():.4f} | {100 * svi_share[i]:.0f}% "
        f"| {curves['model_loss'][i].mean():.4f} | {100 * model_share[i]:.0f}% |"
        for i, c in enumerate(checkpoints) if i % 4 == 0 or i == len(checkpoints) - 1) + f"""

90% of runs hold the optimal policy after {first_reaching(checkpoints, model_share, 0.9)}
transitions with the explicit model and after {first_reaching(checkpoints, svi_share, 0.9)} with SVI.
At {checkpoints[-1]} transitions: explicit model optimal in {100 * model_share[-1]:.0f}% of runs
(mean loss {curves['model_loss'][-1].mean():.4f}), SVI in {100 * svi_share[-1]:.0f}% (mean loss
{curves['svi_loss'][-1].mean():.4f}).
"""
    io.write_text_atomic(out / "report.md", report)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
