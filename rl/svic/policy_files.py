"""A trained SVIC run's greedy policies η on disk, and the names of the bundles a run
directory holds (`rl.experiments.training` writes them; `rl.svic.controllers` reads them).

    run_dir/checkpoint.json    the learner's checkpoint (with its .npz)
    run_dir/policies.json      the final greedy policies: CMAC weights per seed (with its .npz)
    run_dir/kept.json          each seed's greedy policy at its first balanced judgement

    save_policies(run_dir / POLICIES, learner)
    policies = load_policies(run_dir / POLICIES)     # {seed: GreedyPolicy}
    kept = KeptPolicies.load(run_dir / KEPT)         # kept.policy_set("greedy"): a PolicySet

Weights are laid out as `rl.svic.cmac_weights` reads a learner's: the seed axis is
the third from last, (B, K, M), or (L, B, K, M) by level.
"""

import typing

import numpy as np

from rl.common import io
from rl.svic import GreedyPolicy, SVICConfig, cmac_weights
from tasks.checks import check_seeds, is_integer

CHECKPOINT = "checkpoint"
POLICIES = "policies"
KEPT = "kept"
KIND = "SVIC policies"
KEPT_KIND = "SVIC kept policies"
# the judgements of balance, by the TrialRecord field that shows them
JUDGEMENT_FIELDS = {"greedy": "greedy_balanced", "learning": "balanced"}
JUDGEMENT_LETTERS = {"greedy": "b", "learning": "a"}


class PolicySet(typing.NamedTuple):
    """The greedy policies of some seeds of one configuration: `weights[..., i, :, :]`
    is seed `seeds[i]`'s CMACs."""

    config: SVICConfig
    seeds: tuple
    weights: np.ndarray

    def policy(self, seed):
        """Seed `seed`'s `GreedyPolicy`."""
        if seed not in self.seeds:
            raise ValueError(f"no policy of seed {seed!r}; the seeds are {list(self.seeds)}")
        return GreedyPolicy(self.config, self.weights[..., self.seeds.index(seed), :, :])

    def policies(self):
        """{seed: GreedyPolicy}, in seed order."""
        return {seed: self.policy(seed) for seed in self.seeds}


def weights_shape(config, num_seeds):
    """The shape of `num_seeds` seeds' weights under `config`: `cmac_weights`'."""
    return cmac_weights(config.approximator(num_seeds)).shape


def save_policies(path, learner):
    """The greedy policy of every seed (its CMACs' weights) as an `rl.common.io` bundle."""
    return io.save_bundle(path, {"kind": KIND, "config": learner.config.to_dict(),
                                 "seeds": list(learner.seeds)},
                          {"weights": cmac_weights(learner.cmac)})


def load_policy_set(path):
    """The policies `save_policies` wrote, as a `PolicySet`."""
    metadata, arrays = io.load_bundle(path)
    config, seeds = _header(path, metadata, KIND)
    weights = _weights(path, "weights", arrays, config, len(seeds))
    return PolicySet(config, seeds, weights)


def load_policies(path):
    """The policies `save_policies` wrote: {seed: GreedyPolicy}."""
    return load_policy_set(path).policies()


class KeptPolicies:
    """Each seed's greedy policy at its first balanced judgement: (b) "greedy", the
    first greedy trial that lasts the time limit, when greedy trials are on; (a)
    "learning", the first learning trial that does. A policy of judgement (b) is
    the one its greedy trial ran; one of (a), the weights after its learning trial.

    Attributes:
      config, seeds: the run's.
      judgements: those in use: ("greedy", "learning"), or ("learning",) without
        greedy trials; the first is the one a run keeps its controllers by.
      trials: {judgement: int64 (B,)}, the trial each seed's policy was kept at,
        0 where none has been.
      weights: {judgement: float64 array, `cmac_weights`' shape over the B seeds}
        (the initial weights where none has been kept).
    """

    def __init__(self, config, seeds):
        if not isinstance(config, SVICConfig):
            raise TypeError(f"config must be an SVICConfig, got {type(config).__name__}")
        self.config = config
        self.seeds = check_seeds(seeds)
        self.judgements = ("greedy", "learning") if config.greedy_trials else ("learning",)
        initial = cmac_weights(config.approximator(len(self.seeds)))
        self.trials = {j: np.zeros(len(self.seeds), np.int64) for j in self.judgements}
        self.weights = {j: initial.copy() for j in self.judgements}

    def keep(self, judgement, run, trial, weights):
        """Keeps `weights` (one seed's, `cmac_weights(...)[..., run, :, :]`) as seed
        `seeds[run]`'s policy of `judgement` at `trial`."""
        self._check_judgement(judgement)
        if not is_integer(run) or not 0 <= run < len(self.seeds):
            raise ValueError(f"run must lie in [0, {len(self.seeds)}), got {run!r}")
        if not is_integer(trial) or trial < 1:
            raise ValueError(f"trial must be an integer >= 1, got {trial!r}")
        weights = np.asarray(weights)
        shape = self.weights[judgement][..., run, :, :].shape
        if weights.shape != shape or not np.isfinite(weights).all():
            raise ValueError(f"weights must be one seed's finite weights, shape {shape}, "
                             f"got {weights.shape}")
        self.weights[judgement][..., run, :, :] = weights
        self.trials[judgement][run] = trial

    def policy_set(self, judgement):
        """The policies kept under `judgement`, of the seeds that have one: a `PolicySet`."""
        self._check_judgement(judgement)
        runs = np.flatnonzero(self.trials[judgement])
        return PolicySet(self.config, tuple(self.seeds[i] for i in runs),
                         np.take(self.weights[judgement], runs, axis=-3))

    def trial(self, judgement, seed):
        """The trial seed `seed`'s policy of `judgement` was kept at, or None."""
        self._check_judgement(judgement)
        trial = int(self.trials[judgement][self.seeds.index(seed)])
        return trial or None

    def cut_back(self, records):
        """Forgets what `records` (a resumed learner's) do not show: a policy kept at a
        trial past them. Raises ValueError for one kept at another trial than the
        first balanced one they show."""
        for judgement in self.judgements:
            field = JUDGEMENT_FIELDS[judgement]
            first = {}
            for r in records:
                if getattr(r, field):
                    first.setdefault(r.seed, r.trial)
            for run, seed in enumerate(self.seeds):
                kept = int(self.trials[judgement][run])
                if kept and seed not in first:
                    self.trials[judgement][run] = 0
                elif kept and first[seed] != kept:
                    raise ValueError(f"seed {seed}'s {judgement} policy was kept at trial "
                                     f"{kept}, but its records first balance at trial "
                                     f"{first[seed]}")

    def save(self, path):
        """Writes the kept policies as one `rl.common.io` bundle (atomic); returns its JSON path."""
        arrays = {}
        for judgement in self.judgements:
            arrays[f"{judgement}_trials"] = self.trials[judgement]
            arrays[f"{judgement}_weights"] = self.weights[judgement]
        json_path, _ = io.save_bundle(path, {"kind": KEPT_KIND, "config": self.config.to_dict(),
                                             "seeds": list(self.seeds)}, arrays)
        return json_path

    @classmethod
    def load(cls, path):
        """The kept policies `save` wrote; ValueError naming the file and field for a
        bundle that does not fit."""
        metadata, arrays = io.load_bundle(path)
        config, seeds = _header(path, metadata, KEPT_KIND)
        kept = cls(config, seeds)
        names = {f"{j}_{part}" for j in kept.judgements for part in ("trials", "weights")}
        if set(arrays) != names:
            raise ValueError(f"{path}: array fields {sorted(set(arrays) ^ names)} are "
                             "missing or unexpected")
        for judgement in kept.judgements:
            trials = arrays[f"{judgement}_trials"]
            if trials.shape != (len(seeds),) or trials.dtype.kind not in "iu" or (
                    trials < 0).any():
                raise ValueError(f"{path}: field '{judgement}_trials' must hold "
                                 f"{len(seeds)} integers >= 0")
            kept.trials[judgement] = trials.astype(np.int64)
            kept.weights[judgement] = _weights(path, f"{judgement}_weights", arrays, config,
                                               len(seeds))
        return kept

    def _check_judgement(self, judgement):
        if judgement not in self.judgements:
            raise ValueError(f"judgement must be one of {self.judgements}, got {judgement!r}")


def _header(path, metadata, kind):
    """The config and seeds of a policies bundle of `kind`."""
    if metadata.get("kind") != kind:
        raise ValueError(f"{path}: field 'kind' must be {kind!r}, got {metadata.get('kind')!r}")
    try:
        config = SVICConfig.from_dict(metadata["config"])
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{path}: field 'config' is not an SVICConfig: {error}") from None
    try:
        seeds = check_seeds(metadata.get("seeds"))
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: field 'seeds': {error}") from None
    return config, seeds


def _weights(path, name, arrays, config, num_seeds):
    """arrays[name], checked to be `num_seeds` seeds' finite weights under `config`."""
    if name not in arrays:
        raise ValueError(f"{path}: array field {name!r} is missing")
    weights, shape = arrays[name], weights_shape(config, num_seeds)
    if weights.shape != shape or weights.dtype.kind != "f" or not np.isfinite(weights).all():
        raise ValueError(f"{path}: field {name!r} must be finite floats of shape {shape}, "
                         f"got {weights.dtype} {weights.shape}")
    return weights.astype(np.float64)
