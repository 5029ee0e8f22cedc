"""The cart-pole live in a browser: MuJoCo Studio's web viewer, fed one state at a time.

    with LiveView(port=None, public=False) as view:   # None: 8080, or the next free port
        print(view.url)
        view.show(qpos, qvel, caption("trial 3", seconds=1.2, theta=0.01, force=20.0))

The viewer (`mujoco.studio.launch_web`) runs on two daemon threads of this process
and needs no display: it serves its page, the model and a state stream on one
port, to this machine only unless `public`. The page shows the model's `tracking`
camera and a text panel with the caption of the last `show`. `close` (or leaving
the `with`) stops both threads and frees the port. One view per process at a time:
Studio's interface context is process-wide.
"""

import contextlib
import dataclasses
import io
import math
import threading

import mujoco
import numpy as np
from mujoco.studio import launch_web, messages, plugin, ux
from mujoco.studio.dear_imgui import dear_imgui as imgui
from mujoco.studio.viewer_protocol import ViewerConfig

from tasks import cartpole, checks

DEFAULT_PORT = 8080        # Studio's; when taken, the next free one up to 8099
CAMERA = "tracking"
_PANEL_FLAGS = int(imgui.WindowFlags.AlwaysAutoResize) | int(imgui.WindowFlags.NoCollapse)
_START_TIMEOUT = 30.0      # s to wait for the viewer to serve the model


def check_port(port):
    """`port` as an int in [1, 65535], or None (choose one); else ValueError/TypeError."""
    if port is None:
        return None
    if not checks.is_integer(port):
        raise TypeError(f"port must be an integer in [1, 65535] or None, got {port!r}")
    if not 1 <= port <= 65535:
        raise ValueError(f"port must lie in [1, 65535], got {port}")
    return int(port)


def check_state(qpos, qvel):
    """qpos = (x, θ) and qvel = (ẋ, θ̇) as float64 (2,) arrays; else ValueError."""
    qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
    if qpos.shape != (2,) or qvel.shape != (2,):
        raise ValueError(f"qpos and qvel must be (x, θ) and (ẋ, θ̇), shape (2,), "
                         f"got shapes {qpos.shape} and {qvel.shape}")
    return qpos, qvel


def caption(heading, seconds, theta, force):
    """The panel's text: a heading (the seed, the trial) and time in the trial [s],
    θ [rad, shown in degrees] and the last force on the cart [N]."""
    return (f"{heading}\n"
            f"time in trial  {seconds:8.2f} s\n"
            f"theta          {math.degrees(theta):+8.2f} deg\n"
            f"last action    {force:+8.0f} N")


@dataclasses.dataclass(frozen=True)
class _Caption(messages.Snapshot):
    """The panel's text, latest wins."""

    text: str


class _Panel(plugin.ViewerPlugin):
    """Viewer side: the tracking camera, the caption panel, and the bound address."""

    def __init__(self):
        self.bound = threading.Event()
        self.shown = threading.Event()
        self.address = None
        self.text = "waiting for the first state"

    @messages.handler
    def _on_init(self, _: plugin.ViewerInitEvent) -> None:
        self.address = (self.viewer.host, self.viewer.port)
        self.bound.set()

    # after the viewer's own handlers (priority 1), which serve the model
    @messages.handler(priority=0)
    def _on_model(self, event: messages.PostModelEvent) -> None:
        camera = mujoco.mj_name2id(event.model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        self.viewer.camera_index = ux.set_camera(event.model, self.viewer.camera, camera)
        self.shown.set()

    @messages.handler
    def _on_caption(self, snapshot: _Caption) -> None:
        self.text = snapshot.text

    @messages.handler
    def _on_gui(self, _: messages.BuildGuiEvent) -> None:
        imgui.SetNextWindowPos(imgui.Vec2(10, 10), imgui.Cond.FirstUseEver)
        imgui.Begin("Cart-pole", None, _PANEL_FLAGS)
        imgui.TextUnformatted(self.text)
        imgui.End()


class LiveView:
    """The cart-pole model in a web viewer on `port` (None: DEFAULT_PORT or the next
    free one), reachable from this machine only unless `public`.

    Raises:
      ValueError: for an explicit port that is busy or cannot be bound, naming it.
      TypeError, ValueError: for a port that is not an integer in [1, 65535].
    """

    def __init__(self, port=None, public=False):
        port = check_port(port)
        if not isinstance(public, bool):
            raise TypeError(f"public must be a bool, got {public!r}")
        self.public = public
        self.model = cartpole.compiled_model()
        self.data = mujoco.MjData(self.model)
        self._panel = _Panel()
        config = ViewerConfig(gfx="web", http_port=port or 0, private=not public,
                              title="Cart-pole")
        # Studio prints a banner (which warns of no authentication even on loopback)
        # and a line per model; the scripts print the URL and their own warning
        with contextlib.redirect_stdout(io.StringIO()):
            self._handle = launch_web.launch(config, plugins=[self._panel])
            try:
                self._wait(self._panel.bound, port)
                self._handle.set_model(self.model, data=self.data)
                self._wait(self._panel.shown, port)
            except BaseException:
                self.close()
                raise
        self.host, self.port = self._panel.address

    def _wait(self, event, port):
        """Waits for the viewer thread to set `event`; raises what stopped it."""
        waited = 0.0
        while not event.wait(0.05):
            waited += 0.05
            try:
                running = self._handle.is_running()   # re-raises the viewer's error
            except RuntimeError as error:
                if port:
                    raise ValueError(f"port {port} is busy or cannot be bound; choose "
                                     "another port, or none to pick a free one") from None
                raise ValueError(f"no free port to serve on: {error}") from None
            if not running or waited > _START_TIMEOUT:
                raise RuntimeError("the web viewer did not start")

    @property
    def url(self):
        """The page's address on this machine."""
        host = "localhost" if self.public else self.host
        return f"http://{f'[{host}]' if ':' in host else host}:{self.port}/"

    def show(self, qpos, qvel, text=""):
        """Shows the state qpos = (x, θ), qvel = (ẋ, θ̇) and the panel's `text`."""
        qpos, qvel = check_state(qpos, qvel)
        if not self._handle.is_running():    # re-raises what stopped the viewer
            raise RuntimeError("the web viewer has stopped")
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        self._handle.send_to_viewer(_Caption(str(text)))
        self._handle.sync()

    def close(self):
        """Stops the viewer's threads and frees the port; safe to call twice."""
        self._handle.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
