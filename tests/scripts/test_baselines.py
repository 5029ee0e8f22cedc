"""scripts/baselines.py: SB3's learners from the command line, into a run directory."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts"))

import baselines  # noqa: E402
from script_helpers import run_main  # noqa: E402


def test_a_bad_flag_is_one_line_and_writes_nothing(tmp_path):
    done = run_main(baselines.main, ["--algorithm", "a2c", "--out", str(tmp_path / "r")])
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_a_tiny_run_writes_its_directory(tmp_path):
    pytest.importorskip("stable_baselines3", reason="needs the baselines extra: make baselines")
    done = run_main(baselines.main, ["--seeds", "1", "--total-steps", "256", "--check-every",
                                     "256", "--starts", "2", "--num-envs", "2", "--n-steps",
                                     "64", "--time-limit", "0.2", "--out", str(tmp_path / "r")])
    assert done.returncode == 0, done.stderr
    assert {p.name for p in (tmp_path / "r").iterdir()} >= {
        "config.json", "seeds.csv", "checks.csv", "summary.json", "report.md"}
