"""Frames to an MP4 (H.264, yuv420p, through imageio-ffmpeg's ffmpeg) or a GIF (Pillow).

    with VideoWriter("rollout.mp4", width=640, height=480, fps=50) as writer:
        for frame in frames:            # (height, width, 3) uint8 arrays
            writer.write(frame)

An MP4's frames go to the encoder one at a time, so memory stays flat however long
the video; a GIF keeps its frames, palette-quantised (a byte a pixel), until it is
closed, so it suits clips of seconds. Either is written under a temporary name in
the target's directory and renamed over the target when closed, with the mode a
plain `open` gives (`tasks.files`); a failure leaves no half-written file.
"""

import os
import pathlib

import numpy as np

from tasks import checks
from tasks.files import temporary_sibling

FORMATS = (".mp4", ".gif")


class VideoWriter:
    """Writes frames of one size to `path`, an .mp4 or a .gif, at `fps` frames a second.

    Raises:
      ValueError: for another suffix, a size that is not a positive integer (and even,
        for H.264's yuv420p), an fps that is not positive (or, for a GIF, whose frame
        delay is not whole hundredths of a second: fps must divide 100).
    """

    def __init__(self, path, width, height, fps=50):
        self.path, self.width, self.height, self.fps = self.check(path, width, height, fps)
        suffix = self.path.suffix.lower()
        self.frames = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, self._tmp = temporary_sibling(self.path, suffix=f".partial{suffix}")
        os.close(fd)
        self._gif = [] if suffix == ".gif" else None
        self._encoder = None
        if self._gif is None:
            import imageio_ffmpeg

            try:
                self._encoder = imageio_ffmpeg.write_frames(
                    str(self._tmp), (self.width, self.height), fps=self.fps,
                    codec="libx264", pix_fmt_out="yuv420p", macro_block_size=1,
                    ffmpeg_log_level="error", output_params=["-movflags", "+faststart"])
                self._encoder.send(None)
            except BaseException:
                self._tmp.unlink(missing_ok=True)
                raise

    @staticmethod
    def check(path, width, height, fps):
        """(path, width, height, fps) checked as the constructor does, before any work."""
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"video path must be a str or a path, got {path!r}")
        path = pathlib.Path(path)
        suffix = path.suffix.lower()
        if suffix not in FORMATS:
            raise ValueError(f"video path must end in one of {FORMATS}, got {str(path)!r}")
        if path.is_dir():
            raise ValueError(f"video path {str(path)!r} is a directory")
        for place in path.parents:
            if place.exists():
                if not place.is_dir():
                    raise ValueError(f"{place} is not a directory, so {path} cannot be written")
                break
        width, height = checks.check_count("width", width), checks.check_count("height", height)
        fps = checks.positive_number("fps", fps)
        if suffix == ".mp4" and (width % 2 or height % 2):
            raise ValueError(f"an MP4 (H.264, yuv420p) needs an even width and height, "
                             f"got {width}x{height}")
        if suffix == ".gif" and not float(100 / fps).is_integer():
            raise ValueError(f"a GIF's frame delay is whole hundredths of a second, so fps "
                             f"must divide 100, got {fps!r}")
        return path, width, height, fps

    def write(self, frame):
        """Appends one frame, a (height, width, 3) uint8 array."""
        frame = np.asarray(frame)
        if frame.shape != (self.height, self.width, 3) or frame.dtype != np.uint8:
            raise ValueError(f"a frame must be a ({self.height}, {self.width}, 3) uint8 array, "
                             f"got {frame.dtype} {frame.shape}")
        if self._gif is None:
            self._encoder.send(np.ascontiguousarray(frame))
        else:
            from PIL import Image

            self._gif.append(Image.fromarray(frame).quantize(
                256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE))
        self.frames += 1

    def close(self):
        """Finishes the file and renames it to `path`; returns `path`. If finishing
        fails (ffmpeg, a full disk), nothing is left behind."""
        try:
            if self._gif is None:
                self._encoder.close()
            else:
                if not self._gif:
                    raise ValueError(f"a GIF needs at least one frame: {self.path}")
                first, *rest = self._gif
                first.save(self._tmp, format="GIF", save_all=True, append_images=rest,
                           duration=round(1000 / self.fps), loop=0)
                self._gif = []
            os.replace(self._tmp, self.path)
        except BaseException:
            self.abort()
            raise
        return self.path

    def abort(self):
        """Stops without a file: the temporary one is removed, `path` is untouched."""
        if self._encoder is not None:
            try:
                self._encoder.close()
            except Exception:           # the encoder may be what failed
                pass
        self._gif = []
        self._tmp.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, kind, error, traceback):
        if kind is None:
            self.close()
        else:
            self.abort()


def write(path, frames, width, height, fps=50, progress=None):
    """Streams the iterable `frames` into `path` (see `VideoWriter`), calling
    `progress(1)` after each; returns the path."""
    with VideoWriter(path, width, height, fps) as writer:
        for frame in frames:
            writer.write(frame)
            if progress is not None:
                progress(1)
    return writer.path
