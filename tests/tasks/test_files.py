"""The temporary file an atomic write fills (`tasks.files.temporary_sibling`): beside its
target, hidden, new, and with the mode a plain `open` would give."""

import os
import stat

import pytest

from tasks import files


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_the_sibling_has_the_mode_open_gives(tmp_path, umask):
    previous = os.umask(umask)
    try:
        fd, path = files.temporary_sibling(tmp_path / "report.md")
        with open(tmp_path / "plain", "w"):
            pass
    finally:
        os.umask(previous)
    os.close(fd)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o666 & ~umask
    assert stat.S_IMODE(os.stat(path).st_mode) == stat.S_IMODE(os.stat(tmp_path / "plain").st_mode)


def test_the_sibling_is_a_new_empty_hidden_file_beside_the_target(tmp_path):
    fd, path = files.temporary_sibling(tmp_path / "results.json", suffix=".part")
    try:
        os.write(fd, b"{}")
    finally:
        os.close(fd)
    assert path.parent == tmp_path and path.name.startswith(".results.json.")
    assert path.name.endswith(".part") and len(path.name) == len(".results.json..part") + 12
    assert path.read_bytes() == b"{}" and not (tmp_path / "results.json").exists()
    second = files.temporary_sibling(tmp_path / "results.json")
    os.close(second[0])
    assert second[1] != path                     # a fresh name each time


def test_the_sibling_is_created_in_the_targets_directory_only(tmp_path):
    with pytest.raises(FileNotFoundError):
        files.temporary_sibling(tmp_path / "missing" / "out")
    assert list(tmp_path.iterdir()) == []
