"""Where a cart-pole controller comes from, by name: the command-line scripts that
run one (rendering, watching) take the same `--controller` values.

    policy = controllers.load("runs/svic", seed=3)      # a trained seed's greedy policy
    policy = controllers.load("bang-bang")               # tasks.controllers.BangBang
    policy = controllers.load("random", seed=0)          # uniformly random actions
"""

import json
import pathlib

from rl.svic.policy_files import CHECKPOINT, POLICIES, load_policies
from rl.svic import SVIC
from tasks import checks
from tasks.controllers import BangBang, RandomActions

BUILT_IN = ("bang-bang", "random")


def load(source, seed=None):
    """A policy callable on cart-pole observations.

    Args:
      source: "bang-bang", "random", or a trained SVIC run: its run directory (its
        policies, else its last checkpoint), a policies.json or a checkpoint.json.
      seed: for a trained run, which of its seeds (default: its first); for
        "random", the action stream's seed (default 0); unused by "bang-bang".

    Raises:
      ValueError: for a source that is neither built in nor a readable run, or a seed
        the run did not train, naming it.
    """
    if seed is not None:
        checks.check_seed("seed", seed)
    if source == "bang-bang":
        return BangBang()
    if source == "random":
        return RandomActions(0 if seed is None else seed)
    if not isinstance(source, (str, pathlib.Path)):
        raise TypeError(f"source must be a name or a path, got {source!r}")
    policies = _trained(pathlib.Path(source))
    if seed is None:
        return next(iter(policies.values()))
    if seed not in policies:
        raise ValueError(f"{source} holds no policy of seed {seed}; its seeds are "
                         f"{sorted(policies)}")
    return policies[seed]


def _trained(path):
    """{seed: GreedyPolicy} of the run at `path` (a directory or a bundle's JSON)."""
    if path.is_dir():
        for name in (POLICIES, CHECKPOINT):
            if (path / f"{name}.json").exists():
                return _trained(path / f"{name}.json")
        raise ValueError(f"{path} holds neither {POLICIES}.json nor "
                         f"{CHECKPOINT}.json; give --controller one of "
                         f"{list(BUILT_IN)} or a training run")
    if not path.exists():
        raise ValueError(f"controller {str(path)!r} is neither one of {list(BUILT_IN)} "
                         "nor an existing run directory or .json file")
    try:
        kind = json.loads(path.read_text()).get("kind")
    except (OSError, ValueError, AttributeError) as error:
        raise ValueError(f"{path} is not a saved run: {error}") from None
    if kind == "SVIC":
        learner = SVIC.load(path)
        return {seed: learner.policy(run) for run, seed in enumerate(learner.seeds)}
    return load_policies(path)
