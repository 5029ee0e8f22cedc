"""The command-line experiments, run small, with their real outputs."""

import csv
import json
import pathlib
import subprocess
import sys

import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[1] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import benchmark  # noqa: E402
import explicit_model  # noqa: E402
import figure_1_2  # noqa: E402
import planning_table  # noqa: E402


@pytest.mark.parametrize("script", ["figure_1_2.py", "planning_table.py", "explicit_model.py",
                                    "benchmark.py", "reproduce.py"])
def test_help(script):
    result = subprocess.run([sys.executable, str(SCRIPTS / script), "--help"],
                            capture_output=True, text=True, timeout=120)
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
