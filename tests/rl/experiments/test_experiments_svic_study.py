"""SVIC's settings varied one at a time (`rl.experiments.svic_study`, scripts/svic_study.py):
every variant a valid config, chosen by name, and a small real run."""

import csv
import importlib
import pathlib
import sys

import pytest

from rl.experiments import summary, svic_study

SCRIPTS = pathlib.Path(__file__).resolve().parents[3] / "scripts"


def test_study_runs_variants_on_its_own_seeds(tmp_path):
    config = svic_study.StudyConfig(seeds=2, max_trials=3, time_limit=1.0, workers=1,
                                    variants="defaults,trace 0.8")
    assert config.seed_list == [1000, 1001]
    results = svic_study.run(config)
    assert [row["name"] for row in results["rows"]] == ["defaults", "trace 0.8"]
    assert results["rows"][1]["svic"].trace == 0.8
    out = svic_study.write(results, tmp_path)
    assert len(list(csv.reader(open(out / "study.csv")))) == 3
    assert "Not varied" in (out / "report.md").read_text()
    rows = summary.read(out)
    assert len(rows) == 4 and all(r["seeds"] == 2 and r["trials"] == 3 for r in rows)
    assert "the defaults" in rows[0]["claim"] and "the best of 2 variants" in rows[1]["claim"]
    with pytest.raises(ValueError, match="not among"):
        svic_study.StudyConfig(variants="no such variant")


def test_every_study_variant_is_a_valid_config():
    config = svic_study.StudyConfig(seeds=1, max_trials=1)
    assert len(config.selected()) >= 20 and config.selected()[0][0] == "defaults"


def test_every_study_variant_can_be_chosen_by_name():
    for name, *_ in svic_study.available_variants():
        chosen = svic_study.StudyConfig(seeds=1, max_trials=1, variants=name).selected()
        assert [v[0] for v in chosen] == [name]


def test_the_script_s_help_and_bad_flags(tmp_path):
    sys.path.insert(0, str(SCRIPTS))
    from script_helpers import run_main

    main = importlib.import_module("svic_study").main
    result = run_main(main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout
    result = run_main(main, ["--out", str(tmp_path / "x"), "--seeds", "0"])
    assert result.returncode == 2 and "seeds" in result.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()
