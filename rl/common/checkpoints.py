"""The checks every learner's checkpoint makes before it restores anything: the bundle's
kind, its metadata fields, its config against the run's, its seeds, and a learner built
from them. A fault is a ValueError naming the file and the field."""

import dataclasses

from rl.common.io import load_bundle


def open_checkpoint(path, kind, config_type, fields, build, config=None, seeds=None):
    """The checkpoint bundle at `path` (`rl.common.io.load_bundle`), checked, and a new
    learner for it.

    Args:
      kind: the bundle's "kind" it must hold ("SVIC", "ModelControl").
      config_type: the config dataclass its "config" field is read as (`from_dict`).
      fields: the metadata fields it must hold.
      build: `build(config, seeds)` -> the learner to restore into.
      config, seeds: None, or what the run resuming it holds, which the checkpoint's
        must equal.

    Returns:
      (learner, metadata, arrays).

    Raises:
      ValueError: naming the file, and the field that does not fit.
    """
    metadata, arrays = load_bundle(path)
    if metadata.get("kind") != kind:
        raise ValueError(f"{path}: field 'kind' must be {kind!r}, got {metadata.get('kind')!r}")
    for name in fields:
        if name not in metadata:
            raise ValueError(f"{path}: field {name!r} is missing")
    try:
        saved = config_type.from_dict(metadata["config"])
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: field 'config' is not a valid {config_type.__name__}: "
                         f"{error}") from None
    if config is not None and saved != config:
        differ = [f.name for f in dataclasses.fields(config_type)
                  if getattr(saved, f.name) != getattr(config, f.name)]
        raise ValueError(f"{path}: field 'config' differs from this run's in {differ}")
    if seeds is not None and list(metadata["seeds"]) != list(seeds):
        raise ValueError(f"{path}: field 'seeds' is {metadata['seeds']}, this run's {list(seeds)}")
    try:
        learner = build(saved, metadata["seeds"])
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: field 'seeds': {error}") from None
    return learner, metadata, arrays
