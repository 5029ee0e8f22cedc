"""Rollouts of any policy on a cart-pole task, rendered off-screen to MP4 or GIF.

    rendering.render_rollout("balance.mp4", policy, task="balance", seconds=10, seed=0)

`rollout` runs a policy callable on observations (a learner's greedy policy,
`tasks.controllers.BangBang`, anything) and yields a `State` per 0.02 s control
step, going on to the next trial when one ends; `Recording` wraps an environment
and keeps the States of every trial run on it (a learner's, say). A `Renderer`
draws States: the tracking camera follows the cart, an arrow on the cart (a geom
added to the MuJoCo scene) points along the force of the action taken there, and
text in the top-left corner gives the trial, its simulated time, θ in degrees and
the last reward. `montage` cuts trials together with a title card before each,
and long trials to their first and last seconds; `render` streams the frames of
States and cards to `tasks.video`, one frame per control step at 50 fps (real time).

Shadows: each shadow-casting light adds a whole pass over the 4×-multisampled frame,
which a software rasteriser (Mesa's llvmpipe behind EGL or OSMesa) pays in full, the
shadow map's size much less. So the model has one such light (the spot light that
follows the cart, map 1024), and `tasks.cartpole.Physics.render` draws its shadow only
on a GPU. `scripts/benchmark.py --only rendering` measures the frame rate, with and
without the shadow, against dm_control's own cartpole.
"""

import functools
import itertools
import typing

import numpy as np

import tasks
from tasks import cartpole, checks, gl, video
from tasks import cartpole_logic as logic

FPS = round(1 / logic.CONTROL_TIMESTEP)     # 50: one frame per control step
ARROW_RGBA = np.array([1.0, 0.8, 0.1, 1.0], np.float32)
ARROW_LENGTH, ARROW_WIDTH = 0.6, 0.05           # m
_ARROW_Y, _ARROW_Z = -0.3, 0.5                  # in front of the cart and pole, at its height
_DIRECTION = {0: 1.0, 1: -1.0}                  # +F, -F; action 2 (no force) has no arrow


class State(typing.NamedTuple):
    """What one frame shows: the trial (from 1), its simulated time [s], the
    physics state, the action taken from it (None at a trial's end) and the reward
    received on reaching it (None at a trial's start)."""

    trial: int
    time: float
    qpos: np.ndarray
    qvel: np.ndarray
    action: int | None = None
    reward: float | None = None


def _state(env, trial, reward=None):
    data = env.physics.data
    return State(trial, float(data.time), data.qpos.copy(), data.qvel.copy(), None,
                 None if reward is None else float(reward))


def _check_policy(policy):
    if not callable(policy):
        raise TypeError(f"policy must be a callable on observations, got {policy!r}")
    return policy


def rollout(env, policy, steps):
    """Yields `steps` States of `policy` (observation -> action) acting on `env`, a
    `tasks.load("cartpole", ...)` environment, from its reset: each with the action
    taken there; a trial's last State is followed by the next trial's first."""
    _check_policy(policy)
    steps = checks.check_count("steps", steps)
    trial, timestep = 1, env.reset()
    for _ in range(steps):
        state = _state(env, trial, None if timestep.first() else timestep.reward)
        if timestep.last():
            yield state
            trial, timestep = trial + 1, env.reset()
            continue
        action = policy(timestep.observation)
        timestep = env.step(action)         # validates the action
        yield state._replace(action=int(action))


class Recording:
    """A cart-pole environment that keeps the States of every trial run on it.

    Attributes:
      trials: a list, one per reset, of the trial's States, each with the action
        taken from it; everything else is the wrapped environment's.
    """

    def __init__(self, env):
        self._env = env
        self.trials = []

    def reset(self):
        timestep = self._env.reset()
        self.trials.append([_state(self._env, len(self.trials) + 1)])
        return timestep

    def step(self, action):
        timestep = self._env.step(action)
        if timestep.first():                # the environment reset itself
            self.trials.append([_state(self._env, len(self.trials) + 1)])
            return timestep
        states = self.trials[-1]
        states[-1] = states[-1]._replace(action=int(action))
        states.append(_state(self._env, len(self.trials), timestep.reward))
        return timestep

    def __getattr__(self, name):
        return getattr(self._env, name)


class Card(typing.NamedTuple):
    """A title card: its lines (the first as the title), held for `seconds`."""

    lines: tuple
    seconds: float = 1.0


@functools.cache
def _font(size):
    from PIL import ImageFont
    return ImageFont.load_default(size=size)


def _text(image, lines, size, origin, shade):
    """`image` (uint8 RGB) with `lines` drawn at `origin`, on a darkened box when
    `shade` (Pillow's built-in font, which has Latin but no Greek letters)."""
    from PIL import Image, ImageDraw

    font, gap = _font(size), max(2, size // 4)
    x, y = origin
    if shade:
        width = max(font.getbbox(line)[2] for line in lines)
        height = len(lines) * (size + gap)
        image[max(0, y - gap):y + height, max(0, x - gap):x + width + gap] //= 2
    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    for i, line in enumerate(lines):
        draw.text((x, y + i * (size + gap)), line, font=font, fill=(255, 255, 255))
    return np.array(picture)


def caption(state):
    """The overlay's lines for `state`."""
    reward = "none yet" if state.reward is None else f"{state.reward:g}"
    return (f"trial {state.trial}   t {state.time:.2f} s",
            f"pole angle {np.degrees(state.qpos[1]):+.1f}°",
            f"reward {reward}")


def _add_arrow(action, physics, scene):
    """Adds the arrow of `action`'s force on the cart to `scene` (none for no force)."""
    direction = _DIRECTION.get(action)
    if direction is None or scene.ngeom >= scene.maxgeom:
        return
    import mujoco

    start = np.array([physics.cart_position(), _ARROW_Y, _ARROW_Z])
    end = start + [direction * ARROW_LENGTH, 0.0, 0.0]
    scene.ngeom += 1                        # `geoms` shows the first ngeom
    geom = scene.geoms[scene.ngeom - 1]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                        np.eye(3).ravel(), ARROW_RGBA)
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH, start, end)
    geom.emission = 0.4


class Renderer:
    """Draws States and Cards as (height, width, 3) uint8 frames.

    Args:
      width, height: pixels, up to 1920×1080 (the model's off-screen framebuffer).
      camera: "tracking" (follows the cart), "fixed" (looks at x = 0), or a camera
        index (-1: MuJoCo's free camera).
    """

    def __init__(self, width=640, height=480, camera="tracking"):
        self.width, self.height, self.camera = self.check(width, height, camera)
        gl.require()
        self.physics = cartpole.new_physics()
        self._size = max(12, self.height // 20)

    @staticmethod
    def check(width, height, camera="tracking"):
        """(width, height, camera) checked as the constructor does, without a GL context."""
        model = _model()
        width = checks.check_count("width", width, 1, model.vis.global_.offwidth)
        height = checks.check_count("height", height, 1, model.vis.global_.offheight)
        names = [model.camera(i).name for i in range(model.ncam)]
        if isinstance(camera, str):
            if camera not in names:
                raise ValueError(f"camera must be one of {names} or an index, got {camera!r}")
        else:
            checks.check_count("camera", camera, -1, len(names) - 1)
        return width, height, camera

    def frame(self, state):
        """The frame of a `State` (or a `Card`)."""
        if isinstance(state, Card):
            return self.card(state.lines)
        data = self.physics.data
        data.qpos[:], data.qvel[:], data.time = state.qpos, state.qvel, state.time
        self.physics.forward()
        image = self.physics.render(self.height, self.width, camera_id=self.camera,
                                    scene_callback=functools.partial(_add_arrow, state.action))
        return _text(image, caption(state), self._size, (self._size, self._size), True)

    def card(self, lines):
        """A title card: `lines` on a dark background, the first one larger."""
        image = np.full((self.height, self.width, 3), (24, 28, 36), np.uint8)
        title, *rest = lines
        size = max(12, self.height // 12)
        x = max(4, self.width // 12)
        y = max(4, self.height // 3 - size)
        image = _text(image, [title], size, (x, y), False)
        if rest:
            image = _text(image, list(rest), self._size, (x, y + 2 * size), False)
        return image

    def close(self):
        """Frees the GL contexts."""
        self.physics.free()


@functools.cache
def _model():
    return cartpole.compiled_model()


def montage(trials, card_seconds=1.0, head_seconds=2.0, tail_seconds=2.0):
    """`trials` (pairs of a title card's lines and the trial's States) as one
    sequence of Cards and States: each trial after its card, and a trial longer than
    head_seconds + tail_seconds + 1 s cut to its first head_seconds and its last
    tail_seconds, with a card between saying how long the cut is."""
    card_seconds = checks.positive_number("card_seconds", card_seconds)
    head = round(checks.positive_number("head_seconds", head_seconds) * FPS)
    tail = round(checks.positive_number("tail_seconds", tail_seconds) * FPS)
    out = []
    for lines, states in trials:
        states = list(states)
        out.append(Card(tuple(lines), card_seconds))
        if len(states) > head + tail + FPS:
            skipped = states[-tail].time - states[head - 1].time
            out += states[:head]
            out.append(Card((f"… {skipped:.0f} s later …",
                             f"(trial {states[0].trial}, {skipped:.2f} s cut)"), 0.6))
            out += states[-tail:]
        else:
            out += states
    return out


def frame_count(items, fps=FPS):
    """How many frames `render` writes for `items` (Cards and States) at `fps`."""
    every = stride(fps)
    count, run = 0, 0
    for item in list(items) + [None]:
        if isinstance(item, State):
            run += 1
            continue
        count += -(-run // every)
        run = 0
        if item is not None:
            count += max(1, round(item.seconds * fps))
    return count


def stride(fps):
    """The control steps per frame at `fps`: 1 at 50, 2 at 25, ...; ValueError for an
    fps that is not 50 divided by a whole number."""
    fps = checks.positive_number("fps", fps)
    steps = FPS / fps
    if not (steps.is_integer() and steps >= 1):
        raise ValueError(f"fps must be {FPS} divided by a whole number (one frame every "
                         f"so many 0.02 s steps), got {fps!r}")
    return int(steps)


def _frames(renderer, items, every, fps):
    """Frames of `items`: a Card's held for its seconds, every `every`-th State of
    each run of States between Cards."""
    run = 0
    for item in items:
        if isinstance(item, Card):
            yield from itertools.repeat(renderer.card(item.lines),
                                        max(1, round(item.seconds * fps)))
            run = 0
            continue
        if run % every == 0:
            yield renderer.frame(item)
        run += 1


def render(path, items, width=640, height=480, camera="tracking", fps=FPS, progress=None):
    """Writes the frames of `items` (an iterable of States and Cards, consumed as the
    frames stream to the encoder) to `path`, an .mp4 or .gif, at `fps` (50 by
    default, one frame per control step; 25 draws every second State); `progress(1)`
    after each frame. Returns the path."""
    every = stride(fps)
    renderer = Renderer(width, height, camera)
    try:
        return video.write(path, _frames(renderer, items, every, fps), width, height,
                           fps, progress)
    finally:
        renderer.close()


def render_rollout(path, policy, task="balance", seconds=10.0, seed=0, width=640,
                   height=480, camera="tracking", fps=FPS, progress=None):
    """Renders `seconds` of `policy` on `tasks.load("cartpole", task, {"random":
    seed})` to `path` (see `render`); returns the path."""
    _check_policy(policy)
    steps = round(checks.positive_number("seconds", seconds) * FPS)
    video.VideoWriter.check(path, width, height, fps)
    Renderer.check(width, height, camera)
    env = tasks.load("cartpole", task, {"random": seed})
    return render(path, rollout(env, policy, max(1, steps)), width, height, camera, fps,
                  progress)
