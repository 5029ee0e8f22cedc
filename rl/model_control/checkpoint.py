"""A `ModelControl` run saved and resumed exactly, as one `rl.common.io` bundle (JSON and .npz, no pickle).

The arrays: the learner's (`ModelControl.STATE`: the sums, counts, fits, P, K and each
seed's phase, counters, state and running peak), its exploration draws ("draws",
"cursor") and the simulator's state ("sim_*"). The metadata: "kind" ("ModelControl"),
"config", "seeds", "ticks", the exploration Generators' states ("generators") and
"records".
"""

import numpy as np

from rl.common.checkpoints import open_checkpoint
from rl.common.io import save_bundle
from rl.model_control.config import ModelControlConfig
from rl.svic.records import TrialRecord
from rl.svic.streams import BLOCK
from tasks.checks import is_integer

KIND = "ModelControl"
_METADATA = ("config", "seeds", "ticks", "generators", "records")


def _holders(learner):
    """{array name: (object, attribute)} of every array a checkpoint keeps but the simulator's."""
    holders = {name: (learner, name) for name in learner.STATE}
    holders.update({name: (learner.exploration, name) for name in learner.exploration.STATE})
    return holders


def _arrays(learner):
    arrays = {name: np.asarray(getattr(part, attribute))
              for name, (part, attribute) in _holders(learner).items()}
    arrays.update({"sim_" + name: value for name, value in learner.simulator.get_state().items()})
    return arrays


def save_checkpoint(learner, path):
    """Writes everything `learner` needs to continue (sums, fits, P, K, counters,
    exploration streams and draws, the simulator's state, records) as one
    `rl.common.io.save_bundle` at `path`; returns the JSON path."""
    metadata = {"kind": KIND, "config": learner.config.to_dict(), "seeds": list(learner.seeds),
                "ticks": learner.ticks,
                "generators": [g.bit_generator.state for g in learner.exploration.generators],
                "records": [r.as_dict() for r in learner.records]}
    json_path, _ = save_bundle(path, metadata, _arrays(learner))
    return json_path


def load_checkpoint(cls, path, config=None, seeds=None, nthread=1):
    """Resumes, as a `cls` (`ModelControl`), a run that `save_checkpoint` wrote.

    Args:
      path: the checkpoint.
      config, seeds: if given, the checkpoint must be of this configuration and
        these seeds.
      nthread: the simulator's threads (results do not depend on it).

    Raises:
      ValueError: naming the file for an unreadable or corrupted checkpoint, and
        naming the field for one that does not fit (another config, seeds,
        shapes, dtypes or values).
    """
    learner, metadata, arrays = open_checkpoint(
        path, KIND, ModelControlConfig, _METADATA, lambda saved, run_seeds: cls(
            saved, run_seeds, nthread=nthread), config=config, seeds=seeds)
    records = _check(learner, path, metadata, arrays)
    _restore(learner, path, metadata, arrays, records)
    return learner


def _check(learner, path, metadata, arrays):
    """Raises a ValueError naming the field that does not fit `learner`; returns the records."""
    expected = _arrays(learner)
    if set(arrays) != set(expected):
        wrong = sorted(set(arrays) ^ set(expected))
        raise ValueError(f"{path}: array fields {wrong} are missing or unexpected")
    for name, like in expected.items():
        value = arrays[name]
        if value.shape != like.shape or value.dtype != like.dtype:
            raise ValueError(f"{path}: field {name!r} must be {like.dtype} {like.shape}, "
                             f"got {value.dtype} {value.shape}")
        if (value.dtype.kind == "f" and not name.startswith("sim_")
                and not np.isfinite(value).all()):
            raise ValueError(f"{path}: field {name!r} holds NaN or infinite values")
    if not np.isin(arrays["phase"], learner.PHASES).all():
        raise ValueError(f"{path}: field 'phase' holds unknown phases")
    if ((arrays["cursor"] < 0) | (arrays["cursor"] > BLOCK)).any():
        raise ValueError(f"{path}: field 'cursor' must lie in [0, {BLOCK}]")
    for name in ("counts", "fits", "unsolved", "trial", "steps"):
        if (arrays[name] < 0).any():
            raise ValueError(f"{path}: field {name!r} must be >= 0")
    generators = metadata["generators"]
    if not isinstance(generators, list) or len(generators) != learner.num_runs:
        raise ValueError(f"{path}: field 'generators' must hold {learner.num_runs} states")
    ticks = metadata["ticks"]
    if not is_integer(ticks) or ticks < 0:
        raise ValueError(f"{path}: field 'ticks' must be an integer >= 0, got {ticks!r}")
    try:
        return [TrialRecord.from_dict(r) for r in metadata["records"]]
    except (TypeError, KeyError, AttributeError) as error:
        raise ValueError(f"{path}: field 'records' is malformed: {error}") from None


def _restore(learner, path, metadata, arrays, records):
    state = learner.simulator.get_state()
    try:
        learner.simulator.set_state({name: arrays["sim_" + name] for name in state})
    except ValueError as error:
        raise ValueError(f"{path}: field 'sim_...': {error}") from None
    for i, (generator, saved) in enumerate(zip(learner.exploration.generators,
                                               metadata["generators"])):
        try:
            generator.bit_generator.state = saved
        except (TypeError, ValueError, KeyError) as error:
            raise ValueError(f"{path}: field 'generators'[{i}]: {error}") from None
    for name, (part, attribute) in _holders(learner).items():
        setattr(part, attribute, arrays[name].copy())
    learner.records = records
    learner.ticks = int(metadata["ticks"])
