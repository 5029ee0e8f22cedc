"""The command-line experiments, run small, with their real outputs."""

import csv
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import benchmark  # noqa: E402
import cmac_demo  # noqa: E402
import explicit_model  # noqa: E402
import figure_1_2  # noqa: E402
import planning_table  # noqa: E402
import reproduce  # noqa: E402
from script_helpers import run_main  # noqa: E402

MAINS = {"figure_1_2": figure_1_2.main, "planning_table": planning_table.main,
         "explicit_model": explicit_model.main, "cmac_demo": cmac_demo.main,
         "benchmark": benchmark.main, "reproduce": reproduce.main}


@pytest.mark.parametrize("script", ["figure_1_2", "planning_table", "explicit_model",
                                    "benchmark", "reproduce"])
def test_help(script):
    result = run_main(MAINS[script], ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout


def test_figure_1_2_writes_every_run(tmp_path):
    out = figure_1_2.main(["--out", str(tmp_path / "f"), "--points", "3",
                           "--runs-per-point", "4", "--steps", "1500", "--seed", "2"])
    with open(out / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 12
    assert {row["exploration"] for row in rows} == {"0.0000", "0.5000", "1.0000"}
    config = json.loads((out / "config.json").read_text())
    assert config["runs_per_point"] == 4 and config["discount"] == 0.4
    report = (out / "report.md").read_text()
    assert "For ξ < 0.7 the earliest stable policy is optimal" in report
    assert (out / "figure_1_2.png").read_bytes()[:4] == b"\x89PNG"


def test_figure_1_2_is_deterministic(tmp_path):
    args = ["--points", "2", "--runs-per-point", "3", "--steps", "800"]
    first = figure_1_2.main(["--out", str(tmp_path / "a"), *args])
    second = figure_1_2.main(["--out", str(tmp_path / "b"), *args])
    assert (first / "runs.csv").read_text() == (second / "runs.csv").read_text()


def test_figure_1_2_rejects_a_short_grid(tmp_path, capsys):
    with pytest.raises(SystemExit):
        figure_1_2.main(["--out", str(tmp_path / "f"), "--points", "1"])
    assert "points must be an integer >= 2" in capsys.readouterr().err
    assert not (tmp_path / "f").exists()


def test_planning_table_finds_the_two_state_threshold(tmp_path):
    out = planning_table.main(["--out", str(tmp_path / "p"), "--grid", "200"])
    with open(out / "planning.csv") as f:
        rows = [row for row in csv.DictReader(f) if row["task"] == "two_state"]
    assert float(rows[1]["discount_from"]) == pytest.approx(0.9, abs=1e-8)
    report = (out / "report.md").read_text()
    assert "γ = 0.4" in report and "| yes |" in report and "| NO |" not in report


def test_explicit_model_comparison(tmp_path):
    out = explicit_model.main(["--out", str(tmp_path / "e"), "--runs", "5", "--steps", "3000",
                               "--checkpoints", "5"])
    with open(out / "curves.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 5 and float(rows[-1]["model_optimal"]) == 1.0
    assert (out / "explicit_model.png").exists()


def test_benchmark_writes_rows(tmp_path):
    benchmark.main(["--quick", "--only", "svi", "--out", str(tmp_path)])
    rows = json.loads((tmp_path / "benchmark.json").read_text())["rows"]
    assert set(rows[0]) == {"name", "ours", "peer", "unit", "ratio", "target"}
    assert rows[0]["ours"] > 0 and rows[0]["peer"] > 0


def test_benchmark_prints_a_dash_for_a_peer_figure_with_no_target(tmp_path, monkeypatch,
                                                                  capsys):
    from benchmarks import gym_vector

    monkeypatch.setattr(gym_vector, "NUM_ENVS", (4,))
    benchmark.main(["--quick", "--only", "gym_vector", "--out", str(tmp_path)])
    rows = json.loads((tmp_path / "benchmark.json").read_text())["rows"]
    peers = [row for row in rows if row["target"] is None]
    assert peers and all("no target" in row["name"] for row in peers)
    printed = [line for line in capsys.readouterr().out.splitlines()
               if line.startswith("gym make_vec n=4 vs SyncVectorEnv")]
    assert len(printed) == 1 and printed[0].split()[-1] == "—"


# Per script: settings that pass argparse's type check but cannot run.
OUT_OF_RANGE = [
    ("figure_1_2", ["--points", "1"], "--points"),
    ("figure_1_2", ["--runs-per-point", "1000000"], "--runs-per-point"),
    ("figure_1_2", ["--steps", "10", "--window", "500"], "--steps"),
    ("figure_1_2", ["--discount", "1.0"], "--discount"),
    ("figure_1_2", ["--learning-rate", "nan"], "--learning-rate"),
    ("figure_1_2", ["--seed", "-1"], "--seed"),
    ("planning_table", ["--tolerance", "1e-300"], "--tolerance"),
    ("planning_table", ["--max-discount", "1"], "--max-discount"),
    ("planning_table", ["--grid", "10000000"], "--grid"),
    ("explicit_model", ["--runs", "100000000"], "--runs"),
    ("explicit_model", ["--greedy-probability", "inf"], "--greedy-probability"),
    ("explicit_model", ["--checkpoints", "1"], "--checkpoints"),
    ("cmac_demo", ["--storage-min", "4294967296"], "--storage-min"),
    ("cmac_demo", ["--storage-min", "4294967296", "--storage-max", "8589934592"],
     "--storage-min"),
    ("cmac_demo", ["--resolution-1d", "100000000"], "--resolution-1d"),
    ("cmac_demo", ["--resolution-3d", "2000"], "--resolution-3d"),
    ("cmac_demo", ["--num-levels", "40"], "--num-levels"),
    ("cmac_demo", ["--coarsest", "100000"], "--coarsest"),
    ("cmac_demo", ["--num-partitions", "100000"], "--num-partitions"),
    ("cmac_demo", ["--level-storage", "4294967296"], "--level-storage"),
    ("cmac_demo", ["--seeds", "100000000"], "--seeds"),
    ("cmac_demo", ["--td-runs", "100000000"], "--td-runs"),
    ("cmac_demo", ["--noise", "-1"], "--noise"),
    ("benchmark", ["--only", "nothing"], "--only"),
    ("reproduce", ["--only", "nothing"], "--only"),
]


def _refused(capsys, main, argv, flag):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert len(err.splitlines()) == 1 and flag in err and "Traceback" not in err, err


@pytest.mark.parametrize("script, argv, flag", OUT_OF_RANGE)
def test_out_of_range_settings_exit_2_naming_the_flag(tmp_path, capsys, script, argv, flag):
    _refused(capsys, MAINS[script], argv + ["--out", str(tmp_path / "run")], flag)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("script", MAINS)
@pytest.mark.parametrize("under", ["", "run", "run/deeper"])
def test_out_on_a_file_exits_2_before_any_work(tmp_path, capsys, script, under):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep")
    _refused(capsys, MAINS[script], ["--out", str(blocker / under)], "--out")
    assert [p.name for p in tmp_path.iterdir()] == ["a_file"]
    assert blocker.read_text() == "keep"


# In a new interpreter too, for two of them (the test above covers every script's main):
# nothing but argparse's line reaches stderr.
@pytest.mark.parametrize("script", ["figure_1_2", "reproduce"])
def test_out_on_a_file_from_the_shell_is_one_line(tmp_path, script):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep")
    result = subprocess.run([sys.executable, str(SCRIPTS / f"{script}.py"), "--out",
                             str(blocker / "x")], capture_output=True, text=True, timeout=120,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    lines = [line for line in result.stderr.splitlines() if "GLFW" not in line
             and "warnings.warn" not in line]
    assert result.returncode == 2 and len(lines) == 1 and "--out" in lines[0], result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["a_file"]


def test_ctrl_c_in_figure_1_4_is_one_line_and_exit_130(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen([sys.executable, str(SCRIPTS / "figure_1_4.py"), "--seeds", "2",
                                "--out", str(out)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "MUJOCO_GL": "egl"})
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out / "config.json").exists():
        time.sleep(0.02)
    time.sleep(0.5)                     # into the training
    assert process.poll() is None, "figure_1_4.py ended before the interrupt"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "Traceback" not in stderr, stderr
    assert stderr.strip().splitlines()[-1] == (
        f"interrupted: {out} holds its config.json only; no results were written")
    assert [p.name for p in out.iterdir()] == ["config.json"]


def test_main_interruptible_turns_ctrl_c_into_one_line_and_130(capsys):
    import cli

    def interrupted(kept):
        def main(argv):
            assert argv == ["--x"]
            raise cli.Interrupted(kept) if kept else KeyboardInterrupt
        return main

    for kept, line in ((None, "interrupted"), ("run/ keeps it", "interrupted: run/ keeps it")):
        with pytest.raises(SystemExit) as exit_:
            cli.main_interruptible(interrupted(kept), ["--x"])
        assert exit_.value.code == 130 and capsys.readouterr().err == line + "\n"
    assert cli.main_interruptible(lambda argv: argv, ["a"]) == ["a"]


# Scripts whose __main__ does not go through cli.main_interruptible yet (Ctrl-C shows a
# traceback there); a script leaves the list when it does.
WITHOUT_THE_CTRL_C_LINE = set()


def main_block_calls(path):
    """The names of the functions the `if __name__ == "__main__":` block of `path` calls."""
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    blocks = [node for node in tree.body if isinstance(node, ast.If)
              and "__main__" in ast.unparse(node.test)]
    return {ast.unparse(call.func) for block in blocks for call in ast.walk(block)
            if isinstance(call, ast.Call)}


def test_every_script_stops_on_ctrl_c_with_one_line():
    scripts = {path.stem: path for path in SCRIPTS.glob("*.py")
               if 'if __name__ == "__main__":' in path.read_text(encoding="utf-8")}
    using = {name for name, path in scripts.items()
             if "cli.main_interruptible" in main_block_calls(path)}
    assert WITHOUT_THE_CTRL_C_LINE <= set(scripts)
    assert using == set(scripts) - WITHOUT_THE_CTRL_C_LINE
