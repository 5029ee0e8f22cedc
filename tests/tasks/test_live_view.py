"""The live view: MuJoCo Studio's real web viewer serving the cart-pole, in this process
and in a child process, on real sockets."""

import socket
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

from live_helpers import free_port, is_free, listen, outward_address
from tasks.live_process import ViewProcess
from tasks.live_view import DEFAULT_PORT, LiveView, caption, check_port


def fetch(url):
    with urllib.request.urlopen(url, timeout=30) as response:
        return response.status, response.read()


def real_threads():
    """The threads this process started: a `_DummyThread` stands for a thread started
    outside `threading` (by a C library) and leaves the list when that thread ends, which
    an earlier test's library may do at any time."""
    return {thread for thread in threading.enumerate()
            if not isinstance(thread, threading._DummyThread)}


@pytest.mark.parametrize("kind", [LiveView, ViewProcess])
def test_serves_the_page_on_loopback_and_frees_everything_on_close(kind):
    threads = real_threads()
    port = free_port()
    with kind(port=port) as view:
        assert (view.host, view.port, view.url) == ("127.0.0.1", port,
                                                     f"http://127.0.0.1:{port}/")
        status, page = fetch(view.url)
        assert status == 200 and b"MuJoCo Web Viewer" in page
        status, model = fetch(view.url + "model")
        assert status == 200 and len(model) > 1000
        assert not is_free(port)
        view.show([0.5, 0.1], [0.0, 0.0], "trial 1")
    assert real_threads() == threads
    assert is_free(port)
    with pytest.raises(urllib.error.URLError):
        fetch(f"http://127.0.0.1:{port}/")


@pytest.mark.parametrize("kind", [LiveView, ViewProcess])
def test_a_busy_port_is_an_error_naming_it(kind):
    port = free_port()
    with listen(port):
        with pytest.raises(ValueError, match=f"port {port} is busy"):
            kind(port=port)


def test_the_default_port_moves_on_when_taken():
    try:
        held = listen(DEFAULT_PORT)
    except OSError:
        held = None        # taken already: by someone else, which serves as well
    try:
        with LiveView() as view:
            assert view.port != DEFAULT_PORT and DEFAULT_PORT < view.port < DEFAULT_PORT + 20
            assert fetch(view.url)[0] == 200
    finally:
        if held is not None:
            held.close()


def test_only_this_machine_connects_unless_public():
    address = outward_address()
    port = free_port()
    with LiveView(port=port) as view:
        assert view.host == "127.0.0.1"
        if address is not None:
            with pytest.raises(OSError):
                socket.create_connection((address, port), timeout=5).close()
    with LiveView(port=port, public=True) as view:
        assert view.host in ("::", "0.0.0.0")
        if address is not None:
            socket.create_connection((address, port), timeout=5).close()


@pytest.mark.parametrize("port, error", [(0, ValueError), (65536, ValueError),
                                         (-1, ValueError), ("8080", TypeError),
                                         (8080.0, TypeError), (True, TypeError)])
def test_bad_ports_are_rejected(port, error):
    with pytest.raises(error, match="port"):
        check_port(port)
    with pytest.raises(error, match="port"):
        ViewProcess(port=port)


def test_show_checks_the_state():
    with LiveView(port=free_port()) as view:
        with pytest.raises(ValueError, match="shape"):
            view.show([0.0, 0.1, 0.2], [0.0, 0.0])
        view.show(np.array([1.0, -0.1]), (0.5, 0.0), "ok")
        np.testing.assert_array_equal(view.data.qpos, [1.0, -0.1])


def test_caption_reads_in_degrees_and_newtons():
    text = caption("seed 3, trial 7", 1.26, np.radians(-4.5), -20.0)
    assert text.splitlines()[0] == "seed 3, trial 7"
    assert "1.26 s" in text and "-4.50 deg" in text and "-20 N" in text
