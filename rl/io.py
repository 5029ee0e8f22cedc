"""Results and checkpoints written atomically, never with pickle.

A file is written to a temporary sibling and renamed over the target, so a reader
sees the old file or the new one, never half of one. A bundle (JSON metadata beside
an .npz of arrays) is atomic as a pair: its arrays go to a new file named by their
digest, and the JSON that names that file is the one commit point.
"""

import csv
import hashlib
import dataclasses
import json
import os
import pathlib
import tempfile
import zipfile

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
    """Loads an .npz written by `save_npz_atomic` into a dict, refusing pickled data.

    A missing, truncated or corrupted file is a ValueError that names it.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, KeyError) as error:
        raise ValueError(f"{path} is not a readable .npz of arrays: {error}") from None


def _bundle_json(path):
    path = pathlib.Path(path)
    return path if path.suffix == ".json" else path.with_name(path.name + ".json")


def save_bundle(path, metadata, arrays):
    """Saves `metadata` (a JSON-able dict) and `arrays` as one bundle; returns the JSON path.

    Writes `<path>.<digest>.npz`, then `<path>.json` naming it, then removes the
    arrays file of the save it replaced. Whatever fails, and wherever the process
    dies, `load_bundle(path)` reads either the old save or the new one, never a mix.
    """
    if not isinstance(metadata, dict) or "arrays" in metadata:
        raise ValueError("bundle metadata must be a dict without an 'arrays' key")
    json_path = _bundle_json(path)
    previous = _bundle_arrays_file(json_path) if json_path.exists() else None
    tmp = save_npz_atomic(json_path.with_name(f".{json_path.stem}.staging.npz"), **arrays)
    digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
    npz_path = json_path.with_name(f"{json_path.stem}.{digest[:16]}.npz")
    os.replace(tmp, npz_path)
    try:
        write_json_atomic(json_path,
                          {**metadata, "arrays": {"file": npz_path.name, "sha256": digest}})
    except BaseException:
        if npz_path != previous:
            npz_path.unlink(missing_ok=True)
        raise
    if previous is not None and previous != npz_path:
        previous.unlink(missing_ok=True)
    return json_path


def _bundle_arrays_file(json_path):
    try:
        entry = json.loads(json_path.read_text())["arrays"]
        return json_path.with_name(pathlib.Path(entry["file"]).name)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def load_bundle(path):
    """Reads a bundle written by `save_bundle`: `(metadata, arrays)`.

    Every fault (missing or malformed JSON, a missing arrays file, one whose digest
    differs from the JSON's, a corrupted .npz) is a ValueError naming the file.
    """
    json_path = _bundle_json(path)
    try:
        metadata = json.loads(json_path.read_text())
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"{json_path} cannot be read: {error}") from None
    except (ValueError, RecursionError) as error:
        raise ValueError(f"{json_path} is not valid JSON: {error}") from None
    entry = metadata.get("arrays") if isinstance(metadata, dict) else None
    if not (isinstance(entry, dict) and isinstance(entry.get("file"), str)
            and isinstance(entry.get("sha256"), str)):
        raise ValueError(f"{json_path} must name its arrays file and its sha256 under 'arrays'")
    npz_path = json_path.with_name(pathlib.Path(entry["file"]).name)
    try:
        content = npz_path.read_bytes()
    except OSError as error:
        raise ValueError(f"{npz_path}, named by {json_path}, cannot be read: {error}") from None
    if hashlib.sha256(content).hexdigest() != entry["sha256"]:
        raise ValueError(f"{npz_path} does not match the digest {json_path} records for it")
    del metadata["arrays"]
    return metadata, load_npz(npz_path)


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
