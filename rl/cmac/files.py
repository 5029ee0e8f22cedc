"""Reading CMAC files back: `rl.cmac.CMAC.load` and
`rl.cmac.multiresolution.MultiresolutionCMAC.load` are each one `load_model`.

A CMAC is saved as one bundle (`rl.common.io.save_bundle`): `<path>.json`, holding its
kind, configuration, number of runs and outputs, and naming `<path>.<digest>.npz`,
its weights. `load_model` reads the bundle, checks the arrays' names and shapes against
the configuration before building anything, and reports any fault as a ValueError
naming the file.
"""

import contextlib
import pathlib

from tasks.checks import is_integer
from rl.common.io import load_bundle


def bundle_path(path):
    """`path` without a trailing .json or .npz: the name of its bundle."""
    path = pathlib.Path(path)
    return path.with_name(path.stem) if path.suffix in (".json", ".npz") else path


def load_model(path, kind, read_config, levels, build):
    """The model a bundle at `path` describing a `kind` holds; any fault is a ValueError
    naming the file.

    Args:
      path: the bundle's name, with or without .json or .npz.
      kind: the model's kind as its `to_dict` writes it ("CMAC", ...).
      read_config: the configuration from its dict (a config class's `from_dict`).
      levels: config -> {array name: the `rl.cmac.CMACConfig` of the weights it holds},
        the arrays the file must hold.
      build: (config, num_runs, num_outputs, arrays) -> the model with those weights.
    """
    data, arrays, json_path = _read_bundle(path, kind)
    with _blame(json_path):
        config = read_config(data["config"])
        configs = levels(config)
        if sorted(arrays) != sorted(configs):
            raise ValueError(f"the arrays must be {sorted(configs)}, got {sorted(arrays)}")
        for name, level in configs.items():
            shape = _weights_shape(level, data["num_runs"], data["num_outputs"])
            if arrays[name].shape != shape:
                raise ValueError(
                    f"array {name!r} must have shape {shape}, got {arrays[name].shape}")
        return build(config, data["num_runs"], data["num_outputs"], arrays)


def _read_bundle(path, kind):
    """Loads the bundle at `path`, checking that it describes a `kind`; returns
    (metadata, arrays, the JSON's path)."""
    path = bundle_path(path)
    json_path = path.with_name(path.name + ".json")
    data, arrays = load_bundle(json_path)
    found = data.get("kind")
    if found != kind or not {"config", "num_runs", "num_outputs"} <= set(data):
        raise ValueError(f"{json_path} must describe a {kind}; it describes {found!r}")
    return data, arrays, json_path


@contextlib.contextmanager
def _blame(json_path):
    """Re-raises a TypeError, ValueError or OverflowError as a ValueError naming the file."""
    try:
        yield
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{json_path} does not describe a valid model: {error}") from None


def _weights_shape(config, num_runs, num_outputs):
    """The weights' shape for these settings (checked first, so nothing big is allocated
    for a file that does not fit)."""
    for name, value in (("num_runs", num_runs), ("num_outputs", num_outputs)):
        if value is not None and not (is_integer(value) and value >= 1):
            raise ValueError(f"{name} must be an int >= 1, got {value!r}")
    if num_runs is None:
        raise ValueError("num_runs must be an int >= 1, got None")
    return (num_runs,) + (() if num_outputs is None else (num_outputs,)) + (config.num_storage,)
