"""Rollouts rendered off-screen (software EGL on a CPU) and written as MP4 and GIF."""

import numpy as np
import pytest

import tasks
from tasks import rendering, video
from tasks.controllers import BangBang, RandomActions

WIDTH, HEIGHT = 160, 120


@pytest.fixture(scope="module")
def fixed():
    renderer = rendering.Renderer(WIDTH, HEIGHT, camera="fixed")
    yield renderer
    renderer.close()


@pytest.fixture(scope="module")
def tracking():
    renderer = rendering.Renderer(WIDTH, HEIGHT)
    yield renderer
    renderer.close()


def state(x=0.0, theta=0.05, action=None, time=1.0):
    return rendering.State(1, time, np.array([x, theta]), np.zeros(2), action, 0.0)


def cart_column(frame):
    """The mean column of the cart's and pole's colours (orange: R > G > B)."""
    r, g, b = (frame[..., i].astype(float) for i in range(3))
    mask = (r > 60) & (r > 1.15 * g) & (g > 1.3 * b)
    assert mask.sum() > 20, "no cart in the frame"
    return np.nonzero(mask)[1].mean()


def test_frames_are_not_blank(tracking):
    frame = tracking.frame(state())
    assert frame.shape == (HEIGHT, WIDTH, 3) and frame.dtype == np.uint8
    assert frame.std() > 20 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 100


def test_the_carts_pixels_move_with_the_cart(fixed):
    columns = [cart_column(fixed.frame(state(x))) for x in (-1.0, 0.0, 1.0)]
    # the fixed camera sees about ±2.8 m across 160 pixels: 1 m is about 29 pixels
    assert 20 < columns[1] - columns[0] < 40 and 20 < columns[2] - columns[1] < 40


def test_the_tracking_camera_follows_the_cart(tracking):
    for x in (0.0, 3.0, -40.0):
        assert abs(cart_column(tracking.frame(state(x))) - WIDTH / 2) < 8


def test_the_arrow_appears_and_flips_with_the_action(tracking):
    none, push, pull = (tracking.frame(state(action=a)).astype(int) for a in (2, 0, 1))
    centre = cart_column(none.astype(np.uint8))
    sides = []
    for frame in (push, pull):
        changed = np.abs(frame - none).sum(axis=2) > 60
        assert changed.sum() > 40, "the arrow does not show"
        sides.append(np.nonzero(changed)[1].mean() - centre)
    assert sides[0] > 5 and sides[1] < -5     # +F points to +x (right), -F to the left


def test_the_overlay_reads_time_trial_angle_and_reward():
    lines = rendering.caption(rendering.State(3, 12.345, np.array([0.0, np.radians(-4.2)]),
                                              np.zeros(2), 0, -1.0))
    assert lines == ("trial 3   t 12.35 s", "pole angle -4.2°", "reward -1")


def test_full_hd_renders():
    renderer = rendering.Renderer(1920, 1080)
    frame = renderer.frame(state(action=0))
    renderer.close()
    assert frame.shape == (1080, 1920, 3) and frame.std() > 20


def test_a_failed_render_leaves_no_file(tmp_path):
    target = tmp_path / "v.mp4"
    target.write_bytes(b"old")

    def broken():
        yield np.zeros((48, 64, 3), np.uint8)
        raise RuntimeError("the renderer failed")

    with pytest.raises(RuntimeError, match="renderer failed"):
        video.write(target, broken(), 64, 48)
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


@pytest.mark.parametrize("kwargs, error, match", [
    ({"width": 97}, ValueError, "even width and height"),
    ({"width": 2000}, ValueError, "width must be an integer <= 1920"),
    ({"height": 0}, ValueError, "height must be an integer >= 1"),
    ({"camera": "side"}, ValueError, "camera must be one of"),
    ({"fps": 30}, ValueError, "fps must be 50 divided by a whole number"),
    ({"seconds": -1.0}, ValueError, "seconds must be positive"),
    ({"task": "swing"}, ValueError, "unknown task 'swing'"),
    ({"policy": "bang-bang"}, TypeError, "policy must be a callable"),
    ({"path": "v.avi"}, ValueError, r"must end in one of \('.mp4', '.gif'\)"),
])
def test_bad_arguments_fail_before_any_work(tmp_path, kwargs, error, match):
    arguments = {"path": tmp_path / "v.mp4", "policy": BangBang(), "width": 64,
                 "height": 48, **kwargs}
    if not str(arguments["path"]).startswith(str(tmp_path)):
        arguments["path"] = tmp_path / arguments["path"]
    with pytest.raises(error, match=match):
        rendering.render_rollout(**arguments)
    assert list(tmp_path.iterdir()) == []


def test_a_recording_keeps_the_states_of_every_trial():
    env = tasks.load("cartpole", "balance", {"random": 4})
    recording = rendering.Recording(tasks.load("cartpole", "balance", {"random": 4}))
    policy = RandomActions(2)
    states = list(rendering.rollout(env, policy, 150))
    list(rendering.rollout(recording, RandomActions(2), 150))
    # random actions fail within 150 steps: the rollout goes on to the next trial
    assert len(recording.trials) >= 2 and states[-1].trial == len(recording.trials)
    kept = [s for trial in recording.trials for s in trial][:150]
    for ours, theirs in zip(states, kept):
        assert ours.trial == theirs.trial and ours.action == theirs.action
        np.testing.assert_array_equal(ours.qpos, theirs.qpos)
    first = recording.trials[0]
    assert abs(np.degrees(first[-1].qpos[1])) >= 12 and first[-1].reward == -1.0
    assert first[0].reward is None and first[-1].action is None


def test_the_montage_cuts_long_trials_after_their_cards():
    def trial(number, steps):
        return [rendering.State(number, 0.02 * i, np.zeros(2), np.zeros(2), 0, 0.0)
                for i in range(steps + 1)]

    items = rendering.montage([(("Trial 1", "failed"), trial(1, 10)),
                               (("Trial 2", "balanced"), trial(2, 500))],
                              card_seconds=0.5, head_seconds=1.0, tail_seconds=1.0)
    kinds = [type(item).__name__ for item in items]
    assert kinds == ["Card"] + ["State"] * 11 + ["Card"] + ["State"] * 50 + ["Card"] + \
        ["State"] * 50
    assert items[0].lines == ("Trial 1", "failed") and items[12].lines[0] == "Trial 2"
    assert items[63].lines[0] == "… 8 s later …"
    assert [s.time for s in items[13:15]] == [0.0, 0.02] and items[-1].time == 10.0
    assert rendering.frame_count(items) == 25 + 11 + 25 + 50 + 30 + 50
