"""Files written atomically get the mode a plain open() gives (0o666 & ~umask), not
mkstemp's 0600, and stay atomic: a failed write leaves nothing behind."""

import ast
import os
import pathlib
import stat

import numpy as np
import pytest

from rl.common import io
from tasks import files, video

ROOT = pathlib.Path(__file__).resolve().parents[3]
FRAME = np.zeros((16, 16, 3), np.uint8)


def figure():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    fig, ax = pyplot.subplots()
    ax.plot([0, 1], [1, 0])
    return fig


def write_video(path):
    with video.VideoWriter(path, 16, 16, fps=50) as writer:
        writer.write(FRAME)
    return [path]


WRITERS = {
    "text": lambda p: [io.write_text_atomic(p / "REPORT.md", "# report\n")],
    "json": lambda p: [io.write_json_atomic(p / "config.json", {"a": 1})],
    "csv": lambda p: [io.write_csv_atomic(p / "rows.csv", ["a"], [[1], [2]])],
    "npz": lambda p: [io.save_npz_atomic(p / "arrays.npz", w=np.zeros(3))],
    "bundle": lambda p: list(io.save_bundle(p / "policies", {"kind": "x"}, {"w": np.ones(2)})),
    "figure": lambda p: [io.write_figure_atomic(p / "figure.png", figure())],
    "jsonl": lambda p: [_jsonl(p / "results.jsonl")],
    "mp4": lambda p: write_video(p / "montage.mp4"),
    "gif": lambda p: write_video(p / "balancing.gif"),
}


def _jsonl(path):
    fd = io.open_jsonl(path)
    try:
        io.append_jsonl(fd, {"a": 1})
    finally:
        os.close(fd)
    return path


@pytest.fixture(params=[0o022, 0o077, 0o002], ids=lambda u: f"umask {u:03o}")
def umask(request):
    previous = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(previous)


def mode(path):
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("kind", WRITERS)
def test_a_written_file_has_the_mode_open_gives(tmp_path, umask, kind):
    with open(tmp_path / "plain", "w"):
        pass
    expected = 0o666 & ~umask
    assert mode(tmp_path / "plain") == expected
    for path in WRITERS[kind](tmp_path):
        assert mode(path) == expected, f"{path.name}: {mode(path):o}, not {expected:o}"
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("kind", WRITERS)
def test_a_rewrite_has_the_mode_open_gives_too(tmp_path, umask, kind):
    WRITERS[kind](tmp_path)
    for path in WRITERS[kind](tmp_path):
        assert mode(path) == 0o666 & ~umask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, umask):
    target = io.write_text_atomic(tmp_path / "report.md", "old\n")

    def fail(f):
        f.write("half of it")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        io.write_atomic(target, fail, "w")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_an_aborted_video_leaves_no_file(tmp_path, umask):
    with pytest.raises(RuntimeError):
        with video.VideoWriter(tmp_path / "clip.mp4", 16, 16) as writer:
            writer.write(FRAME)
            raise RuntimeError("stopped")
    assert list(tmp_path.iterdir()) == []


def test_a_temporary_sibling_never_opens_an_existing_name(tmp_path, monkeypatch):
    taken = tmp_path / ".out.aaaaaaaaaaaa.tmp"
    taken.write_text("someone else's")
    names = iter(["aaaaaaaaaaaa", "bbbbbbbbbbbb"])
    monkeypatch.setattr(files.secrets, "token_hex", lambda n: next(names))
    fd, path = files.temporary_sibling(tmp_path / "out")
    os.close(fd)
    assert path.name == ".out.bbbbbbbbbbbb.tmp" and taken.read_text() == "someone else's"


def test_nothing_writes_through_mkstemp_or_named_temporary_files():
    """Every atomic write goes through tasks.files, so none gets mkstemp's 0600."""
    found = []
    for package in ("rl", "tasks", "scripts"):
        for path in sorted((ROOT / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                name = getattr(node, "attr", None) or getattr(node, "id", None)
                if name in ("mkstemp", "NamedTemporaryFile", "mkstemp_inner"):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert found == []
