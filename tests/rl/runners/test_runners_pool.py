"""The local process pool (`rl.runners.pool.spawn_pool`): jobs run in spawned workers, and
an error in the block stops the running ones at once instead of awaiting them."""

import os
import time

import pytest

from rl.runners.pool import spawn_pool


def test_a_block_that_ends_normally_gets_every_result_from_other_processes():
    with spawn_pool(2) as pool:
        futures = [pool.submit(pow, 2, i) for i in range(6)]
        workers = {pool.submit(os.getpid).result() for _ in range(4)}
    assert [f.result() for f in futures] == [1, 2, 4, 8, 16, 32]
    assert os.getpid() not in workers


def test_an_error_in_the_block_stops_a_running_job_without_waiting_for_it():
    start = time.monotonic()
    with pytest.raises(RuntimeError, match="stop"):
        with spawn_pool(1) as pool:
            pool.submit(os.getpid).result()             # the worker is up
            pending = pool.submit(time.sleep, 300)
            while not pending.running():
                time.sleep(0.01)
            raise RuntimeError("stop")
    assert time.monotonic() - start < 60
    assert pending.done()
