"""Ctrl-C held where it would leave a record half written.

`held()` holds SIGINT while a block runs and delivers it when the block ends: `rl.common.io`'s
writers, since an interrupt inside numpy's zip writer surfaces as zipfile's ValueError,
not as the KeyboardInterrupt. `only_inside(call)` makes SIGINT raise KeyboardInterrupt
only while `call` runs, and holds it elsewhere until `call` next starts or a check says
so. Optuna marks a trial failed when its objective raises KeyboardInterrupt, but not
when the interrupt lands in its own bookkeeping around it (creating the trial, writing
its result): there it would leave the trial running in the study for good
(`rl.tune.optimize`).
"""

import contextlib
import signal
import threading


def _handled_here():
    """Whether SIGINT can be handled by this thread: the main thread, with a Python handler."""
    return (threading.current_thread() is threading.main_thread()
            and callable(signal.getsignal(signal.SIGINT)))


@contextlib.contextmanager
def held():
    """SIGINT held while the block runs, then given to the handler it replaced (Python's
    default raises KeyboardInterrupt there). Blocks nest; usable as a decorator. Outside
    the main thread, or where SIGINT is ignored or not Python's, nothing changes."""
    if not _handled_here():
        yield
        return
    came = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: came.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if came:
            previous(signal.SIGINT, came[0])


@contextlib.contextmanager
def only_inside(call):
    """(`call`, interruptible only while it runs; a check that raises a held interrupt).

    Outside the main thread, or where SIGINT is not Python's default handler (ignored,
    or the caller's own), nothing changes: `call` itself and a check that does nothing."""
    state = {"running": False, "held": False}

    def check():
        if state["held"]:
            state["held"] = False
            raise KeyboardInterrupt

    def guarded(*args, **kwargs):
        check()
        state["running"] = True
        try:
            return call(*args, **kwargs)
        finally:
            state["running"] = False

    def handler(signum, frame):
        if state["running"]:
            raise KeyboardInterrupt
        state["held"] = True

    if not _handled_here() or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield call, lambda: None
        return
    signal.signal(signal.SIGINT, handler)
    try:
        yield guarded, check
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
