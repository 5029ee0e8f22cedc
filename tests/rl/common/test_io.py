"""Atomic files (`rl.common.io`): bundles of JSON and arrays, where either the old save or
the new one loads, never a mix; JSON Lines logs, whose torn or damaged lines are never
records."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from rl.common import io


def save(tmp_path, value):
    return io.save_bundle(tmp_path / "b", {"value": value}, {"w": np.full(3, float(value))})


def assert_loads(tmp_path, value):
    metadata, arrays = io.load_bundle(tmp_path / "b")
    assert metadata == {"value": value}
    np.testing.assert_array_equal(arrays["w"], np.full(3, float(value)))


def leftovers(tmp_path):
    return sorted(p.name for p in tmp_path.iterdir())


def test_round_trip_and_replacement(tmp_path):
    json_path, npz_path = save(tmp_path, 1)
    assert json.loads(json_path.read_text())["arrays"]["file"] == npz_path.name
    assert_loads(tmp_path, 1)
    second = save(tmp_path, 2)
    assert_loads(tmp_path, 2)
    assert leftovers(tmp_path) == sorted(p.name for p in second)
    save(tmp_path, 2)   # the same arrays again: the arrays file is kept, not removed
    assert_loads(tmp_path, 2)


def _fail_replace_into(suffix):
    real = os.replace

    def replace(source, target, *args, **kwargs):
        if str(target).endswith(suffix):
            raise OSError(28, "No space left on device")
        return real(source, target, *args, **kwargs)
    return replace


def _fail_savez(*args, **kwargs):
    raise OSError(28, "No space left on device")


@pytest.mark.parametrize("target, patch", [
    ("numpy.savez", _fail_savez),                 # writing the arrays
    ("os.replace", _fail_replace_into(".npz")),   # committing the arrays file
    ("os.replace", _fail_replace_into(".json")),  # committing the JSON
])
def test_a_failed_save_leaves_the_old_one_loadable_and_no_litter(tmp_path, monkeypatch,
                                                                 target, patch):
    save(tmp_path, 1)
    before = leftovers(tmp_path)
    monkeypatch.setattr(target, patch)
    with pytest.raises(OSError, match="No space"):
        save(tmp_path, 2)
    monkeypatch.undo()
    assert_loads(tmp_path, 1)
    assert leftovers(tmp_path) == before


def test_a_failed_first_save_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr("os.replace", _fail_replace_into(".json"))
    with pytest.raises(OSError):
        save(tmp_path, 1)
    assert leftovers(tmp_path) == []


def _interrupt_after_replace_into(suffix):
    """A Ctrl-C that lands just after the rename has happened."""
    real = os.replace

    def replace(source, target, *args, **kwargs):
        real(source, target, *args, **kwargs)
        if str(target).endswith(suffix):
            raise KeyboardInterrupt
    return replace


@pytest.mark.parametrize("first", [False, True])
def test_an_interrupt_after_the_json_is_renamed_keeps_the_new_save(tmp_path, monkeypatch,
                                                                   first):
    if not first:
        save(tmp_path, 1)
    monkeypatch.setattr("os.replace", _interrupt_after_replace_into(".json"))
    with pytest.raises(KeyboardInterrupt):
        save(tmp_path, 2)
    monkeypatch.undo()
    assert_loads(tmp_path, 2)
    second = save(tmp_path, 2)
    assert leftovers(tmp_path) == sorted(p.name for p in second)


def test_an_interrupt_after_a_rename_is_the_interrupt(tmp_path, monkeypatch):
    monkeypatch.setattr("os.replace", _interrupt_after_replace_into(".json"))
    with pytest.raises(KeyboardInterrupt):
        io.write_json_atomic(tmp_path / "r.json", {"a": 1})
    monkeypatch.undo()
    assert json.loads((tmp_path / "r.json").read_text()) == {"a": 1}
    assert leftovers(tmp_path) == ["r.json"]


def test_ctrl_c_inside_the_zip_writer_waits_for_the_save_to_end(tmp_path, monkeypatch):
    # SIGINT inside numpy's zip writer used to surface as zipfile's ValueError ("Can't
    # close the ZIP file while there is an open writing handle"), not as the interrupt.
    real = np.lib.format.write_array

    def write_array(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        return real(*args, **kwargs)

    save(tmp_path, 1)
    monkeypatch.setattr("numpy.lib.format.write_array", write_array)
    with pytest.raises(KeyboardInterrupt):
        save(tmp_path, 2)
    monkeypatch.undo()
    assert_loads(tmp_path, 2)
    assert leftovers(tmp_path) == sorted(p.name for p in save(tmp_path, 2))


@pytest.mark.parametrize("metadata, arrays, error", [
    ({"arrays": 1}, {}, ValueError), ([1], {}, ValueError),
    ({"x": object()}, {}, TypeError), ({"x": float("nan")}, {}, ValueError),
    ({}, {"w": np.array([None])}, TypeError),
])
def test_bad_contents_write_nothing(tmp_path, metadata, arrays, error):
    save(tmp_path, 1)
    before = leftovers(tmp_path)
    with pytest.raises(error):
        io.save_bundle(tmp_path / "b", metadata, arrays)
    assert leftovers(tmp_path) == before
    assert_loads(tmp_path, 1)


def _npz(tmp_path):
    return tmp_path / json.loads((tmp_path / "b.json").read_text())["arrays"]["file"]


def _rewrite_json(tmp_path, change):
    path = tmp_path / "b.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


@pytest.mark.parametrize("damage, match", [
    (lambda t: _npz(t).write_bytes(_npz(t).read_bytes()[:-10]), "does not match the digest"),
    (lambda t: _npz(t).write_bytes(b"\0" * 50), "does not match the digest"),
    (lambda t: _npz(t).unlink(), "cannot be read"),
    (lambda t: (t / "b.json").unlink(), "cannot be read"),
    (lambda t: (t / "b.json").write_text("{\"value\": 1,"), "not valid JSON"),
    (lambda t: (t / "b.json").write_text("\x00garbage"), "not valid JSON"),
    (lambda t: (t / "b.json").write_bytes(b"\xc3\x28"), "cannot be read"),
    (lambda t: (t / "b.json").write_text("[" * 200_000 + "]" * 200_000), "not valid JSON"),
    (lambda t: (t / "b.json").write_text('{"a":' * 100_000 + "1" + "}" * 100_000),
     "not valid JSON"),
    (lambda t: (t / "b.json").write_text("[]"), "arrays file"),
    (lambda t: _rewrite_json(t, lambda d: d.pop("arrays")), "arrays file"),
    (lambda t: _rewrite_json(t, lambda d: d["arrays"].update(sha256=5)), "arrays file"),
    (lambda t: _rewrite_json(t, lambda d: d["arrays"].update(file="/etc/passwd")),
     "arrays file"),
    (lambda t: _rewrite_json(t, lambda d: d["arrays"].update(file="")), "arrays file"),
    (lambda t: _rewrite_json(t, lambda d: d["arrays"].update(sha256="0" * 64)),
     "does not match the digest"),
])
def test_load_refuses_damage_naming_the_file(tmp_path, damage, match):
    save(tmp_path, 1)
    damage(tmp_path)
    with pytest.raises(ValueError, match=match) as error:
        io.load_bundle(tmp_path / "b")
    assert str(tmp_path / "b.") in str(error.value)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04", b"not a zip at all", None])
def test_load_npz_names_a_truncated_or_corrupted_file(tmp_path, content):
    path = io.save_npz_atomic(tmp_path / "a.npz", w=np.arange(1000.0))
    path.write_bytes(path.read_bytes()[:len(path.read_bytes()) // 2] if content is None
                     else content)
    with pytest.raises(ValueError, match="a.npz"):
        io.load_npz(path)


WRITER = """
import sys
from rl.common import io
fd = io.open_jsonl(sys.argv[1])
for i in range(10_000):
    io.append_jsonl(fd, {"i": i, "payload": "x" * 4_000_000})
"""


def test_a_writer_killed_mid_append_leaves_only_whole_records(tmp_path):
    log = tmp_path / "results.jsonl"
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(log)])
    try:
        while not log.exists() or log.stat().st_size < 4_100_000:
            assert writer.poll() is None
            time.sleep(0.005)
        with open(log, "rb") as f:
            line = f.read(4_100_000).index(b"\n") + 1   # every line is as long (i < 10)
        while (size := log.stat().st_size) < 2 * line or size % line == 0:
            assert writer.poll() is None
            time.sleep(0.0002)
        writer.send_signal(signal.SIGKILL)              # in the middle of a line
    finally:
        writer.send_signal(signal.SIGKILL)
        writer.wait()
    records, end = io.read_jsonl(log)
    assert log.stat().st_size > end                     # the kill left part of a line
    assert len(records) >= 2 and end == len(records) * line
    assert [r["i"] for r in records] == list(range(len(records)))
    assert all(r["payload"] == "x" * 4_000_000 for r in records)
    fd = io.open_jsonl(log)        # cuts off what the kill left of the last line
    try:
        assert log.stat().st_size == end
        io.append_jsonl(fd, {"i": len(records), "payload": ""})
    finally:
        os.close(fd)
    assert [r["i"] for r in io.read_jsonl(log)[0]] == list(range(len(records) + 1))


def test_a_torn_or_damaged_line_is_never_a_record(tmp_path):
    log = tmp_path / "log.jsonl"
    fd = io.open_jsonl(log)
    for i in range(3):
        io.append_jsonl(fd, {"i": i, "text": "a line"})
    os.close(fd)
    whole = log.read_bytes()
    lines = whole.splitlines(keepends=True)
    for cut in (1, len(lines[2]) // 2, len(lines[2]) - 2, len(lines[2]) - 1):
        log.write_bytes(whole[:len(whole) - cut])   # the last line without its end
        assert [r["i"] for r in io.read_jsonl(log)[0]] == [0, 1]
    # A line whose record does not match its digest is damage, not a result.
    log.write_bytes(lines[0] + lines[1].replace(b"a line", b"b line") + lines[2])
    with pytest.raises(ValueError, match="line 2 is damaged"):
        io.read_jsonl(log)


def test_read_toml_builds_from_the_file_or_names_it(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text('seeds = [1, 2]\nname = "a"\n')
    assert io.read_toml(path, lambda data: data["seeds"]) == [1, 2]

    def refuse(data):
        raise ValueError(f"unknown field {sorted(data)[0]!r}")
    with pytest.raises(ValueError, match=r"sweep.toml: unknown field 'name'"):
        io.read_toml(path, refuse)
    with pytest.raises(ValueError, match=r"sweep.toml: 'int' object"):
        io.read_toml(path, lambda data: data["seeds"][0]["first"])
    path.write_text("seeds = [1, 2\n")
    with pytest.raises(ValueError, match="sweep.toml is not a readable TOML file"):
        io.read_toml(path, dict)
    with pytest.raises(ValueError, match="missing.toml is not a readable TOML file"):
        io.read_toml(tmp_path / "missing.toml", dict)
