"""An `SVIC` learner saved and resumed exactly, as one `rl.common.io` bundle (JSON and
.npz, no pickle), through the learner's public state (`SVIC`'s and its parts' `STATE`).

The arrays: "weights" (`cmac_weights`), "hashes" (the CMACs' address tables, checked on
load), "traces" (with Q(λ) or SARSA(λ)), "clipped", each seed's phase, counters, current
state and running measures, its exploration draws ("draws", "cursor"), its next action
with target "sarsa" ("next_action", "next_greedy"), which of its greedy trials have ended
and how, with greedy_starts > 1 ("greedy_ended", "greedy_outcome"), where its inputs are
folded with mirror ("flipped", "greedy_flipped"), its replay memory ("replay_*"), Dyna's
sums ("model_*"), its n-step queue ("queue_*"), and both simulators' states ("sim_*",
"greedy_sim_*"). The metadata: "kind" ("SVIC"), "config", "seeds", "ticks", the
Generators' states ("generators", "replay_generators") and "records"."""

import numpy as np

from rl.common.checkpoints import open_checkpoint
from rl.common.io import save_bundle
from rl.svic.config import SVICConfig
from rl.svic.policy import cmac_hashes, cmac_weights, set_cmac_weights
from rl.svic.records import TrialRecord
from rl.svic.streams import BLOCK
from rl.svic.trials import PHASES
from tasks.checks import is_integer

# the learner's own arrays and its trials' and judgement's (those "greedy_"), in their order
_LEARNER = ("phase", "trial", "learn_steps", "trial_start", "peak", "greedy_peak", "pending",
            "balanced", "greedy_balanced", "x", "q", "greedy_x")
_SARSA = ("next_action", "next_greedy")     # kept with target "sarsa" only
_GREEDY_STARTS = ("greedy_ended", "greedy_outcome")    # kept with greedy_starts > 1 only
_MIRROR = ("flipped", "greedy_flipped")     # kept with mirror only
_METADATA = ("config", "seeds", "ticks", "generators", "replay_generators", "records")


def _holders(learner):
    """Where each array a checkpoint keeps (but weights, hashes, traces) lives:
    {name: (object, attribute)}, from the `STATE` of the learner and its parts."""
    holders = {name: (learner.exploration, name) for name in learner.exploration.STATE}
    parts = {name: (learner.trials, name) for name in learner.trials.STATE}
    parts.update({"greedy_" + name: (learner.judgement, name)
                  for name in learner.judgement.STATE})
    parts.update({name: (learner, name) for name in learner.STATE})
    own = (_LEARNER + (_SARSA if learner.config.target == "sarsa" else ())
           + (_GREEDY_STARTS if learner.config.greedy_starts > 1 else ())
           + (_MIRROR if learner.config.mirror else ()))
    holders.update({name: parts[name] for name in own})
    for prefix, part in (("replay_", learner.replay), ("replay_", learner.replay.stream),
                         ("model_", learner.dyna), ("queue_", learner.queue)):
        holders.update({prefix + name: (part, name) for name in part.STATE})
    holders["clipped"] = (learner, "clipped")
    return holders


def _arrays(learner):
    """The arrays a checkpoint of `learner` holds, but the simulators' (in their order)."""
    arrays = {name: np.asarray(getattr(part, attribute))
              for name, (part, attribute) in _holders(learner).items() if name != "clipped"}
    arrays["weights"] = np.asarray(cmac_weights(learner.cmac))
    arrays["hashes"] = cmac_hashes(learner.cmac)
    arrays["clipped"] = learner.clipped
    if learner.traces is not None:
        arrays["traces"] = learner.traces
    return arrays


def _simulators(learner):
    return (("sim_", learner.simulator), ("greedy_sim_", learner.judgement.simulator))


def _generators(learner):
    return (("generators", learner.exploration.generators),
            ("replay_generators", learner.replay.stream.generators))


def save_checkpoint(learner, path):
    """Writes everything `learner` needs to continue (weights, traces, exploration
    streams and draws, both simulators' states, counters, records) as one
    `rl.common.io.save_bundle` at `path`; returns the JSON path."""
    if learner.backend != "batch":
        raise ValueError('checkpoints need backend="batch"')
    arrays = _arrays(learner)
    for prefix, sim in _simulators(learner):
        arrays.update({prefix + name: value for name, value in sim.get_state().items()})
    metadata = {"kind": "SVIC", "config": learner.config.to_dict(),
                "seeds": list(learner.seeds), "ticks": learner.ticks}
    for name, generators in _generators(learner):
        metadata[name] = [g.bit_generator.state for g in generators]
    metadata["records"] = [r.as_dict() for r in learner.records]
    json_path, _ = save_bundle(path, metadata, arrays)
    return json_path


def load_checkpoint(cls, path, config=None, seeds=None, nthread=1):
    """Resumes, as a `cls` (`SVIC`), a run that `save_checkpoint` wrote.

    Args:
      path: the checkpoint.
      config, seeds: if given, the checkpoint must be of this configuration
        and these seeds.
      nthread: the simulators' threads (results do not depend on it).

    Raises:
      ValueError: naming the file for an unreadable or corrupted checkpoint,
        and naming the field for one that does not fit (another config,
        seeds, shapes, dtypes or values).
    """
    learner, metadata, arrays = open_checkpoint(
        path, "SVIC", SVICConfig, _METADATA, lambda saved, run_seeds: cls(
            saved, run_seeds, nthread=nthread), config=config, seeds=seeds)
    _restore(learner, path, metadata, arrays)
    return learner


def _check(learner, path, metadata, arrays):
    """Raises a ValueError naming the field of `arrays` or `metadata` that does not fit
    `learner`; returns the records and the simulators' state names."""
    expected = _arrays(learner)
    states = {prefix: sim.get_state() for prefix, sim in _simulators(learner)}
    names = set(expected) | {p + n for p, state in states.items() for n in state}
    if set(arrays) != names:
        wrong = sorted(set(arrays) ^ names)
        raise ValueError(f"{path}: array fields {wrong} are missing or unexpected")
    if not np.array_equal(arrays["hashes"], expected["hashes"]):
        raise ValueError(f"{path}: field 'hashes' differs from the CMACs' hash functions "
                         "that its config gives")
    for name, like in expected.items():
        value = arrays[name]
        if value.shape != like.shape or value.dtype != like.dtype:
            raise ValueError(f"{path}: field {name!r} must be {like.dtype} {like.shape}, "
                             f"got {value.dtype} {value.shape}")
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            raise ValueError(f"{path}: field {name!r} holds NaN or infinite values")
    if not np.isin(arrays["phase"], PHASES).all():
        raise ValueError(f"{path}: field 'phase' holds unknown phases")
    for name in ("cursor", "replay_cursor"):
        if ((arrays[name] < 0) | (arrays[name] > BLOCK)).any():
            raise ValueError(f"{path}: field {name!r} must lie in [0, {BLOCK}]")
    actions = learner.config.num_actions
    for name in ("replay_action", "next_action"):
        if name in arrays and ((arrays[name] < 0) | (arrays[name] >= actions)).any():
            raise ValueError(f"{path}: field {name!r} must lie in [0, {actions})")
    for name, _ in _generators(learner):
        if not isinstance(metadata[name], list) or len(metadata[name]) != learner.num_runs:
            raise ValueError(f"{path}: field {name!r} must hold {learner.num_runs} states")
    try:
        records = [TrialRecord.from_dict(r) for r in metadata["records"]]
    except (TypeError, KeyError, AttributeError) as error:
        raise ValueError(f"{path}: field 'records' is malformed: {error}") from None
    ticks = metadata["ticks"]
    if not is_integer(ticks) or ticks < 0:
        raise ValueError(f"{path}: field 'ticks' must be an integer >= 0, got {ticks!r}")
    return records, states


def _restore(learner, path, metadata, arrays):
    records, states = _check(learner, path, metadata, arrays)
    for prefix, sim in _simulators(learner):
        try:
            sim.set_state({n: arrays[prefix + n] for n in states[prefix]})
        except ValueError as error:
            raise ValueError(f"{path}: field {prefix!r}...: {error}") from None
    for name, generators in _generators(learner):
        for i, (generator, state) in enumerate(zip(generators, metadata[name])):
            try:
                generator.bit_generator.state = state
            except (TypeError, ValueError, KeyError) as error:
                raise ValueError(f"{path}: field {name!r}[{i}]: {error}") from None
    set_cmac_weights(learner.cmac, arrays["weights"])
    if learner.traces is not None:
        learner.traces[...] = arrays["traces"]
    for name, (part, attribute) in _holders(learner).items():
        setattr(part, attribute, arrays[name].copy())
    learner.records = records
    learner.ticks = int(metadata["ticks"])
