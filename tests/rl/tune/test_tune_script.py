"""scripts/tune.py: its command line, studies shared by processes, a killed run
resumed by the same command, Ctrl-C."""

import os
import pathlib
import signal
import sqlite3
import subprocess
import sys
import time

import optuna
import pytest

from rl import tune
from tune_helpers import states

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import tune as tune_script  # noqa: E402
from script_helpers import run_main  # noqa: E402

TINY_FLAGS = ["--experiment", "svic", "--seeds", "0-1", "--report-seeds", "10-11",
              "--set", "max_trials=3", "--set", "time_limit=0.4", "--set", "greedy_trials=false",
              "--float", "learning_rate=0.05:0.9:log", "--int", "num_partitions=2:6"]
ENV = {**os.environ, "PYTHONPATH": str(SCRIPTS.parent)}


def script(*args):
    return subprocess.Popen([sys.executable, str(SCRIPTS / "tune.py"), *args], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def complete(db):
    """Complete trials in an Optuna SQLite file, read without Optuna (no schema writes)."""
    try:
        with sqlite3.connect(db, timeout=5) as connection:
            return connection.execute(
                "SELECT count(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def wait_for_a_trial(process, db, limit=60):
    deadline = time.monotonic() + limit
    while complete(db) < 1:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no trial finished"
        time.sleep(0.1)


def test_help():
    result = run_main(tune_script.main, ["--help"])
    assert result.returncode == 0 and "--storage URL" in result.stdout


@pytest.mark.parametrize("flag, message", [
    (["--float", "learning_rate=0.9:0.1"], "parameter learning_rate: low must be below high"),
    (["--float", "bogus=0:1"], "parameter bogus: unknown SVICConfig field"),
])
def test_a_bad_range_exits_2_before_any_work(tmp_path, capsys, flag, message):
    with pytest.raises(SystemExit) as stop:
        tune_script.main([*TINY_FLAGS, *flag, "--out", str(tmp_path / "t")])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "t").exists()


def test_two_workers_share_one_study(tmp_path):
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    shared = [*TINY_FLAGS, "--storage", url, "--study", "shared", "--trials", "6", "--no-report"]
    workers = [script(*shared, "--seed", str(i), "--out", str(tmp_path / f"w{i}"))
               for i in range(2)]
    for worker in workers:
        _, err = worker.communicate(timeout=300)
        assert worker.returncode == 0, err
    trials = optuna.load_study(study_name="shared", storage=url).trials
    assert 6 <= len(trials) <= 7            # each worker finishes the trial it started
    assert [t.number for t in trials] == list(range(len(trials)))
    assert all(t.state.name == "COMPLETE" for t in trials)


def test_a_killed_run_resumes_with_the_same_command(tmp_path):
    args = [*TINY_FLAGS, "--trials", "4", "--no-report", "--out", str(tmp_path)]
    first = script(*args)
    wait_for_a_trial(first, tmp_path / "study.db")
    first.send_signal(signal.SIGKILL)
    first.communicate(timeout=60)
    done = complete(tmp_path / "study.db")
    second = script(*args)
    out, err = second.communicate(timeout=300)
    assert second.returncode == 0, err
    assert f"{4 - done} of 4 trials to run" in out
    assert states(tune.storage_url(tmp_path), "svic-learning").count("COMPLETE") == 4


def test_ctrl_c_stops_with_one_line_and_status_130(tmp_path):
    process = script(*TINY_FLAGS, "--trials", "50", "--out", str(tmp_path))
    wait_for_a_trial(process, tmp_path / "study.db")
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.strip()]
    assert lines[-1].startswith("interrupted: study 'svic-learning' keeps its finished trials")
    assert "Traceback" not in err
    assert "RUNNING" not in states(tune.storage_url(tmp_path), "svic-learning")
