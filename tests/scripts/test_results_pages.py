"""scripts/results_pages.py: the results pages are what the files holding the results say,
and a committed page that differs from them fails here."""

import json
import pathlib
import shutil
import sys

import pytest

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import results_pages  # noqa: E402
from script_helpers import run_main  # noqa: E402

ROOT = SCRIPTS.parent


def test_the_committed_pages_are_what_the_script_writes():
    stale = [name for name, text in results_pages.pages().items()
             if not (ROOT / name).exists() or (ROOT / name).read_text() != text]
    assert stale == [], "run `python scripts/results_pages.py` and commit the pages"


@pytest.fixture
def copy_of_the_results(tmp_path, monkeypatch):
    """The script pointed at a copy of the presets, studies and results folder."""
    for name, source in (("presets", results_pages.PRESETS), ("tune", results_pages.STUDIES),
                         ("results", results_pages.RESULTS)):
        shutil.copytree(source, tmp_path / name)
    monkeypatch.setattr(results_pages, "ROOT", tmp_path)
    monkeypatch.setattr(results_pages, "PRESETS", tmp_path / "presets")
    monkeypatch.setattr(results_pages, "STUDIES", tmp_path / "tune")
    monkeypatch.setattr(results_pages, "RESULTS", tmp_path / "results")
    monkeypatch.setattr(results_pages, "RECORD", tmp_path / "results" / "reproduction")
    monkeypatch.setattr(results_pages, "BASELINES", tmp_path / "results" / "baselines")
    return tmp_path


def test_a_preset_changed_on_disk_changes_its_page_and_check_names_it(copy_of_the_results):
    path = copy_of_the_results / "presets" / "track.json"
    data = json.loads(path.read_text())
    data["report"]["balanced"] = 0.5
    path.write_text(json.dumps(data))
    assert "| 50% of 64 |" in results_pages.presets_page()
    (copy_of_the_results / "docs" / "results").mkdir(parents=True)
    for name, text in results_pages.pages().items():
        (copy_of_the_results / name).parent.mkdir(parents=True, exist_ok=True)
        (copy_of_the_results / name).write_text(text)
    assert run_main(results_pages.main, ["--check"]).returncode == 0
    data["report"]["balanced"] = 0.25
    path.write_text(json.dumps(data))
    done = run_main(results_pages.main, ["--check"])
    assert done.returncode == 1 and "docs/results/presets.md differs" in done.stderr
    assert "| 50% of 64 |" in (copy_of_the_results / "docs/results/presets.md").read_text()
    assert run_main(results_pages.main, []).returncode == 0
    assert "| 25% of 64 |" in (copy_of_the_results / "docs/results/presets.md").read_text()


def test_a_study_page_carries_its_log_space_and_preset():
    page = results_pages.study_page(results_pages.STUDIES / "track.toml")
    assert "# Study: track" in page and "## Log" in page and "## Search space" in page
    assert "[`track`](../presets.md#track)" in page
    assert "`learning_rate` | type `float`, low 0.006, high 0.02, log True" in page


def test_a_reproduction_is_recorded_with_its_summary_rows(copy_of_the_results, tmp_path):
    run = tmp_path / "out"
    (run / "barto").mkdir(parents=True)
    (run / "barto" / "report.md").write_text("# Barto\n\n![ECDF](ecdf.png)\n")
    (run / "barto" / "ecdf.png").write_bytes(b"\x89PNG")
    (run / "barto" / "policies.npz").write_bytes(b"not recorded")
    (run / "barto" / "trials.csv").write_text("not linked, not recorded")
    row = {"claim": "ASE/ACE learns", "reference": "pole.c", "ours": "83%", "spread": "Q1 47",
           "seeds": 32, "trials": 100, "verdict": "holds", "section": "barto"}
    (run / "summary.json").write_text(json.dumps(
        {"rows": [row], "wall_seconds": 600.0, "python": "3.11.7", "machine": "x86_64"}))
    assert run_main(results_pages.main, ["--reproduction", str(run)]).returncode == 0
    record = copy_of_the_results / "results" / "reproduction"
    assert sorted(p.name for p in (record / "barto").iterdir()) == ["ecdf.png", "report.md"]
    page = (copy_of_the_results / "docs" / "results" / "reproduction.md").read_text()
    assert "| barto | ASE/ACE learns | pole.c | 83% | Q1 47 | 32 | 100 | **holds** |" in page
    assert "[barto](reproduction/barto/report.md)" in page and "10.0 minutes" in page


def test_a_folder_without_a_summary_is_refused_and_nothing_is_replaced(copy_of_the_results,
                                                                       tmp_path):
    before = sorted(p.name for p in (copy_of_the_results / "results").rglob("*"))
    done = run_main(results_pages.main, ["--reproduction", str(tmp_path / "empty")])
    assert done.returncode == 1 and "holds no summary.json" in done.stderr
    assert sorted(p.name for p in (copy_of_the_results / "results").rglob("*")) == before


def test_baselines_runs_are_recorded_with_their_rows_and_cpu_time(copy_of_the_results, tmp_path):
    run = tmp_path / "ppo-barto"
    run.mkdir()
    (run / "report.md").write_text("## PPO\n")
    (run / "seeds.csv").write_text("seed,seconds_to_solve,failures_to_solve,"
                                   "first_lasted_failures,cpu_seconds\n0,100,3,,60.0\n"
                                   "1,,,,120.0\n")
    row = {"claim": "PPO solves", "reference": "the classic learners", "ours": "median > 6000 s",
           "spread": "Q1 100 s", "seeds": 2, "trials": None, "verdict": "1/2 solved"}
    (run / "summary.json").write_text(json.dumps({"rows": [row]}))
    assert run_main(results_pages.main, ["--baselines", str(run)]).returncode == 0
    page = (copy_of_the_results / "docs" / "results" / "baselines.md").read_text()
    assert ("| [ppo-barto](baselines/ppo-barto/report.md) | PPO solves | median > 6000 s | "
            "Q1 100 s | 2 | 1/2 solved | 3.0 |") in page
    done = run_main(results_pages.main, ["--baselines", str(tmp_path / "nothing")])
    assert done.returncode == 1 and "lacks report.md" in done.stderr
