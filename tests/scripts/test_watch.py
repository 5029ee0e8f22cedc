"""scripts/watch.py and train_svic.py --watch: one-line errors (their mains, in this
process), and as real subprocesses the URL, the warning of --public, and Ctrl-C
(SIGINT) leaving no process or port behind."""

import os
import pathlib
import signal
import subprocess
import sys
import urllib.request

import pytest

import tasks
from live_helpers import free_port, is_free, listen
from rl.svic import controllers

ROOT = pathlib.Path(__file__).resolve().parents[2]
WATCH = ROOT / "scripts" / "watch.py"
TRAIN = ROOT / "scripts" / "train_svic.py"
ENV = {**os.environ, "MUJOCO_GL": "egl"}
sys.path.insert(0, str(ROOT / "scripts"))

import train_svic  # noqa: E402
import watch  # noqa: E402


def run(script, *args, timeout=180):
    return subprocess.run([sys.executable, str(script), *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV)


def one_line_error(capsys, main, args, *words):
    with pytest.raises(SystemExit) as exit:
        main(args)
    assert exit.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "error:" in lines[0], lines
    for word in words:
        assert word in lines[0]


def test_help(capsys):
    with pytest.raises(SystemExit) as exit:
        watch.main(["--help"])
    out = capsys.readouterr().out
    assert exit.value.code == 0 and "--controller" in out and "--public" in out


@pytest.mark.parametrize("args, words", [
    (["--port", "0"], ["--port", "0"]),
    (["--port", "70000"], ["--port", "70000"]),
    (["--port", "http"], ["--port", "'http'"]),
    (["--speed", "0"], ["--speed"]),
    (["--controller", "no/such/run"], ["no/such/run"]),
    (["--kept", "b"], ["bang-bang is built in"]),
    (["--track-limit", "0"], ["track_limit"]),
])
def test_bad_arguments_are_one_line(capsys, args, words):
    one_line_error(capsys, watch.main, args, *words)


def test_a_busy_port_is_one_line_naming_it(capsys):
    port = free_port()
    with listen(port):
        one_line_error(capsys, watch.main, ["--port", str(port), "--steps", "1"], "--port",
                       str(port), "busy")


def test_ctrl_c_stops_it_cleanly():
    port = free_port()
    child = subprocess.Popen([sys.executable, str(WATCH), "--port", str(port)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=ENV)
    try:
        assert child.stdout.readline() == "controller: bang-bang (tasks.controllers.BangBang)\n"
        line = child.stdout.readline()
        assert line.startswith(f"watching at http://127.0.0.1:{port}/"), line
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30) as page:
            assert page.status == 200
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, err
    assert out.strip().splitlines()[-1] == "stopped"
    assert "Traceback" not in err and "Error" not in err, err
    assert "authentication" not in out + err          # loopback only: no warning
    assert is_free(port)
    viewers = subprocess.run(["pgrep", "-f", f"tasks.live_process --port {port}"],
                             capture_output=True, text=True)
    assert viewers.stdout == ""


def test_public_warns_and_steps_run_out():
    port = free_port()
    result = run(WATCH, "--port", str(port), "--public", "--steps", "60", "--speed", "50",
                 "--controller", "random")
    assert result.returncode == 0, result.stderr
    assert "no authentication" in result.stderr
    assert result.stdout.splitlines()[0] == "controller: random actions (stream 0)"
    assert result.stdout.splitlines()[1].startswith(f"watching at http://localhost:{port}/")
    assert result.stdout.strip().splitlines()[-1].startswith("stopped after ")
    assert is_free(port)


def test_train_svic_watch_streams_and_finishes(tmp_path, capsys):
    port = free_port()
    result = run(TRAIN, "--runs", "2", "--trials", "2", "--time-limit", "0.5", "--watch", "1",
                 "--port", str(port), "--out", str(tmp_path / "run"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[0] == f"watching at http://127.0.0.1:{port}/ (Ctrl-C to stop)"
    assert (tmp_path / "run" / "policies.json").exists()
    assert is_free(port)
    # the trained seed, watched: its kept policy, on the run's own task
    assert watch.main(["--controller", str(tmp_path / "run" / "kept.json"), "--seed", "1",
                       "--port", str(port), "--steps", "20", "--speed", "50"]) == 0
    controller = controllers.load(tmp_path / "run" / "kept.json", seed=1)
    task, task_kwargs = controller.task()
    env = tasks.load("cartpole", task, {**task_kwargs, "random": 0})
    timestep, trials = env.reset(), 1
    for _ in range(20):
        if timestep.last():
            timestep, trials = env.reset(), trials + 1
        timestep = env.step(controller.policy(timestep.observation))
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == f"controller: {controller.taken}"
    assert lines[-1] == f"stopped after {trials} trials"
    assert is_free(port)
    # the same run on another task: refused before any view opens
    one_line_error(capsys, watch.main, ["--controller", str(tmp_path / "run"), "--task",
                                        "barto", "--port", str(port)],
                   "trained on balance with an unbounded track", "asked for is barto")
    assert is_free(port)


@pytest.mark.parametrize("args, words", [
    (["--runs", "2", "--watch", "5"], ["--watch", "seed 5"]),
    (["--evaluate", "runs/x", "--watch"], ["--watch"]),
    (["--watch", "--port", "0"], ["--port"]),
])
def test_train_svic_bad_watch_is_one_line(tmp_path, capsys, args, words):
    one_line_error(capsys, train_svic.main, [*args, "--out", str(tmp_path / "run")], *words)
    assert not (tmp_path / "run").exists()
