"""Ctrl-C held where it would leave a record half written.

`only_inside(call)` makes SIGINT raise KeyboardInterrupt only while `call` runs, and
holds it elsewhere until `call` next starts or a check says so. Optuna marks a trial
failed when its objective raises KeyboardInterrupt, but not when the interrupt lands in
its own bookkeeping around it (creating the trial, writing its result): there it would
leave the trial running in the study for good (`rl.tune.optimize`).
"""

import contextlib
import signal
import threading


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

    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield call, lambda: None
        return
    signal.signal(signal.SIGINT, handler)
    try:
        yield guarded, check
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
