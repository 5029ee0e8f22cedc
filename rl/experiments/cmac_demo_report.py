"""What the CMAC demonstrations (`cmac_demo`) say and draw: the report's sections, the
offsets' sign tests and verdict, and one figure per demonstration."""

import math

import numpy as np

from rl.experiments import common, markdown, summary
from rl.experiments.cmac_fit import grid, target_1d

SIGNIFICANCE = 0.05  # of the offsets' sign tests
GEOMETRY = ("uniform offsets displace every partition along the diagonal, which stretches "
            "their generalization along it (tests/test_cmac.py), and tiles3 uses asymmetric "
            "ones")


def sign_test(wins, losses):
    """Two-sided p-value of the sign test of `wins` against `losses` (ties left out): the
    chance of a split at least this uneven if each pair went either way with probability 1/2."""
    pairs = wins + losses
    tail = sum(math.comb(pairs, k) for k in range(min(wins, losses) + 1))
    return min(1.0, 2 * tail / 2**pairs)


def offsets_cells(curves, at, directions):
    """Per target dimension and sample count: both offsets' mean RMSE, the mean paired gain
    (uniform − asymmetric) / uniform, wins and losses of asymmetric over the (direction,
    seed) pairs, and the sign test's p."""
    cells = []
    for dims in sorted({key[0] for key in curves}):
        for n in at:
            a, u = (np.stack([curves[dims, j, offsets][n] for j in range(directions)])
                    for offsets in ("asymmetric", "uniform"))
            wins, losses = int((a < u).sum()), int((a > u).sum())
            cells.append({"dims": dims, "samples": n, "asymmetric": a.mean(),
                          "uniform": u.mean(), "gain": np.mean(1 - a / u), "wins": wins,
                          "losses": losses, "pairs": a.size, "p": sign_test(wins, losses)})
    return cells


def offsets_verdict(cells):
    """The offsets' conclusion from the measured cells, significance level `SIGNIFICANCE`."""
    def where(group):
        return ", ".join(f"{c['dims']}-D at {c['samples']} samples" for c in group)

    better = [c for c in cells if c["p"] < SIGNIFICANCE and c["wins"] > c["losses"]]
    worse = [c for c in cells if c["p"] < SIGNIFICANCE and c["wins"] < c["losses"]]
    noise = [c for c in cells if c["p"] >= SIGNIFICANCE]
    gains = [c["gain"] for c in cells]
    text = [f"Asymmetric offsets have the lower RMSE in {len(better)} of {len(cells)} rows "
            f"and uniform offsets in {len(worse)}" + (f" ({where(worse)})" if worse else "")
            + f" (sign test, p < {SIGNIFICANCE}); the effect size, the mean gain, lies between "
            f"{min(gains):+.2%} and {max(gains):+.2%} of uniform's RMSE."]
    if noise:
        text.append(f"The difference is within noise (p ≥ {SIGNIFICANCE}) for {where(noise)}.")
    if worse or not better:
        text.append(f"Asymmetric offsets stay the default on geometry, not on these numbers: "
                    f"{GEOMETRY}.")
    else:
        text.append("Asymmetric offsets are the default: they are lower wherever the difference "
                    "is measurable" + ("; where it is within noise the choice rests on "
                                       f"geometry: {GEOMETRY}." if noise else "."))
    return " ".join(text)


def hashed_demonstrations(results):
    """The demonstrations whose storage has fewer elements than regions."""
    hashed = {"the storage sweep": [m < entry["regions"]
                                    for (_, m), entry in results["storage"].items()],
              "vanilla against multiresolution":
                  [not c.collision_free for c in results["multiresolution"]["stack"].levels],
              "the drifting target":
                  [not c.collision_free for c in results["drift"]["stack"].levels]}
    return [name for name, layouts in hashed.items() if any(layouts)]


def _storage_section(config, storage):
    rows = [[m, f"{storage[1, m]['rmse'].mean():.3f} ± {storage[1, m]['rmse'].std():.3f}",
             f"{storage[1, m]['colliding'].mean():.0%}",
             f"{storage[2, m]['rmse'].mean():.3f} ± {storage[2, m]['rmse'].std():.3f}",
             f"{storage[2, m]['colliding'].mean():.0%}"] for m in config.storage]
    return ["### What hashing collisions cost", "",
            f"Resolution {config.resolution_1d} (1-D, {config.samples_1d} samples) and "
            f"{config.resolution_2d}² (2-D, {config.samples_2d} samples).", "",
            markdown.table(["M", "1-D RMSE", "1-D regions sharing", "2-D RMSE",
                            "2-D regions sharing"], rows, align="rrrrr"),
            "", f"Regions: {storage[1, config.storage[0]]['regions']} (1-D), "
            f"{storage[2, config.storage[0]]['regions']} (2-D); at M ≥ regions each has an "
            "element of its own and nothing collides.", "", "![storage sweep](storage.png)", ""]


def _offsets_section(config, offsets):
    cells = offsets_cells(offsets["curves"], offsets["at"], config.offset_directions)
    rows = [[f"{c['dims']}-D", c["samples"], f"{c['asymmetric']:.4f}", f"{c['uniform']:.4f}",
             f"{c['gain']:+.2%}", f"{c['wins']}/{c['pairs']}", f"{c['p']:.2g}"] for c in cells]
    return ["### Offsets: asymmetric against uniform", "",
            f"Plane waves y = sin 2π(k·x) in {config.offset_directions} directions, "
            f"|k| = 1.5; collision-free storage; β = {config.offset_learning_rate}; the same "
            "samples for both offsets. Gain = (uniform − asymmetric RMSE) / uniform, averaged "
            "over the paired (direction, seed) comparisons; asymmetric lower counts them, and "
            "p is the two-sided sign test of its wins against its losses.", "",
            markdown.table(["target", "samples", "asymmetric RMSE", "uniform RMSE", "gain",
                            "asymmetric lower", "p"], rows, align="lrrrrrr"),
            "", offsets_verdict(cells), "", "![offsets](offsets.png)", ""]


def _multiresolution_section(multiresolution):
    staged, parallel = multiresolution["staged"], multiresolution["parallel"]
    shown = multiresolution["at"][::3]
    levels = ", ".join(f"{level.resolution[0]}²" for level in multiresolution["stack"].levels)
    rows = [[name, *(f"{curve[n].mean():.3f}" for n in shown)]
            for name, curve in multiresolution["curves"].items()]
    return ["### Vanilla against multiresolution (2-D)", "",
            f"Levels {levels}; "
            f"staged: {staged.steps_per_level} samples per level, β from "
            f"{staged.initial_learning_rate} to 0; parallel: β_l = "
            f"{parallel.initial_learning_rate}·{parallel.ratio}^l.", "",
            markdown.table(["method", *(f"{n} samples" for n in shown)], rows,
                           align="l" + "r" * len(shown)),
            "", "![multiresolution](multiresolution.png)", ""]


def _drift_section(config, drift):
    curves, end = drift["curves"], drift["end_of_stages"]
    final = max(curves["staged"])
    at_end = min(curves["staged"], key=lambda n: abs(n - end))
    rows = [[name, f"{curve[at_end].mean():.3f}", f"{curve[final].mean():.3f}"]
            for name, curve in curves.items()]
    return ["### A drifting target", "",
            f"y = sin 2π(x − t/{config.drift_period}), 1-D; the staged schedule ends at "
            f"step {end}.", "",
            markdown.table(["method", f"RMSE at step {end}", f"RMSE at step {final}"], rows,
                           align="lrr"),
            "", "![drift](drift.png)", ""]


def _td_section(config, td):
    plan, values, settings = td["plan"], td["values"], td["td"]
    rows = [[state + 1, f"{exact:.3f}", *(f"{v[:, state].mean():.3f} ± {v[:, state].std():.3f}"
                                          for v in values.values())]
            for state, exact in enumerate(plan.values)]
    return ["### TD(0) on the taxicab", "",
            f"Policy {plan.policy.tolist()} (optimal at γ = {settings.discount}), "
            f"{settings.steps} steps, β_t = {settings.learning_rate}·{settings.decay}/"
            f"({settings.decay} + t), {config.td_runs} runs; exact V^η by value determination.",
            "", markdown.table(["state", "exact", *values], rows, align="r" * (2 + len(values)))]


def report(results):
    """The markdown section: one part per demonstration, with its table and figure."""
    config = results["config"]
    hashed = ", ".join(hashed_demonstrations(results)) or "none"
    lines = ["## CMAC approximators", "",
             f"{config.seeds} seeds in lockstep, one weight set each; where storage is hashed "
             f"(fewer elements than regions: {hashed}) each seed has its own hash functions, "
             "elsewhere every region has an element of its own. Samples "
             f"y(x) + N(0, {config.noise}²); RMSE against y on a grid (mean ± std over seeds); "
             f"P = {config.num_partitions} partitions; β = {config.learning_rate} unless stated.",
             "",
             *_storage_section(config, results["storage"]),
             *_offsets_section(config, results["offsets"]),
             *_multiresolution_section(results["multiresolution"]),
             *_drift_section(config, results["drift"]),
             *_td_section(config, results["td"]),
             "", f"Run time {results['seconds']:.0f} s.", ""]
    return "\n".join(lines)


def summary_rows(results):
    """The claims table's rows (`rl.experiments.summary`): section 3's two claims on
    multiresolution CMACs, learning speed and a drifting target, staged against parallel."""
    seeds = results["config"].seeds
    curves = results["multiresolution"]["curves"]
    staged, parallel = curves["multiresolution, staged"], curves["multiresolution, parallel"]
    end = max(staged)
    drift = results["drift"]["curves"]
    final = max(drift["staged"])

    def at(curve, n):
        return f"{curve[n].mean():.3f} ± {curve[n].std():.3f}"

    return [
        summary.row("Multiresolution CMAC: the parallel approach learns somewhat slower "
                    "than the staged", f"staged: RMSE {at(staged, end)} after {end} samples",
                    f"parallel: RMSE {at(parallel, end)}", "mean ± std over seeds (2-D target)",
                    seeds, None, "holds" if parallel[end].mean() > staged[end].mean()
                    else "does not hold"),
        summary.row("Multiresolution CMAC: the staged approach cannot follow a drifting "
                    "target, the parallel can", f"staged: RMSE {at(drift['staged'], final)} "
                    f"at step {final}", f"parallel: RMSE {at(drift['parallel'], final)}",
                    "mean ± std over seeds (1-D drifting target)", seeds, None,
                    "holds" if drift["parallel"][final].mean() < drift["staged"][final].mean()
                    else "does not hold"),
    ]


# -- the figures --------------------------------------------------------------------------


def plot_storage(results, path):
    """RMSE and the share of regions sharing an element against M; seed 0's 1-D fits."""
    plt = common.pyplot()
    config, storage, fits = results["config"], results["storage"], results["fits"]
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for dims, marker in ((1, "o"), (2, "s")):
        means = [storage[dims, m]["rmse"].mean() for m in config.storage]
        spread = [storage[dims, m]["rmse"].std() for m in config.storage]
        axes[0].errorbar(config.storage, means, spread, marker=marker, capsize=3,
                         label=f"{dims}-D ({storage[dims, config.storage[0]]['regions']} regions)")
        axes[1].plot(config.storage, [storage[dims, m]["colliding"].mean() for m in config.storage],
                     marker=marker, label=f"{dims}-D")
    for axis, label in ((axes[0], "test RMSE"), (axes[1], "regions sharing an element")):
        axis.set_xscale("log", base=2)
        axis.set_xlabel("storage elements M")
        axis.set_ylabel(label)
        axis.legend()
        axis.grid(alpha=0.3)
    axes[0].axhline(config.noise, color="gray", ls=":", lw=1)
    axes[0].set_title(
        f"P = {config.num_partitions}, {config.seeds} seeds, β = {config.learning_rate}")
    axes[1].set_title("hash collisions")
    x = grid(1, 1)[0, :, 0]
    axes[2].plot(x, target_1d(x[:, None]), "k", lw=2, label="target")
    for m in (config.storage[0], 64, config.storage[-1]):
        if m in fits:
            axes[2].plot(x, fits[m], label=f"M = {m}")
    axes[2].set_title(f"1-D fits (resolution {config.resolution_1d}, seed 0)")
    axes[2].set_xlabel("x")
    axes[2].legend()
    common.save_figure(figure, path)


def plot_offsets(results, path):
    """Asymmetric offsets' gain over uniform ones per wave direction, 2-D and 3-D."""
    plt = common.pyplot()
    config, offsets = results["config"], results["offsets"]
    curves, directions = offsets["curves"], config.offset_directions
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for axis, dims in zip(axes, (2, 3)):
        for n in offsets["at"]:
            gains = [100 * np.mean(1 - curves[dims, j, "asymmetric"][n]
                                   / curves[dims, j, "uniform"][n]) for j in range(directions)]
            axis.plot(range(directions), gains, marker="o", label=f"{n} samples")
        axis.axhline(0, color="gray", lw=1)
        axis.set_xlabel(f"wave direction j (angle π·j/{directions})" if dims == 2
                        else "wave direction j (random)")
        axis.set_ylabel("error of uniform − asymmetric, % of uniform's")
        axis.set_title(f"{dims}-D plane waves, P = {config.num_partitions}, "
                       f"β = {config.offset_learning_rate}")
        axis.legend()
        axis.grid(alpha=0.3)
    common.save_figure(figure, path)


def plot_multiresolution(results, path):
    """Test RMSE against samples of the vanilla CMAC and both stacks."""
    plt = common.pyplot()
    config, multiresolution = results["config"], results["multiresolution"]
    at = multiresolution["at"]
    figure, axis = plt.subplots(figsize=(6.5, 4.2))
    for name, curve in multiresolution["curves"].items():
        axis.plot(at, [curve[n].mean() for n in at], marker=".", label=name)
    for level in range(1, config.num_levels):
        axis.axvline(level * multiresolution["staged"].steps_per_level, color="gray", ls=":",
                     lw=1)
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("samples")
    axis.set_ylabel("test RMSE")
    axis.set_title("2-D target: levels 2², 4², 8², 16² (dotted: staged level changes)")
    axis.legend()
    axis.grid(alpha=0.3, which="both")
    common.save_figure(figure, path)


def plot_drift(results, path):
    """RMSE against the drifting target over the steps, staged and parallel."""
    plt = common.pyplot()
    config, drift = results["config"], results["drift"]
    figure, axis = plt.subplots(figsize=(6.5, 4.2))
    for name, curve in drift["curves"].items():
        steps_seen = sorted(curve)
        axis.plot(steps_seen, [curve[n].mean() for n in steps_seen], label=name)
    axis.axvline(drift["end_of_stages"], color="gray", ls=":", lw=1, label="staged schedule ends")
    axis.set_xlabel("step t")
    axis.set_ylabel("RMSE against the current target")
    axis.set_title(f"y = sin 2π(x − t/{config.drift_period}): a target that drifts")
    axis.legend()
    axis.grid(alpha=0.3)
    common.save_figure(figure, path)
