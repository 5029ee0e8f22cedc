"""Rollouts written as MP4 and GIF (`tasks.video`): frames, size and rate read back, frames
streamed one at a time, bad arguments refused before any file."""

import tracemalloc

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import tasks
from tasks import rendering, video
from tasks.controllers import BangBang, RandomActions


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_video_reads_back_with_its_frames_size_and_fps(tmp_path, suffix):
    path = rendering.render_rollout(tmp_path / f"r{suffix}", BangBang(), seconds=0.4,
                                    width=96, height=64)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"r{suffix}"]
    if suffix == ".mp4":
        frames = imageio_ffmpeg.read_frames(str(path))
        meta = next(frames)
        assert meta["fps"] == 50 and meta["size"] == (96, 64) and meta["codec"] == "h264"
        assert meta["pix_fmt"].startswith("yuv420p")
        first = np.frombuffer(next(frames), np.uint8).reshape(64, 96, 3)
        assert 1 + sum(1 for _ in frames) == 20
        env = tasks.load("cartpole", "balance", {"random": 0})
        renderer = rendering.Renderer(96, 64)
        expected = renderer.frame(next(rendering.rollout(env, BangBang(), 1)))
        renderer.close()
        assert np.abs(first.astype(int) - expected).mean() < 8     # H.264 is lossy
    else:
        with Image.open(path) as gif:
            assert gif.n_frames == 20 and gif.size == (96, 64)
            assert gif.info["duration"] == 20 and gif.info["loop"] == 0     # 50 fps


def test_gif_at_25_fps_draws_every_second_step(tmp_path):
    path = rendering.render_rollout(tmp_path / "r.gif", RandomActions(1), seconds=0.4,
                                    width=64, height=48, fps=25)
    with Image.open(path) as gif:
        assert gif.n_frames == 10 and gif.info["duration"] == 40


def test_frames_stream_to_the_writer_one_at_a_time(tmp_path):
    written, seen = [], []
    policy = BangBang()

    def watching(observation):
        seen.append(len(written))       # frames written when this step's action is chosen
        return policy(observation)

    rendering.render_rollout(tmp_path / "r.mp4", watching, seconds=0.3, width=64,
                             height=48, progress=written.append)
    assert seen == list(range(15)) and len(written) == 15


def test_the_writer_holds_no_frames_of_a_long_mp4(tmp_path):
    frame = np.zeros((48, 64, 3), np.uint8)

    def frames(n):
        for i in range(n):
            yield frame + np.uint8(i % 200)     # a new array each time

    tracemalloc.start()
    video.write(tmp_path / "long.mp4", frames(2000), 64, 48)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 2_000_000        # the 2000 frames themselves are 18 MB
    assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "long.mp4")) == (2000, 40.0)


def test_gif_fps_must_give_whole_hundredths(tmp_path):
    with pytest.raises(ValueError, match="fps must divide 100"):
        video.VideoWriter(tmp_path / "v.gif", 64, 48, fps=30)


def test_an_empty_gif_is_refused_and_leaves_nothing(tmp_path):
    with pytest.raises(ValueError, match="a GIF needs at least one frame"):
        video.write(tmp_path / "v.gif", iter(()), 64, 48)
    assert list(tmp_path.iterdir()) == []
