"""A local process pool that a Ctrl-C stops at once.

`concurrent.futures.ProcessPoolExecutor.shutdown` waits for the jobs that are running,
so an interrupted sweep, study or reproduction would go on until they end. Inside
`spawn_pool`, leaving the block by an exception (KeyboardInterrupt included, or a
generator closed early) terminates the workers first: their running jobs are
abandoned, not awaited. Workers are spawned, not forked, so that each starts from a
clean interpreter (no copied threads, no inherited MuJoCo or GL state).
"""

import concurrent.futures
import contextlib
import multiprocessing


@contextlib.contextmanager
def spawn_pool(workers):
    """A `ProcessPoolExecutor` of `workers` spawned processes, stopped at once on an error."""
    pool = concurrent.futures.ProcessPoolExecutor(
        workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    except BaseException:
        # Python 3.11 has no public way to stop an executor's running workers
        # (ProcessPoolExecutor.terminate_workers arrives in 3.14): its private
        # _processes, {pid: multiprocessing.Process}, is the one handle on them.
        for process in list((pool._processes or {}).values()):
            process.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
