"""Results and checkpoints written atomically, never with pickle.

A file is written to a temporary sibling and renamed over the target, so a reader
sees the old file or the new one, never half of one.
"""

import csv
import dataclasses
import json
import os
import pathlib
import tempfile

import numpy as np


def _atomic(path, write, mode):
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path


def write_text_atomic(path, text):
    """Writes `text` to `path` atomically; returns the path."""
    return _atomic(path, lambda f: f.write(text), "w")


def write_json_atomic(path, obj):
    """Writes `obj` as indented JSON to `path` atomically; returns the path."""
    return write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def save_npz_atomic(path, **arrays):
    """Saves `arrays` to an .npz at `path` atomically (no object arrays, no pickle)."""
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise TypeError(f"array {name!r} has dtype object, which would need pickle")
    return _atomic(path, lambda f: np.savez(f, **arrays), "wb")


def load_npz(path):
    """Loads an .npz written by `save_npz_atomic` into a dict, refusing pickled data."""
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def write_csv_atomic(path, header, rows):
    """Writes `rows` (sequences matching `header`) as CSV to `path` atomically."""
    def write(f):
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)

    return _atomic(path, write, "w")


def prepare_run_dir(path, config):
    """Creates the run directory `path` and writes `config` (a dataclass) as config.json."""
    path = pathlib.Path(path)
    path.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path / "config.json", dataclasses.asdict(config))
    return path


def write_figure_atomic(path, figure, dpi=120):
    """Saves a matplotlib `figure` to `path` (format from the suffix) atomically."""
    path = pathlib.Path(path)
    return _atomic(path, lambda f: figure.savefig(f, format=path.suffix[1:], dpi=dpi), "wb")
