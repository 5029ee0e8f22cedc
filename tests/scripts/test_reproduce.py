"""scripts/reproduce.py: what its report says ran, at what size, in a fixed order."""

import json
import pathlib
import sys

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import reproduce  # noqa: E402
from rl.experiments import barto, figure_1_4, summary, svic_study  # noqa: E402


def test_only_a_section_names_what_ran_and_what_was_left_out(tmp_path):
    path = reproduce.main(["--out", str(tmp_path), "--only", "planning"])
    text = path.read_text()
    head = text[:text.index("\n## ")]
    assert "ran only planning" in head and "not the whole reproduction" in head
    assert "every experiment" not in head and "defaults" in head
    left_out = head[head.index("left out:"):].split(".")[0]
    for name in (*reproduce.EXPERIMENTS[1:], reproduce.BENCHMARK):
        assert name in left_out
    rows = [line for line in head.splitlines() if line.startswith("| planning | its ")]
    assert len(rows) == 1 and "| its defaults | its defaults | — |" in rows[0]
    assert "## Benchmark" not in text and (tmp_path / "planning" / "report.md").exists()


def test_the_report_opens_with_the_claims_table_that_summary_json_holds(tmp_path):
    path = reproduce.main(["--out", str(tmp_path), "--only", "planning"])
    lines = path.read_text().splitlines()
    assert lines[0] == reproduce.TITLE and lines[1] == ""
    assert lines[2].startswith("| section | claim | reference | ours | spread over seeds |")
    table = lines[2:lines.index("", 2)]
    assert not any(line.startswith("|") for line in lines[:2])     # the first table
    data = json.loads((tmp_path / "summary.json").read_text())
    assert list(data) == ["rows", "wall_seconds", "python", "machine"]
    assert data["wall_seconds"] > 0 and data["python"].startswith("3.")
    rows = data["rows"]
    assert len(table) == 2 + len(rows) and [r["section"] for r in rows] == ["planning"] * 3
    assert [{k: v for k, v in r.items() if k != "section"} for r in rows] == summary.read(
        tmp_path / "planning")
    assert all(line.startswith(f"| {r['section']} | {r['claim']} |") and
               line.endswith(f"| **{r['verdict']}** |") for line, r in zip(table[2:], rows))
    assert "| — | — | **holds** |" in table[2]          # exact: no seeds, no trials


def test_the_header_names_each_section_below_its_claim_size_and_its_command(monkeypatch):
    monkeypatch.setitem(reproduce.SVIC_SIZES, barto, barto.BartoConfig(seeds=8, max_trials=50))
    monkeypatch.setitem(reproduce.SVIC_SIZES, figure_1_4,
                        figure_1_4.Figure14Config(seeds=32, max_trials=300, tuned="chapter-a"))
    names = ["planning", "figure_1_4", "barto"]
    head = reproduce.header(names, {name: (1.0, 1.0) for name in names}, 60.0, 2)
    assert "Not at its claims' size" in head
    assert ("- barto: seeds 8 (claim: 32), max_trials 50 (claim: 100); `python scripts/barto.py` "
            "runs it at full size.") in head
    assert ("- figure_1_4: tuned chapter-a (claim: chapter-a,track); `python "
            "scripts/figure_1_4.py --tuned chapter-a,track` runs it at full size.") in head
    assert "| planning | its defaults | its defaults | — |" in head
    assert "| barto | seeds 8, max_trials 50 | seeds 64, max_trials 100 | no |" in head
    monkeypatch.setitem(reproduce.SVIC_SIZES, barto, barto.BartoConfig(seeds=32))
    monkeypatch.setitem(reproduce.SVIC_SIZES, figure_1_4,
                        figure_1_4.Figure14Config(seeds=32, tuned="chapter-a,track"))
    head = reproduce.header(names, {name: (1.0, 1.0) for name in names}, 60.0, 2)
    assert "Not at its claims' size" not in head and "ran at its claim's size" in head
    assert "| barto | seeds 32 | seeds 64 | yes |" in head


def test_every_section_below_its_claim_size_is_named_with_a_command_that_reaches_it():
    names = [*reproduce.EXPERIMENTS, reproduce.BENCHMARK]
    head = reproduce.header(names, {name: (1.0, 1.0) for name in names}, 600.0, 2)
    for name in reproduce.CLAIM_SIZES:
        short = reproduce.below_claim_size(name)
        line = f"- {name}: {', '.join(short)}; `{reproduce.full_size_command(name)}`"
        assert (line in head) == bool(short)
    assert reproduce.full_size_command("svic_study") == "python scripts/svic_study.py"
    assert reproduce.full_size_command("ceiling") == "python scripts/ceiling.py"


def test_a_benchmark_row_with_no_target_prints_a_dash(tmp_path):
    path = tmp_path / "benchmark.json"
    path.write_text(json.dumps({"quick": True, "rows": [
        {"name": "a vs physics", "ours": 2.0, "peer": 2.5, "unit": "steps/s", "target": 0.9,
         "ratio": 0.8},
        {"name": "a vs sync (peer figure)", "ours": 2.0, "peer": 0.5, "unit": "steps/s",
         "target": None, "ratio": 4.0}]}))
    text = reproduce.benchmark_section(path)
    assert "| a vs physics | 2 | 2.5 | steps/s | 0.80 | ≥ 0.9 | no |" in text
    assert "| a vs sync (peer figure) | 2 | 0.5 | steps/s | 4.00 | — | — |" in text


def test_sizes_name_what_differs_from_the_defaults():
    assert reproduce.size("figure_1_4") == ("seeds 32, tuned chapter-a", "seeds 64, tuned none")
    ran, default = reproduce.size("svic_study")
    assert ran == f"seeds 8, max_trials 20, variants {reproduce.STUDY_VARIANTS}"
    assert default == "seeds 32, max_trials 40, variants all"
    assert reproduce.size("reinforcement") == ("its defaults", "its defaults")
    assert reproduce.size("barto") == ("seeds 32", "seeds 64")
    ran, default = reproduce.size("montage")
    assert "width 320, height 240" in ran and "width 640, height 480" in default
    assert reproduce.size("ceiling") == ("seeds 32, exploration_off False",
                                         "seeds 64, exploration_off True")
    assert reproduce.size("kept_controllers") == (
        "seeds 32, every 10, starts 16, eval_time_limit 60",
        "seeds 64, every 5, starts 32, eval_time_limit 120")
    assert reproduce.size("cmac") == ("its defaults", "its defaults")
    assert reproduce.size("benchmark", quick_benchmark=True) == ("quick sizes (--quick)",
                                                             "full sizes")


def test_every_learning_result_runs_on_32_seeds_at_its_claim_s_budget_but_those_named():
    for module, config in reproduce.SVIC_SIZES.items():
        if module is not reproduce.montage and module is not reproduce.svic_study:
            assert config.seeds >= reproduce.MIN_SEEDS, module
    assert reproduce.below_claim_size("figure_1_4") == ["tuned chapter-a (claim: chapter-a,track)"]
    assert reproduce.SVIC_SIZES[figure_1_4].max_trials == 300
    assert reproduce.SVIC_SIZES[barto].max_trials == 100
    assert reproduce.SVIC_SIZES[reproduce.reinforcement].goal_trials == 200
    for name in ("reinforcement", "barto", "ceiling", "kept_controllers"):
        assert reproduce.below_claim_size(name) == [], name
    assert reproduce.below_claim_size("svic_study") == [
        "seeds 8 (claim: 32)", "max_trials 20 (claim: 40)",
        f"variants {reproduce.STUDY_VARIANTS} (claim: all)"]


def test_the_header_of_a_whole_run_lists_every_section_with_its_size():
    names = [*reproduce.EXPERIMENTS, reproduce.BENCHMARK]
    head = reproduce.header(names, {name: (1.0, 1.0) for name in names}, 600.0, 2)
    assert "ran every experiment of the lab and the benchmark" in head
    assert "2 sections at a time, then the benchmark alone" in head
    assert "| figure_1_4 | seeds 32, tuned chapter-a | seeds 64, tuned none | no |" in head
    assert "| ceiling | seeds 32, exploration_off False | seeds 64, exploration_off True | yes |" \
        in head
    assert "| kept_controllers | seeds 32, every 10," in head
    assert "barto, ceiling, kept_controllers ran smaller than their defaults" in head
    assert "- figure_1_4: tuned chapter-a (claim: chapter-a,track);" in head
    assert "left out" not in head


def test_jobs_run_heaviest_first_and_the_montage_after_figure_1_4():
    planned = reproduce.jobs(list(reproduce.EXPERIMENTS))
    assert sorted(name for job in planned for name in job) == sorted(reproduce.EXPERIMENTS)
    assert ["figure_1_4", "montage"] in planned
    costs = [sum(reproduce.CPU_SECONDS[name] for name in job) for job in planned]
    assert costs == sorted(costs, reverse=True)
    assert reproduce.jobs(["montage", "planning"]) == [["montage"], ["planning"]]


def test_the_report_keeps_the_section_order_whatever_order_they_finish_in(
        tmp_path, monkeypatch):
    names = ["planning", "cmac", "figure_1_4"]

    def finished_backwards(chosen, out, workers):
        done = {}
        for name in reversed(chosen):
            (out / name).mkdir(parents=True)
            (out / name / "report.md").write_text(f"## Section {name}\n\n![f](f.png)\n")
            summary.write([], out / name)
            done[name] = (str(out / name), 1.0, 1.0)
        return done

    monkeypatch.setattr(reproduce, "run_sections", finished_backwards)
    text = reproduce.main(["--out", str(tmp_path), *(f"--only={n}" for n in names)]).read_text()
    assert [text.index(f"## Section {n}") for n in names] == sorted(
        text.index(f"## Section {n}") for n in names)
    assert "![f](cmac/f.png)" in text


def test_only_the_new_sections_run_them_at_their_sizes_and_name_the_rest(
        tmp_path, monkeypatch):
    ran = []

    def run_sections(chosen, out, workers):
        ran.extend(chosen)
        done = {}
        for name in chosen:
            (out / name).mkdir(parents=True)
            (out / name / "report.md").write_text(f"## Section {name}\n")
            summary.write([summary.row(f"claim of {name}", "r", "o", "s", 32, 1, "holds")],
                          out / name)
            done[name] = (str(out / name), 1.0, 1.0)
        return done

    monkeypatch.setattr(reproduce, "run_sections", run_sections)
    text = reproduce.main(["--out", str(tmp_path), "--only", "kept_controllers",
                           "--only", "ceiling"]).read_text()
    head = text[:text.index("\n## ")]
    assert ran == ["ceiling", "kept_controllers"]          # the report's order
    assert "ran only ceiling, kept_controllers" in head
    left_out = head[head.index("left out:"):].split(".")[0]
    assert "barto" in left_out and "ceiling" not in left_out
    assert "ceiling, kept_controllers ran smaller than their defaults" in head
    assert "Every learning result ran at its claim's size" in head
    assert text.index("## Section ceiling") < text.index("## Section kept_controllers")
    assert text.index("claim of ceiling") < text.index("claim of kept_controllers") < text.index(
        "\n## ")


def test_help_says_the_experiments_run_at_their_claims_sizes_where_they_fit(capsys):
    try:
        reproduce.main(["--help"])
    except SystemExit:
        pass
    out = " ".join(capsys.readouterr().out.split())
    assert "at their claims' sizes where they fit" in out and "a quick benchmark" in out
    assert "with its defaults" not in out


def test_jobs_must_be_positive(tmp_path, capsys):
    try:
        reproduce.main(["--out", str(tmp_path / "r"), "--jobs", "0"])
    except SystemExit as exit_:
        assert exit_.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "--jobs" in err
    assert not (tmp_path / "r").exists()


def test_reproduce_sizes_keep_seeds_apart():
    figure = reproduce.SVIC_SIZES[figure_1_4]
    study = reproduce.SVIC_SIZES[svic_study]
    assert figure.seeds >= 32 and study.seeds >= 8 and figure.workers == 2
    assert not set(figure.seed_list) & set(study.seed_list)
