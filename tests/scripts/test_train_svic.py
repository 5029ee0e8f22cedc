"""scripts/train_svic.py: rows, policies, flags, and as a real subprocess, resume after
SIGKILL and Ctrl-C."""

import csv
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

from script_helpers import run_main

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "train_svic.py"
sys.path.insert(0, str(SCRIPT.parent))
import train_svic  # noqa: E402
ENV = {**os.environ, "MUJOCO_GL": "egl"}
# 2 seeds, 2 s trials: a few seconds of work that a kill can interrupt.
ARGS = ["--runs", "2", "--trials", "25", "--time-limit", "2", "--checkpoint-every", "40"]


def train(*args, timeout=180):
    """train_svic.py as a new process."""
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV)


def train_here(*args):
    """train_svic.py's command line in this process (its `__main__`: status 1 when
    `main` returns a falsy value)."""
    return run_main(train_svic.main, args, falsy_fails=True)


def rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def test_help_and_bad_flags():
    result = train_here("--help")
    assert result.returncode == 0 and "--resume" in result.stdout and "--trace" in result.stdout
    for bad in (["--learning-rate", "2"], ["--seeds", "x"], ["--collision-free", "maybe"],
                ["--no-such-flag"]):
        result = train_here(*bad)
        assert result.returncode == 2, bad
        assert len(result.stderr.strip().splitlines()[-1]) > 0
        assert "error:" in result.stderr.strip().splitlines()[-1]


def test_killed_run_resumes_to_the_uninterrupted_rows(tmp_path):
    whole = train_here("--out", str(tmp_path / "whole"), *ARGS)
    assert whole.returncode == 0, whole.stderr
    expected = rows(tmp_path / "whole" / "trials.csv")
    assert expected[0][:2] == ["seed", "trial"] and len(expected) > 10

    killed = tmp_path / "killed"
    process = subprocess.Popen([sys.executable, str(SCRIPT), "--out", str(killed), *ARGS],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (killed / "checkpoint.json").exists() and (killed / "trials.csv").exists() and \
                len(rows(killed / "trials.csv")) > 4:
            break
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    written = rows(killed / "trials.csv")
    assert len(written) < len(expected), "the kill came too late to test resuming"
    again = train_here("--resume", str(killed))
    assert again.returncode == 0, again.stderr
    assert rows(killed / "trials.csv") == expected
    kept, resumed = (training_module().KeptPolicies.load(run / "kept")
                     for run in (tmp_path / "whole", killed))
    assert kept.judgements == resumed.judgements and kept.trials["greedy"].any()
    for judgement in kept.judgements:
        assert kept.trials[judgement].tolist() == resumed.trials[judgement].tolist()
        assert (kept.weights[judgement] == resumed.weights[judgement]).all()


def test_policies_load_and_evaluate(tmp_path):
    sys.path.insert(0, str(ROOT))
    from rl.experiments import training
    from rl.svic import policy_files

    out = tmp_path / "run"
    result = train_here("--out", str(out), "--seeds", "3,5", "--trials", "3", "--time-limit", "1")
    assert result.returncode == 0, result.stderr
    policies = policy_files.load_policies(out / "policies")
    assert sorted(policies) == [3, 5]
    records = training.read_trials(out / "trials.csv")
    assert {r.seed for r in records} == {3, 5} and len(records) == len(rows(out / "trials.csv")) - 1
    assert all(isinstance(r.failed, bool) and r.trial >= 1 for r in records)
    evaluation = train_here("--evaluate", str(out), "--eval-time-limit", "0.5", "--starts", "4")
    assert evaluation.returncode == 0, evaluation.stderr
    lines = evaluation.stdout.splitlines()
    assert lines[0].startswith("share of 4 unseen starts per seed that last 0.5 s")
    assert lines[1] == ("| seed | kept (b) trial | kept (b) lasts | kept (a) trial | "
                        "kept (a) lasts | final trial | final lasts |")
    table = [line.split(" | ") for line in lines[3:5]]
    assert [cells[0] for cells in table] == ["| 3", "| 5"]
    assert all(re.fullmatch(r"\d+%", cells[-1].rstrip(" |")) for cells in table)
    assert re.fullmatch(r"final: \d/2 seeds last 0.5 s from at least 95% of starts "
                        r"\(2 have one\)", lines[-2]), lines[-2]
    written = list(csv.DictReader(open(out / "evaluation.csv")))
    assert [row["seed"] for row in written] == ["3", "5"]
    assert {row["final_trial"] for row in written} == {"3"}
    assert all(row["starts"] == "4" and 0 <= float(row["final_share"]) <= 1 for row in written)
    kept = training.KeptPolicies.load(out / "kept")
    for row in written:
        trial = kept.trial("greedy", int(row["seed"]))
        assert row["kept_greedy_trial"] == ("" if trial is None else str(trial))
        assert (row["kept_greedy_share"] == "") == (trial is None)
    # the bar counts every start's steps, and ends at those they ran
    ran = sum(round(float(row[f"{name}_mean_s"]) / 0.02 * 4) for row in written
              for name in ("kept_greedy", "kept_learning", "final") if row[f"{name}_share"] != "")
    last = re.findall(r"steps: .*?(\d+)/(\d+) \[", evaluation.stderr)[-1]
    assert last == (str(ran),) * 2 and "at most" not in evaluation.stderr
    # --episodes, the former name of --starts, still counts the starts
    again = train_here("--evaluate", str(out), "--eval-time-limit", "0.2", "--episodes", "2")
    assert again.returncode == 0 and "share of 2 unseen starts" in again.stdout
    assert train_here("--evaluate", str(out), "--starts", "0").returncode == 2
    assert (out / "training.png").read_bytes()[:4] == b"\x89PNG"
    # a finished run refuses a fresh start into it
    again = train_here("--out", str(out), "--runs", "1")
    assert again.returncode == 2 and "--resume" in again.stderr


def test_config_flags_parse_every_kind():
    import argparse
    sys.path.insert(0, str(ROOT / "scripts"))
    import cli
    from rl.svic import SVICConfig

    parser = argparse.ArgumentParser()
    cli.add_config_flags(parser, SVICConfig, describe=cli.SVIC_FLAGS)
    args = parser.parse_args(["--resolution", "3,5,7", "--collision-free", "true",
                              "--track-limit", "2.4", "--exploration-decay", "none",
                              "--learning-rate", "0.25", "--task", "goal"])
    config = cli.config_from_args(parser, args, SVICConfig)
    assert config.resolution == (3, 5, 7) and config.collision_free is True
    assert config.track_limit == 2.4 and config.exploration_decay is None
    assert config.learning_rate == 0.25 and config.task == "goal"
    assert cli.config_from_args(parser, parser.parse_args([]), SVICConfig) == SVICConfig()


def test_ctrl_c_stops_with_a_line_that_says_how_to_resume(tmp_path):
    # The same settings once in this process first, so that the kernels are compiled and
    # in numba's cache: the interrupt must land in training, not in a first compilation.
    assert train_here("--out", str(tmp_path / "warm"), *ARGS[:2], "--trials", "3",
                      *ARGS[4:]).returncode == 0
    out = tmp_path / "run"
    process = subprocess.Popen([sys.executable, str(SCRIPT), "--out", str(out), *ARGS],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env=ENV)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (
            (out / "checkpoint.json").exists() and len(rows(out / "trials.csv")) > 2):
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "Traceback" not in stderr, stderr
    assert stderr.strip().splitlines()[-1] == (
        f"interrupted: {out} keeps its last checkpoint; go on with --resume {out}")
    again = train_here("--resume", str(out))
    assert again.returncode == 0, again.stderr


def test_resume_refuses_new_settings(tmp_path):
    result = train_here("--resume", str(tmp_path), "--runs", "3")
    assert result.returncode == 2 and "drop --runs" in result.stderr
    result = train_here("--resume", str(tmp_path), "--learning-rate", "0.2", "--return-steps", "4")
    assert result.returncode == 2 and "drop --learning-rate, --return-steps" in result.stderr
    result = train_here("--resume", str(tmp_path / "none"))
    assert result.returncode == 2 and "config.json" in result.stderr


JUDGED = (r"(balanced at trial \d+ after \d+ failures?|"
          r"not balanced in \d+ trials? \(\d+ failures?\))")


def bar_states(stderr):
    """The `balanced: ...` of every state the progress bar drew, in order."""
    return re.findall(r"(balanced: [^\]\r\n]*)\]", stderr)


def test_the_bar_and_the_summary_count_the_same_judgements_in_words(tmp_path):
    out = tmp_path / "run"
    result = train_here("--out", str(out), "--runs", "2", "--trials", "25", "--time-limit", "2")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == ("balanced: (a) the learning trial lasts the time limit (2 s); "
                        "(b) a greedy trial after it does")
    seeds = [line for line in lines if line.startswith("seed ")]
    assert len(seeds) == 2 and "None" not in result.stdout
    for line in seeds:
        assert re.fullmatch(rf"seed \d+: learning \(a\) {JUDGED}; greedy \(b\) {JUDGED}",
                            line), line
    total = lines[-2]
    assert re.fullmatch(r"balanced: \d/2 learning \(a\), \d/2 greedy \(b\)", total), total
    records = training_module().read_trials(out / "trials.csv")
    learning = len({r.seed for r in records if r.balanced})
    greedy = len({r.seed for r in records if r.greedy_balanced})
    assert total == f"balanced: {learning}/2 learning (a), {greedy}/2 greedy (b)"
    assert bar_states(result.stderr)[-1] == total
    # Resumed, the bar counts the run's records from its first state on.
    again = train_here("--resume", str(out))
    assert again.returncode == 0, again.stderr
    assert set(bar_states(again.stderr)) == {total} and again.stdout.splitlines()[-2] == total


def test_one_judgement_without_greedy_trials(tmp_path):
    result = train_here("--out", str(tmp_path / "run"), "--runs", "2", "--trials", "1",
                   "--time-limit", "2", "--greedy-trials", "false")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "balanced: (a) the learning trial lasts the time limit (2 s)"
    assert lines[1:3] == [f"seed {s}: learning (a) not balanced in 1 trial (1 failure)"
                          for s in (0, 1)]
    assert lines[3] == "balanced: 0/2 learning (a)" == bar_states(result.stderr)[-1]


def training_module():
    sys.path.insert(0, str(ROOT))
    from rl.experiments import training

    return training


def test_out_on_a_file_is_one_line(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep")
    for out in (blocker, blocker / "sub"):
        result = train("--out", str(out))
        assert result.returncode == 2 and len(result.stderr.splitlines()) == 1, result.stderr
        assert "--out" in result.stderr and "Traceback" not in result.stderr
    assert blocker.read_text() == "keep" and list(tmp_path.iterdir()) == [blocker]


def test_the_progress_bar_counts_the_trials_that_happen_not_the_budget(tmp_path):
    """Seeds that balance stop; the bar's total shrinks to the trials the run records."""
    out = tmp_path / "run"
    result = train_here("--out", str(out), "--seeds", "0,1", "--trials", "300",
                        "--time-limit", "2")
    assert result.returncode == 0, result.stderr
    recorded = len(rows(out / "trials.csv")) - 1
    assert recorded < 2 * 300                    # both seeds balanced and stopped early
    last = result.stderr.replace("\r", "\n").strip().splitlines()[-1]
    assert f"{recorded}/{recorded}" in last, last
