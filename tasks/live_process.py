"""A `LiveView` in a child process, fed through a pipe that never blocks the caller.

    with ViewProcess(port=None, public=False) as view:   # as LiveView
        view.show(qpos, qvel, text)      # a few microseconds: one write of one frame

In-process, the viewer's threads share the caller's interpreter lock, so streaming
frames slows the training that feeds them; in a child they cost the caller one write
per frame (`scripts/benchmark.py --only watch` times training watched against
unwatched). The caller writes fixed-size frames (under PIPE_BUF, so each is written
whole or not at all) to the child's stdin without blocking; a frame the pipe has no
room for is dropped, and the child shows the latest frame it has. Closing stdin
(`close`, or the parent's death) stops the child, which frees the port; it ignores
Ctrl-C, which its parent handles.

    python -m tasks.live_process [--port N] [--public]   # the child
"""

import argparse
import json
import os
import select
import signal
import struct
import subprocess
import sys

from tasks.live_view import LiveView, check_port, check_state

_FRAME = struct.Struct("<4d240s")       # qpos, qvel, the panel's text (UTF-8)
_START_TIMEOUT = 120.0                  # s for the child to import, bind and serve


class ViewProcess:
    """`LiveView(port, public)` run by a child process; same `show`, `url`, `port`,
    `host`, `close`; `dropped` counts the frames the full pipe had no room for.

    Raises:
      ValueError: for a port that is busy or cannot be bound, naming it.
      RuntimeError: if the child does not start.
    """

    def __init__(self, port=None, public=False):
        port = check_port(port)
        if not isinstance(public, bool):
            raise TypeError(f"public must be a bool, got {public!r}")
        self.public = public
        command = [sys.executable, "-m", "tasks.live_process"]
        command += [] if port is None else ["--port", str(port)]
        command += ["--public"] if public else []
        self._child = subprocess.Popen(command, stdin=subprocess.PIPE,
                                       stdout=subprocess.PIPE)
        self.dropped = 0
        self._stdin = None
        try:
            ready, _, _ = select.select([self._child.stdout], [], [], _START_TIMEOUT)
            line = self._child.stdout.readline() if ready else b""
            reply = json.loads(line) if line.strip() else {"error": "the viewer did not start"}
        except BaseException:
            self._stop()
            raise
        if "error" in reply:
            self._stop()
            raise (ValueError if reply.get("kind") == "ValueError" else RuntimeError)(
                reply["error"])
        self.host, self.port, self.url = reply["host"], reply["port"], reply["url"]
        self._stdin = self._child.stdin.fileno()
        os.set_blocking(self._stdin, False)

    def show(self, qpos, qvel, text=""):
        """As `LiveView.show`, without waiting: drops the frame when the pipe is full."""
        qpos, qvel = check_state(qpos, qvel)
        frame = _FRAME.pack(*qpos, *qvel, str(text).encode())   # text cut to 240 bytes
        if self._stdin is None:             # closed: its descriptor may be another file's now
            raise RuntimeError("the viewer process has stopped")
        try:
            os.write(self._stdin, frame)
        except BlockingIOError:
            self.dropped += 1
        except (BrokenPipeError, ValueError):
            raise RuntimeError("the viewer process has stopped") from None

    def close(self):
        """Stops the child (and with it the viewer and its port); safe to call twice."""
        self._stop()

    def _stop(self):
        self._stdin = None
        if self._child.poll() is None:
            try:
                self._child.stdin.close()
            except BrokenPipeError:
                pass
            try:
                self._child.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self._child.kill()
                self._child.wait()
        self._child.stdout.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _serve(port, public):
    """The child: reports the bound address (or the error) as one JSON line on stdout,
    then shows the latest frame from stdin until it closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        view = LiveView(port=port, public=public)
    except (TypeError, ValueError, RuntimeError) as error:
        print(json.dumps({"error": str(error), "kind": type(error).__name__}), flush=True)
        return 1
    with view:
        print(json.dumps({"host": view.host, "port": view.port, "url": view.url}), flush=True)
        pending = b""
        while True:
            chunk = os.read(sys.stdin.fileno(), 64 * _FRAME.size)   # every frame waiting
            if not chunk:
                return 0
            pending += chunk
            whole = len(pending) // _FRAME.size * _FRAME.size
            if whole:
                *state, text = _FRAME.unpack(pending[whole - _FRAME.size:whole])
                pending = pending[whole:]
                view.show(state[:2], state[2:], text.rstrip(b"\0").decode(errors="replace"))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="A LiveView fed by frames on stdin.")
    parser.add_argument("--port", type=int)
    parser.add_argument("--public", action="store_true")
    arguments = parser.parse_args()
    sys.exit(_serve(arguments.port, arguments.public))
