"""A trained SVIC run's greedy policies η on disk, and the names of the bundles a run
directory holds (`rl.experiments.training` writes them; `rl.controllers` reads them).

    run_dir/checkpoint.json    the learner's checkpoint (with its .npz)
    run_dir/policies.json      the greedy policies: CMAC weights per seed (with its .npz)

    save_policies(run_dir / POLICIES, learner)
    policies = load_policies(run_dir / POLICIES)     # {seed: GreedyPolicy}
"""

from rl import io
from rl.svic import GreedyPolicy, SVICConfig, cmac_weights

CHECKPOINT = "checkpoint"
POLICIES = "policies"
KIND = "SVIC policies"


def save_policies(path, learner):
    """The greedy policy of every seed (its CMACs' weights) as an `rl.io` bundle."""
    return io.save_bundle(path, {"kind": KIND, "config": learner.config.to_dict(),
                                 "seeds": list(learner.seeds)},
                          {"weights": cmac_weights(learner.cmac)})


def load_policies(path):
    """The policies `save_policies` wrote: {seed: GreedyPolicy}."""
    metadata, arrays = io.load_bundle(path)
    if metadata.get("kind") != KIND:
        raise ValueError(f"{path}: field 'kind' must be {KIND!r}, "
                         f"got {metadata.get('kind')!r}")
    config = SVICConfig.from_dict(metadata["config"])
    weights = arrays["weights"]
    return {seed: GreedyPolicy(config, weights[..., i, :, :])
            for i, seed in enumerate(metadata["seeds"])}
