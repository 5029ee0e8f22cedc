"""`tasks.live_process.ViewProcess`, the live view in a child process: what it refuses,
what it does once stopped, and frames that never block the caller (real child, real
sockets; the serving itself is tested beside the in-process view, tests/tasks/test_live_view.py)."""

import pytest

from live_helpers import free_port, is_free
from tasks.live_process import ViewProcess


def test_show_after_close_is_an_error_and_close_twice_is_safe():
    view = ViewProcess(port=free_port())
    view.show([0.0, 0.1], [0.0, 0.0], "trial 1")
    view.close()
    view.close()
    assert is_free(view.port)
    with pytest.raises(RuntimeError, match="the viewer process has stopped"):
        view.show([0.0, 0.1], [0.0, 0.0])


def test_frames_never_block_and_the_ones_without_room_are_counted():
    with ViewProcess(port=free_port()) as view:
        for i in range(20_000):                 # far more than the pipe holds
            view.show([0.0, 0.001 * (i % 100)], [0.0, 0.0], f"frame {i}")
        assert 0 <= view.dropped < 20_000


@pytest.mark.parametrize("kwargs, error", [({"public": 1}, TypeError),
                                           ({"port": -1}, ValueError),
                                           ({"port": "8080"}, TypeError)])
def test_bad_arguments_are_refused_before_a_child_starts(kwargs, error):
    with pytest.raises(error):
        ViewProcess(**kwargs)


def test_the_state_is_checked_before_it_is_sent():
    with ViewProcess(port=free_port()) as view:
        with pytest.raises(ValueError, match="shape"):
            view.show([0.0, 0.1, 0.2], [0.0, 0.0])
        assert view.dropped == 0
