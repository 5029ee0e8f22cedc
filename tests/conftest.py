"""Imported by pytest before any test module: `tasks` first, so that the package picks
the GL backend (`tasks.gl`) before a test module imports dm_control.

The tests that interrupt a script (Ctrl-C, SIGINT) need the interrupt to reach it. A
shell that starts the suite in the background ignores SIGINT in it, and the scripts it
starts inherit that, so an ignored SIGINT is made live again here: Python's own handler,
which a child replaces by the default when it starts, and then installs its own."""

import signal

import tasks  # noqa: F401

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
