"""Named tuned settings: `SVICConfig.preset(name)` and `train_svic.py --preset`."""

import json
import pathlib
import sys

import pytest

from rl.svic import SVICConfig, presets

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "scripts"))

import train_svic  # noqa: E402
from script_helpers import run_main  # noqa: E402
# The presets the lab ships: the chapter's task under judgement (a) with exploration decay
# and at the chapter's constant ξ, a ±2.4 m track with x in the state under (b), continuous
# reinforcement under (b) and the goal task with x in the state.
SHIPPED = ("chapter-a", "chapter-a-constant", "track", "continuous", "goal", "barto")


def test_the_lab_ships_its_presets_each_reported_on_64_seeds_or_more():
    assert set(SHIPPED) <= set(presets.presets())
    for name in SHIPPED:
        found = presets.preset(name)
        assert len(found.report["seeds"]) >= 64, name
        assert len(found.report["failures"]) == len(found.report["seeds"]), name


def test_every_shipped_preset_is_a_valid_config_with_its_provenance():
    for name, found in presets.presets().items():
        config = SVICConfig.preset(name)
        for field, value in found.settings.items():
            assert getattr(SVICConfig.from_dict(config.to_dict()), field) == (
                tuple(value) if isinstance(value, list) else value), (name, field)
        tuning = set(found.provenance["tuning_seeds"])
        assert tuning and not tuning & set(found.report["seeds"]), name
        assert found.description.strip(), name


def test_changes_go_on_top_of_a_preset():
    for name in presets.presets():
        assert SVICConfig.preset(name, max_trials=7, hash_seed=3).max_trials == 7


def test_an_unknown_preset_names_the_known_ones():
    with pytest.raises(ValueError, match="unknown SVIC preset 'nope'; known: "):
        SVICConfig.preset("nope")


def test_a_preset_file_must_carry_its_provenance(tmp_path):
    path = tmp_path / "thin.json"
    path.write_text(json.dumps({"description": "d", "settings": {}, "report": {},
                                "provenance": {"study": "s"}}))
    with pytest.raises(ValueError, match="provenance lacks 'judgement'"):
        presets.Preset.from_file(path)
    path.write_text(json.dumps({"settings": {}}))
    with pytest.raises(ValueError, match="lacks"):
        presets.Preset.from_file(path)


def test_train_svic_refuses_an_unknown_preset_in_one_line(tmp_path):
    result = run_main(train_svic.main, ["--preset", "nope", "--out", str(tmp_path / "run")],
                      falsy_fails=True)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].endswith(
        "argument --preset: unknown SVIC preset 'nope'; known: " +
        (", ".join(presets.presets()) or "none"))
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("name", SHIPPED)
def test_train_svic_runs_a_preset_with_a_flag_on_top(name, tmp_path):
    out = tmp_path / "run"
    result = run_main(train_svic.main, ["--preset", name, "--seeds", "0", "--trials", "2",
                                        "--time-limit", "0.5", "--learning-rate", "0.123",
                                        "--out", str(out)], falsy_fails=True)
    assert result.returncode == 0, result.stderr
    saved = json.loads((out / "config.json").read_text())
    assert saved["seeds"] == [0]
    config = SVICConfig.from_dict(saved["svic"])
    assert (config.learning_rate, config.max_trials, config.time_limit) == (0.123, 2, 0.5)
    assert config == SVICConfig.preset(name, learning_rate=0.123, max_trials=2, time_limit=0.5)


def test_tuning_seeds_read_as_runs_in_the_order_listed(tmp_path):
    path = tmp_path / "two.json"
    path.write_text(json.dumps({
        "description": "d", "settings": {}, "report": {},
        "provenance": {"study": "s", "judgement": "greedy", "trials": 1, "date": "2026-01-01",
                       "tuning_seeds": [3200, 3201, 3202, 116, 117, 9]}}))
    assert presets.Preset.from_file(path).tuning_seeds() == "3200–3202, 116–117, 9"


def test_a_flag_set_back_to_the_chapter_s_default_overrides_the_preset(tmp_path):
    # --mirror false and --angle-edges "" are SVICConfig's defaults, but given, they win
    out = tmp_path / "run"
    result = run_main(train_svic.main, ["--preset", "track", "--mirror", "false",
                                        "--resolution", "3,3,3,3", "--angle-edges", "",
                                        "--seeds", "0", "--trials", "1", "--time-limit", "0.2",
                                        "--out", str(out)], falsy_fails=True)
    assert result.returncode == 0, result.stderr
    config = SVICConfig.from_dict(json.loads((out / "config.json").read_text())["svic"])
    assert config == SVICConfig.preset("track", mirror=False, resolution=(3, 3, 3, 3),
                                       angle_edges=(), max_trials=1, time_limit=0.2)
