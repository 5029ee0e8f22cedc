"""Sweeps (`rl.runners.sweep`): 2 local workers against 1, and Dask's cost per job against the pool's.

Scaling. Ours: 8 equal jobs (4 with --quick; CMAC fits on 8 seeds, each its own hash
seed; the same jobs in both modes) on `rl.runners.sweep.local_pool` of 2 workers, the
spawn pool of `Engine(workers=2)`; peer: the same jobs on a pool of 1 worker. Both count
their pool's start-up (a worker imports the lab and compiles its kernels), as a sweep
does, so jobs must be long for it to amortise: --quick runs fewer jobs, never shorter
ones. Jobs per second, target 1.6. (Against `Engine(workers=1)`, which runs jobs in the
calling process, already warm, the start-up would be the 2-worker side's alone.)

Overhead. Tiny jobs (SVI on one seed for one step) submitted to a warm
`distributed.LocalCluster` of 2 worker processes on 127.0.0.1 (ours) and to a warm
spawn `ProcessPoolExecutor` of 2 (peer), as `rl.runners.sweep` submits them; jobs per second.
The row's name gives Dask's extra time per job, 1/ours - 1/peer; the target, 0.1,
bounds it at 9 pool-job times (tens of ms), negligible against jobs of seconds.
"""

import concurrent.futures
import logging
import multiprocessing
import time

from benchmarks.common import Comparison
from rl.runners import sweep
from rl.experiments.registry import EXPERIMENTS

JOBS = 8
SAMPLES = 240_000   # per job: long enough for the pool's start-up to amortise
TINY_JOBS = 64


def _seconds(workers, jobs):
    start = time.perf_counter()
    records = list(sweep.local_pool(EXPERIMENTS["cmac"], jobs, workers))
    assert all(r["status"] == "ok" for r in records), [r["error"] for r in records]
    return time.perf_counter() - start


def scaling(quick):
    count = JOBS // 2 if quick else JOBS
    jobs = sweep.Sweep(EXPERIMENTS["cmac"], range(8), {"samples": SAMPLES},
                       {"hash_seed": list(range(count))}).jobs()
    one = _seconds(1, jobs)
    two = _seconds(2, jobs)
    return Comparison(f"sweep {count} equal jobs (CMAC fits, {SAMPLES} samples), 2 local "
                      f"workers vs 1", count / two, count / one, "jobs/s", 1.6)


def _rate(submit, count):
    svi = EXPERIMENTS["svi"]
    job = sweep.Sweep(svi, [0], {"steps": 1, "window": 1}).jobs()[0]
    for future in [submit(sweep.run_job, svi, job.config, job.seeds) for _ in range(2)]:
        future.result()         # warm: every worker has imported the lab
    start = time.perf_counter()
    futures = [submit(sweep.run_job, svi, job.config, job.seeds) for _ in range(count)]
    for future in futures:
        future.result()
    return count / (time.perf_counter() - start)


def overhead(quick):
    from distributed import Client, LocalCluster

    count = TINY_JOBS // 4 if quick else TINY_JOBS
    with concurrent.futures.ProcessPoolExecutor(
            2, mp_context=multiprocessing.get_context("spawn")) as pool:
        local = _rate(pool.submit, count)
    with sweep.quiet_dask(), \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        dask = _rate(lambda *a: client.submit(*a, pure=False), count)
    extra = 1e3 * (1 / dask - 1 / local)
    return Comparison(f"sweep tiny jobs, Dask LocalCluster(2) vs local pool(2): "
                      f"{extra:+.1f} ms/job", dask, local, "jobs/s", 0.1)


def compare(quick):
    return [scaling(quick), overhead(quick)]
