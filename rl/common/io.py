"""Results and checkpoints written atomically, never with pickle.

A file is written to a temporary sibling and renamed over the target, so a reader
sees the old file or the new one, never half of one, with the mode a plain `open`
would give it (0o666 & ~umask, `tasks.files`). A bundle (JSON metadata beside
an .npz of arrays) is atomic as a pair: its arrays go to a new file named by their
digest, and the JSON that names that file is the one commit point. A JSON Lines log
grows by whole lines, each carrying its own digest, so a line cut short by a killed
writer is recognised and dropped, never read as a record. Ctrl-C waits for a write
to end (`rl.common.interrupts.held`).
"""

import csv
import hashlib
import dataclasses
import json
import os
import pathlib
import tomllib
import zipfile
from io import BytesIO

import numpy as np

from rl.common import interrupts
from tasks.files import temporary_sibling


@interrupts.held()
def write_atomic(path, write, mode):
    """Writes `path` by `write(f)` on a temporary sibling opened with `mode` ("w" or "wb"),
    synced and renamed over `path`; returns the path. An error in `write` leaves `path`
    as it was and no temporary file."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temporary_sibling(path)
    try:
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        # An error raised just after the rename finds tmp gone and path whole.
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path, text):
    """Writes `text` to `path` atomically; returns the path."""
    return write_atomic(path, lambda f: f.write(text), "w")


def write_json_atomic(path, obj):
    """Writes `obj` as indented JSON to `path` atomically; returns the path."""
    return write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def _npz_bytes(arrays):
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise TypeError(f"array {name!r} has dtype object, which would need pickle")
    buffer = BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@interrupts.held()
def save_npz_atomic(path, **arrays):
    """Saves `arrays` to an .npz at `path` atomically (no object arrays, no pickle)."""
    content = _npz_bytes(arrays)
    return write_atomic(path, lambda f: f.write(content), "wb")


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


@interrupts.held()
def save_bundle(path, metadata, arrays):
    """Saves `metadata` (a JSON-able dict) and `arrays` as one bundle; returns the paths
    of its JSON and its arrays file.

    Writes `<path>.<digest>.npz`, then `<path>.json` naming it, then removes the
    arrays file of the save it replaced. Whatever fails, and wherever the process
    dies, `load_bundle(path)` reads either the old save or the new one, never a mix.
    """
    if not isinstance(metadata, dict) or "arrays" in metadata:
        raise ValueError("bundle metadata must be a dict without an 'arrays' key")
    json_path = _bundle_json(path)
    content = _npz_bytes(arrays)
    digest = hashlib.sha256(content).hexdigest()
    npz_path = json_path.with_name(f"{json_path.stem}.{digest[:16]}.npz")
    # Serialized before anything is written, so metadata that is not JSON fails first.
    text = json.dumps({**metadata, "arrays": {"file": npz_path.name, "sha256": digest}},
                      indent=2, allow_nan=False) + "\n"
    previous = _bundle_arrays_file(json_path) if json_path.exists() else None
    write_atomic(npz_path, lambda f: f.write(content), "wb")
    try:
        write_text_atomic(json_path, text)
    finally:
        # The arrays file the JSON on disk names stays and the other goes. The disk
        # decides, not the path taken: an interrupt can land just after the JSON's rename.
        kept = _bundle_arrays_file(json_path)
        for stale in {previous, npz_path} - {kept, None}:
            stale.unlink(missing_ok=True)
    return json_path, npz_path


def _arrays_name(entry):
    """The arrays file a bundle's 'arrays' entry names: a plain .npz file name, or None."""
    if not (isinstance(entry, dict) and isinstance(entry.get("file"), str)
            and isinstance(entry.get("sha256"), str)):
        return None
    name = entry["file"]
    return name if name.endswith(".npz") and pathlib.PurePath(name).name == name else None


def _bundle_arrays_file(json_path):
    try:
        name = _arrays_name(json.loads(json_path.read_text())["arrays"])
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return None
    return None if name is None else json_path.with_name(name)


def load_bundle(path):
    """Reads a bundle written by `save_bundle`: `(metadata, arrays)`.

    Every fault (missing or malformed JSON, a missing arrays file, one whose digest
    differs from the JSON's, a corrupted .npz) is a ValueError naming the file.
    """
    json_path = _bundle_json(path)
    try:
        metadata = json.loads(json_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"{json_path} cannot be read: {error}") from None
    except (ValueError, RecursionError) as error:
        raise ValueError(f"{json_path} is not valid JSON: {error}") from None
    name = _arrays_name(metadata.get("arrays")) if isinstance(metadata, dict) else None
    if name is None:
        raise ValueError(f"{json_path} must be a JSON object naming its arrays file (a plain "
                         "*.npz name) and its sha256 under 'arrays'")
    npz_path = json_path.with_name(name)
    try:
        content = npz_path.read_bytes()
    except OSError as error:
        raise ValueError(f"{npz_path}, named by {json_path}, cannot be read: {error}") from None
    if hashlib.sha256(content).hexdigest() != metadata["arrays"]["sha256"]:
        raise ValueError(f"{npz_path} does not match the digest {json_path} records for it")
    del metadata["arrays"]
    return metadata, load_npz(npz_path)


def read_toml(path, build):
    """`build(data)` of the TOML file at `path`, with a ValueError naming the file when it
    cannot be read or parsed, or when `build` refuses what it holds (TypeError or
    ValueError), so a settings file's fault is one line."""
    try:
        data = tomllib.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"{path} is not a readable TOML file: {error}") from None
    try:
        return build(data)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: {error}") from None


def write_csv_atomic(path, header, rows):
    """Writes `rows` (sequences matching `header`) as CSV to `path` atomically."""
    def write(f):
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)

    return write_atomic(path, write, "w")


def prepare_run_dir(path, config):
    """Creates the run directory `path` and writes `config` (a dataclass) as config.json."""
    path = pathlib.Path(path)
    path.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path / "config.json", dataclasses.asdict(config))
    return path


def write_figure_atomic(path, figure, dpi=120):
    """Saves a matplotlib `figure` to `path` (format from the suffix) atomically."""
    path = pathlib.Path(path)
    return write_atomic(path, lambda f: figure.savefig(f, format=path.suffix[1:], dpi=dpi), "wb")


def _jsonl_line(record):
    body = json.dumps(record, sort_keys=True, allow_nan=False, separators=(",", ":"))
    digest = hashlib.sha256(body.encode()).hexdigest()
    return f'{{"sha256":"{digest}","record":{body}}}\n'.encode()


def _jsonl_record(line):
    """The record of one complete line, or None if the line is not one `_jsonl_line` wrote."""
    try:
        entry = json.loads(line)
    except (ValueError, RecursionError):
        return None
    if not (isinstance(entry, dict) and set(entry) == {"sha256", "record"}):
        return None
    body = json.dumps(entry["record"], sort_keys=True, allow_nan=False, separators=(",", ":"))
    return (entry["record"] if hashlib.sha256(body.encode()).hexdigest() == entry["sha256"]
            else None)


def read_jsonl(path):
    """The records of a JSON Lines log written by `append_jsonl`: `(records, end)`, `end`
    the byte length of its complete lines. A torn last line (its writer was killed
    mid-write) is left out; a damaged line before the last is a ValueError naming it.
    A missing file has no records."""
    path = pathlib.Path(path)
    try:
        content = path.read_bytes()
    except FileNotFoundError:
        return [], 0
    records, start = [], 0
    while start < len(content):
        stop = content.find(b"\n", start)
        last = stop < 0 or stop == len(content) - 1
        record = None if stop < 0 else _jsonl_record(content[start:stop])
        if record is None:
            if last:
                break
            line = content.count(b"\n", 0, start) + 1
            raise ValueError(f"{path}: line {line} is damaged (not a record this log wrote)")
        records.append(record)
        start = stop + 1
    return records, start


@interrupts.held()
def open_jsonl(path):
    """Opens the log at `path` for `append_jsonl`, first cutting off a torn last line;
    returns the file descriptor (close it with os.close)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _, end = read_jsonl(path)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        if os.fstat(fd).st_size != end:
            os.truncate(path, end)
            os.fsync(fd)
    except BaseException:
        os.close(fd)
        raise
    return fd


@interrupts.held()
def append_jsonl(fd, record):
    """Appends `record` (a JSON-able dict, no NaN) as one line with its digest to the log
    `fd` (from `open_jsonl`) and syncs it to disk before returning."""
    line = memoryview(_jsonl_line(record))
    while line:
        line = line[os.write(fd, line):]
    os.fsync(fd)
