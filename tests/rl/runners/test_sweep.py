"""Sweeps (rl.runners.sweep): the grid, the JSONL log under a kill, resume, the local pool and a
real Dask LocalCluster on the loopback address with a worker killed mid-job."""

import contextlib
import hashlib
import json
import logging
import os
import pathlib
import platform
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import psutil
import pytest

from rl.common import io
from rl.runners import sweep
from rl.experiments import svic_study, sweep_summary
from rl.experiments.registry import EXPERIMENTS

ROOT = pathlib.Path(__file__).resolve().parents[3]
# SVI jobs of about a second each (the kill tests need jobs that are still running).
LONG = {"steps": 400_000}


def svi_sweep(seeds=range(4), **base):
    return sweep.Sweep(EXPERIMENTS["svi"], seeds, {"steps": 2000, **base},
                       {"greedy_probability": [0.5, 0.85], "learning_rate": [0.1, 0.2]})


def by_key(records):
    return {r["key"]: r for r in records}


# -- the grid ---------------------------------------------------------------------------


def test_grid_expands_variants_times_grid_with_later_settings_winning():
    spec = sweep.Sweep(EXPERIMENTS["svi"], {"first": 10, "count": 3},
                       {"steps": 1000, "discount": 0.3},
                       {"discount": [0.4, 0.5], "window": [100, 200, 300]},
                       (("slow", {"learning_rate": 0.05}), ("greedy", {"greedy_probability": 1.0,
                                                                      "discount": 0.9})))
    jobs = spec.jobs()
    assert len(jobs) == 2 * 2 * 3 and len({j.key for j in jobs}) == 12
    assert spec.parameters == ["variant", "discount", "window"]
    assert [j.name for j in jobs[:4]] == ["slow, discount=0.4, window=100",
                                          "slow, discount=0.4, window=200",
                                          "slow, discount=0.4, window=300",
                                          "slow, discount=0.5, window=100"]
    last = jobs[-1]
    assert last.params == {"variant": "greedy", "discount": 0.5, "window": 300}
    assert last.config == {"greedy_probability": 1.0, "discount": 0.5, "learning_rate": 0.1,
                           "steps": 1000, "window": 300}
    assert all(j.seeds == [10, 11, 12] for j in jobs)
    # The fingerprint names the jobs: other seeds or values make another sweep.
    assert spec.fingerprint() == sweep.Sweep.from_dict(spec.to_dict(), EXPERIMENTS).fingerprint()
    assert spec.fingerprint() != sweep.Sweep(EXPERIMENTS["svi"], [10, 11], spec.base, spec.grid,
                                             spec.variants).fingerprint()


def test_toml_sweep_with_tuple_settings(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('experiment = "svic"\nseeds = [0, 1]\n[base]\nmax_trials = 2\n'
                    '[grid]\nresolution = [[3, 3, 3], [4, 4, 4]]\n'
                    '[[variants]]\nname = "trace"\ntrace = 0.8\n')
    spec = sweep.Sweep.from_toml(path, EXPERIMENTS)
    assert [j.name for j in spec.jobs()] == ["trace, resolution=3,3,3", "trace, resolution=4,4,4"]
    assert spec.jobs()[1].config["resolution"] == [4, 4, 4]


@pytest.mark.parametrize("kwargs, message", [
    ({"experiment": "nope"}, "experiment must be one of"),
    ({"seeds": []}, "seeds must be a non-empty list"),
    ({"seeds": [1, 1]}, "seeds must be distinct"),
    ({"grid": {"steps": []}}, "grid.steps must be a non-empty list"),
    ({"grid": {"speed": [1]}}, "unknown StabilizationConfig settings ['speed']"),
    ({"grid": {"greedy_probability": [0.5, 1.5]}}, "{'greedy_probability': 1.5}: "
                                                    "greedy_probability ξ must lie in [0, 1]"),
    ({"variants": (("a", {}), ("a", {}))}, "variant names must be distinct"),
])
def test_bad_sweeps_fail_naming_the_value(kwargs, message):
    fields = {"experiment": "svi", "seeds": [0], **kwargs}
    with pytest.raises(ValueError) as error:
        sweep.Sweep.from_dict(fields, EXPERIMENTS)
    assert message in str(error.value)


def test_a_sweep_runs_an_experiment_value_not_a_name():
    with pytest.raises(TypeError, match="experiment must be an Experiment, got 'svi'"):
        sweep.Sweep("svi", [0])
    with pytest.raises(TypeError, match="experiment must be an Experiment"):
        list(sweep.execute("svi", svi_sweep([0]).jobs()))
    with pytest.raises(TypeError, match="config_type must be a dataclass type"):
        sweep.Experiment("x", dict, len, {"m": "a metric"})
    with pytest.raises(ValueError, match="metrics must be a non-empty dict"):
        sweep.Experiment("x", EXPERIMENTS["svi"].config_type, len, {})


# Keys and fingerprints of sweeps whose run directories exist: they must never change.
PINNED = [
    ({"experiment": "svi", "seeds": {"first": 10, "count": 3},
      "base": {"steps": 1000, "discount": 0.3},
      "grid": {"discount": [0.4, 0.5], "window": [100, 200]},
      "variants": [{"name": "slow", "learning_rate": 0.05},
                   {"name": "greedy", "greedy_probability": 1.0}]},
     "8912fb5e8b3e658cb5309946c8cbf62464643cc887b3229a152934d63bdc6718",
     ["369bde7d7a1616a1", "6213419969dba3de", "1de12e57a758324c", "9e8d7681c475d723",
      "5bf774fe0ed83e0b", "c9feaeebeaa1716e", "62c61cd1182d7fe1", "56d7428ec1389e9b"]),
    ({"experiment": "cmac", "seeds": [0, 1, 2], "base": {"samples": 500},
      "grid": {"num_storage": [16, 64]}},
     "59d3e868fd2c53d4181d9d54bade6d6aa5e225c8ed687e32c2554806056236f4",
     ["f983bade5021b11b", "45bfe0b2ca4230fb"]),
]


@pytest.mark.parametrize("data, fingerprint, keys", PINNED)
def test_job_keys_fingerprints_and_manifests_stay_as_they_were(tmp_path, data, fingerprint, keys):
    spec = sweep.Sweep.from_dict(data, EXPERIMENTS)
    assert [job.key for job in spec.jobs()] == keys
    assert spec.fingerprint() == fingerprint
    saved = spec.to_dict()
    assert saved["experiment"] == data["experiment"] and json.loads(json.dumps(saved)) == saved
    assert sweep.Sweep.from_dict(saved, EXPERIMENTS).fingerprint() == fingerprint
    # A run directory made before is still this sweep's.
    (tmp_path / sweep.MANIFEST).write_text(json.dumps({"sweep": saved, "fingerprint": fingerprint,
                                                       "jobs": len(keys), "versions": {}}))
    assert sweep.claim(spec, tmp_path) == tmp_path


@pytest.mark.parametrize("experiment, settings", [("svi", {"steps": 3000}),
                                                  ("cmac", {"samples": 3000, "num_storage": 16}),
                                                  ("svic", {"max_trials": 3, "time_limit": 1.0})])
def test_a_seeds_result_does_not_depend_on_its_batch(experiment, settings):
    config = sweep.build_config(EXPERIMENTS[experiment], settings)
    run_seeds = EXPERIMENTS[experiment].run_seeds
    alone = run_seeds(config, [7])
    batch = run_seeds(config, [3, 7, 11])
    assert [r["seed"] for r in batch] == [3, 7, 11]
    def without_index(row):     # a trial record's "index" is its place in the batch's list
        return {k: ([{**r, "index": None} for r in v] if k == "records" else v)
                for k, v in row.items()}
    assert without_index(batch[1]) == without_index(alone[0]) and batch[0] != batch[1]


# -- resume and the local pool ----------------------------------------------------------


def test_a_killed_sweep_resumes_running_only_the_rest(tmp_path):
    spec = svi_sweep(**LONG)
    out = tmp_path / "run"
    command = [sys.executable, str(ROOT / "scripts" / "sweep.py"), "--experiment", "svi",
               "--seeds", "0-3", "--set", f"steps={LONG['steps']}", "--grid",
               "greedy_probability=0.5,0.85", "--grid", "learning_rate=0.1,0.2",
               "--workers", "1", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while len(io.read_jsonl(out / sweep.RESULTS)[0]) < 1:
            assert process.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.02)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    before = sweep.load(out, spec)
    assert 1 <= len(before) < 4
    ran = []
    records = sweep.run(spec, out, progress=ran.append)
    assert len(ran) == 4 - len(before)
    assert {r["key"] for r in ran}.isdisjoint(r["key"] for r in before)
    logged, _ = io.read_jsonl(out / sweep.RESULTS)
    assert sorted(r["key"] for r in logged) == sorted(j.key for j in spec.jobs())
    reference = list(sweep.execute(spec.experiment, spec.jobs()))
    assert ({k: r["results"] for k, r in by_key(records).items()}
            == {k: r["results"] for k, r in by_key(reference).items()})
    assert records[0]["versions"]["lab"] == json.loads(
        (out / sweep.MANIFEST).read_text())["versions"]["lab"]
    assert sweep.run(spec, out, progress=ran.append) == records and len(ran) == 4 - len(before)


def test_ctrl_c_stops_a_pool_of_two_at_once_with_one_line(tmp_path):
    out = tmp_path / "run"
    command = [sys.executable, str(ROOT / "scripts" / "sweep.py"), "--experiment", "svi",
               "--seeds", "0", "--set", "steps=100000000", "--grid",
               "greedy_probability=0.5,0.85", "--workers", "2", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True)
    parent = psutil.Process(process.pid)
    workers = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and sum(
                child.cpu_times().user > 0.5 for child in parent.children()) < 2:
            assert process.poll() is None, "the sweep ended before the interrupt"
            time.sleep(0.1)
        workers = parent.children(recursive=True)
        process.send_signal(signal.SIGINT)          # the parent alone, as `kill -INT` does
        _, stderr = process.communicate(timeout=30)
        assert process.returncode == 130 and "Traceback" not in stderr, stderr
        assert stderr.strip().splitlines()[-1] == (
            f"interrupted: {out} keeps the finished jobs; the same command runs the rest")
        _, alive = psutil.wait_procs(workers, timeout=10)
        assert alive == []
    finally:
        for leftover in [process, *workers]:
            with contextlib.suppress(psutil.NoSuchProcess, ProcessLookupError):
                leftover.kill()


def test_a_directory_of_another_sweep_is_refused(tmp_path):
    sweep.run(svi_sweep(seeds=[0]), tmp_path)
    with pytest.raises(ValueError, match="holds a different sweep"):
        sweep.run(svi_sweep(seeds=[0, 1]), tmp_path)


def test_local_pool_study_is_bit_identical_to_one_process():
    config = dict(seeds=2, max_trials=3, time_limit=1.0,
                  variants="defaults,trace 0.8,ξ 1 (no exploration)")
    one = svic_study.run(svic_study.StudyConfig(workers=1, **config))
    pool = svic_study.run(svic_study.StudyConfig(workers=2, **config))
    assert [r["records"] for r in pool["rows"]] == [r["records"] for r in one["rows"]]
    assert [r["stats"] for r in pool["rows"]] == [r["stats"] for r in one["rows"]]
    study = svic_study.StudyConfig(**config)
    assert [r["records"] for r in pool["rows"]] == [
        svic_study.common.train(study.svic_config(r["name"]), study.seed_list)[1]
        for r in pool["rows"]]


def test_a_killed_local_worker_stops_the_sweep_and_a_rerun_finishes_it(tmp_path):
    spec = svi_sweep(**LONG)
    me = psutil.Process()

    def kill_a_worker():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            workers = [p for p in me.children() if "multiprocessing" in " ".join(p.cmdline())
                       and "resource_tracker" not in " ".join(p.cmdline())]
            if len(workers) == 2 and (tmp_path / sweep.RESULTS).exists():
                time.sleep(0.3)     # into its first job
                workers[0].send_signal(signal.SIGKILL)
                return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_a_worker)
    killer.start()
    with pytest.raises(sweep.WorkerLost, match="run the same sweep again"):
        sweep.run(spec, tmp_path, sweep.Engine(workers=2))
    killer.join()
    assert len(sweep.load(tmp_path, spec)) < 4
    records = sweep.run(spec, tmp_path, sweep.Engine(workers=2))
    assert [r["key"] for r in records] == [j.key for j in spec.jobs()]
    assert all(r["status"] == "ok" for r in records)


# -- a real Dask LocalCluster on the loopback address -----------------------------------


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as local:
        yield local


def test_a_raising_job_is_recorded_with_its_traceback_and_the_sweep_goes_on(cluster, tmp_path):
    spec = svi_sweep(seeds=[0, 1])
    jobs = spec.jobs()
    # A job whose worker rejects its settings (as a worker of another lab version would).
    jobs[1] = jobs[1]._replace(config={**jobs[1].config, "greedy_probability": 2.0})
    engine = sweep.Engine(scheduler=cluster.scheduler_address, retries=1)
    records = by_key(sweep.execute(spec.experiment, jobs, engine))
    assert sorted(records) == sorted(j.key for j in jobs)
    bad = records[jobs[1].key]
    assert bad["status"] == "error" and bad["results"] is None
    assert bad["error"].startswith("ValueError: greedy_probability ξ must lie in [0, 1]")
    assert "stabilization.py" in bad["traceback"] and "__post_init__" in bad["traceback"]
    assert all(records[j.key]["status"] == "ok" for j in jobs if j is not jobs[1])
    summary = sweep_summary.summarize(spec, list(records.values()))
    assert [j["name"] for j in summary["failed"]] == [jobs[1].name]
    sweep_summary.write(summary, tmp_path)
    assert f"- {jobs[1].name}: `ValueError: greedy_probability" in (
        tmp_path / "summary.md").read_text()


def test_the_command_line_runs_a_sweep_on_a_dask_scheduler(cluster, tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "sweep.py"),
                             "--experiment", "cmac", "--seeds", "0-2", "--set", "samples=500",
                             "--grid", "num_storage=16,64", "--scheduler",
                             cluster.scheduler_address, "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"2 of 2 jobs to run on the Dask cluster at {cluster.scheduler_address}" in result.stdout
    records = sweep.load(tmp_path)
    assert sorted(r["name"] for r in records) == ["num_storage=16", "num_storage=64"]
    assert all(r["status"] == "ok" and len(r["results"]) == 3 for r in records)
    summary = (tmp_path / "summary.md").read_text()
    assert "| num_storage | seeds | rmse: median (quartiles) | reached |" in summary
    assert (tmp_path / "sweep_num_storage.png").read_bytes()[:4] == b"\x89PNG"


def test_a_worker_killed_mid_job_costs_only_a_rerun(cluster, tmp_path):
    from distributed import Client

    spec = svi_sweep(steps=2_000_000)      # jobs of a second or two
    killed = {}
    with Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_a_busy_worker():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                busy = {w: keys for w, keys in client.processing().items() if keys and w in pids}
                if busy:
                    time.sleep(0.3)      # into the job
                    worker, keys = next(iter(busy.items()))
                    killed.update(worker=worker, keys=list(keys), pid=pids[worker])
                    os.kill(pids[worker], signal.SIGKILL)
                    return
                time.sleep(0.02)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        records = sweep.run(spec, tmp_path, sweep.Engine(scheduler=cluster.scheduler_address))
        killer.join()
        assert killed, "no worker was killed"
        assert killed["worker"] not in client.run(os.getpid)   # its nanny started another
    logged, _ = io.read_jsonl(tmp_path / sweep.RESULTS)
    assert sorted(r["key"] for r in logged) == sorted(j.key for j in spec.jobs())
    assert all(r["status"] == "ok" for r in records)
    job = next(j for j in spec.jobs() if f"sweep-{j.key}" in killed["keys"])
    rerun = by_key(records)[job.key]
    assert rerun["pid"] != killed["pid"]       # it finished on another worker process
    assert rerun["results"] == sweep.run_job(spec.experiment, job.config, job.seeds)["results"]


# -- the command line -------------------------------------------------------------------


@pytest.mark.parametrize("args, message", [
    (["--experiment", "svi"], "without a TOML file, --experiment and --seeds are needed"),
    (["--experiment", "svi", "--seeds", "0-1", "--grid", "speed=1,2"],
     "unknown StabilizationConfig settings ['speed']"),
    (["--experiment", "svi", "--seeds", "0-1", "--local-cluster", "0"],
     "local_cluster must be an integer >= 1"),
])
def test_a_bad_command_line_exits_2_with_one_line(tmp_path, args, message):
    sys.path.insert(0, str(ROOT / "scripts"))
    import sweep as sweep_script
    from script_helpers import run_main

    result = run_main(sweep_script.main, [*args, "--out", str(tmp_path / "run")])
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and message in errors[0]
    assert not (tmp_path / "run" / sweep.RESULTS).exists()


def test_engine_verbose_is_a_bool():
    with pytest.raises(TypeError, match="verbose must be True or False, got 'yes'"):
        sweep.Engine(local_cluster=1, verbose="yes")


@pytest.mark.parametrize("verbose", [False, True])
def test_dask_logs_below_warning_show_only_with_verbose(tmp_path, verbose):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "sweep.py"),
                             "--experiment", "cmac", "--seeds", "0", "--set", "samples=200",
                             "--local-cluster", "1", "--out", str(tmp_path),
                             *["--verbose"] * verbose],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert [r["status"] for r in sweep.load(tmp_path)] == ["ok"]
    info = [line for line in result.stderr.splitlines() if "INFO" in line]
    if verbose:     # the scheduler's (this process) and the worker's (its own process)
        assert any("distributed.scheduler" in line for line in info), result.stderr
        assert any("distributed.worker" in line for line in info), result.stderr
    else:
        assert info == []


def test_versions_name_the_lock_this_checkout_installs():
    lock = ROOT / "requirements.lock"
    found = sweep.versions()
    assert found["lock_sha256"] == hashlib.sha256(lock.read_bytes()).hexdigest()
    assert found["numpy"] == np.__version__ and found["python"] == platform.python_version()
