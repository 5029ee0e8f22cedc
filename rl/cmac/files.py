"""Reading CMAC files: the checks `rl.cmac.CMAC.load` and
`rl.cmac.multiresolution.MultiresolutionCMAC.load` share.

A CMAC is saved as one bundle (`rl.common.io.save_bundle`): `<path>.json`, holding its
kind, configuration, number of runs and outputs, and naming `<path>.<digest>.npz`,
its weights. A loader reads the bundle (`read_bundle`), checks the arrays' names and
shapes against the configuration before building anything (`expect_names`,
`weights_shape`, `expect_shape`), and, inside `blame`, reports any fault as a
ValueError naming the file.
"""

import contextlib
import pathlib

from tasks.checks import is_integer
from rl.common.io import load_bundle



def bundle_path(path):
    """`path` without a trailing .json or .npz: the name of its bundle."""
    path = pathlib.Path(path)
    return path.with_name(path.stem) if path.suffix in (".json", ".npz") else path


def read_bundle(path, kind):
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
def blame(json_path):
    """Re-raises a TypeError, ValueError or OverflowError as a ValueError naming the file."""
    try:
        yield
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f"{json_path} does not describe a valid model: {error}") from None


def weights_shape(config, num_runs, num_outputs):
    """The weights' shape for these settings (checked first, so nothing big is allocated
    for a file that does not fit)."""
    for name, value in (("num_runs", num_runs), ("num_outputs", num_outputs)):
        if value is not None and not (is_integer(value) and value >= 1):
            raise ValueError(f"{name} must be an int >= 1, got {value!r}")
    if num_runs is None:
        raise ValueError("num_runs must be an int >= 1, got None")
    return (num_runs,) + (() if num_outputs is None else (num_outputs,)) + (config.num_storage,)


def expect_names(arrays, names):
    if sorted(arrays) != sorted(names):
        raise ValueError(f"the arrays must be {sorted(names)}, got {sorted(arrays)}")


def expect_shape(name, array, shape):
    if array.shape != shape:
        raise ValueError(f"array {name!r} must have shape {shape}, got {array.shape}")
