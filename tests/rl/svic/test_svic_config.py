"""`SVICConfig`: the chapter's defaults, its JSON form and the checks of each concern."""

import json
import re

import pytest

from rl.svic import SVICConfig


def test_config_defaults_are_the_chapters_and_round_trip_as_json():
    config = SVICConfig()
    assert config.greedy_probability == 0.85 and config.num_storage == 64
    assert config.task == "balance" and config.time_limit == 600.0
    assert config.cmac_config().num_storage == 64 and config.cmac_config().num_dims == 3
    assert SVICConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    wide = SVICConfig(include_cart_position=True, resolution=(4, 4, 4, 2), collision_free=True,
                      lower=(-0.2, -2, -3), upper=(0.2, 2, 3))
    assert wide.cmac_config().num_dims == 4 and wide.cmac_config().collision_free


@pytest.mark.parametrize("change, error", [
    ({"greedy_probability": 1.5}, ValueError), ({"learning_rate": "0.1"}, TypeError),
    ({"discount": -0.1}, ValueError), ({"trace": 2.0}, ValueError),
    ({"max_trials": 0}, ValueError), ({"exploration_decay": 0.0}, ValueError),
    ({"decay_unit": "seconds"}, ValueError), ({"task": "swingup"}, ValueError),
    ({"time_limit": -1.0}, ValueError), ({"num_storage": 0}, ValueError),
    ({"include_cart_position": True}, ValueError), ({"greedy_trials": 1}, TypeError),
    ({"lower": (0.0, -2.0, -3.0), "upper": (0.0, 2.0, 3.0)}, ValueError),
    ({"level_ratio": 1.0}, ValueError), ({"multiresolution": "fine"}, ValueError),
    ({"replay_size": -1}, ValueError), ({"replay_size": 10, "trace": 0.5}, ValueError),
    ({"return_steps": 0}, ValueError), ({"return_steps": 2.0}, TypeError),
    ({"return_steps": 3, "trace": 0.5}, ValueError),
    ({"greedy_starts": 0}, ValueError), ({"greedy_starts": 2.0}, TypeError),
    ({"greedy_starts": 2, "greedy_trials": False}, ValueError),
    ({"mirror": 1}, TypeError), ({"mirror": True, "task": "goal"}, ValueError),
    ({"mirror": True, "replay_size": 10, "planning_updates": 1}, ValueError),
])
def test_config_validates(change, error):
    with pytest.raises(error):
        SVICConfig(**change)
    with pytest.raises(ValueError, match="unknown"):
        SVICConfig.from_dict({"xi": 0.85})


@pytest.mark.parametrize("edges, error, words", [
    ((0.1,), ValueError, "resolution[0] - 1"), ((0.1, -0.1), ValueError, "increase"),
    ((0.0, 0.3), ValueError, "increase"), (("a", "b"), TypeError, "real"),
    (0.1, TypeError, "tuple")])
def test_bad_angle_edges_are_refused(edges, error, words):
    with pytest.raises(error, match=re.escape(words)):
        SVICConfig(angle_edges=edges)
    with pytest.raises(ValueError, match="Dyna"):
        SVICConfig(angle_edges=(-0.05, 0.05), replay_size=10, planning_updates=2)


@pytest.mark.parametrize("change, error", [
    ({"initial_value": "0"}, TypeError), ({"initial_value": float("nan")}, ValueError),
    ({"initial_value": 1e300}, ValueError), ({"offsets": "diagonal"}, ValueError),
    ({"initial_value": -1.0, "multiresolution": "staged"}, ValueError)])
def test_bad_initial_weights_or_offsets_are_refused(change, error):
    with pytest.raises(error):
        SVICConfig(**change)


@pytest.mark.parametrize("change, match", [
    ({"target": "q"}, "target must be one of"),
    ({"target": "expected_sarsa", "trace": 0.5}, "trace"),
    ({"target": "sarsa", "replay_size": 10}, "replay"),
    ({"target": "sarsa", "replay_size": 10, "planning_updates": 1}, "Dyna"),
    ({"replacing_traces": True}, "replacing_traces needs traces"),
])
def test_config_refuses_what_does_not_fit(change, match):
    with pytest.raises(ValueError, match=match):
        SVICConfig(**change)


def test_config_writes_the_target_only_off_figure_1_3s():
    assert SVICConfig().target == "max" and "target" not in SVICConfig().to_dict()
    for config in (SVICConfig(target="sarsa", trace=0.8),
                   SVICConfig(target="expected_sarsa", replay_size=10, planning_updates=1,
                              return_steps=3, multiresolution="parallel")):
        data = json.loads(json.dumps(config.to_dict()))
        assert data["target"] == config.target and SVICConfig.from_dict(data) == config
    assert "replacing_traces" not in SVICConfig(trace=0.8).to_dict()
    replacing = SVICConfig(trace=0.8, replacing_traces=True)
    assert SVICConfig.from_dict(json.loads(json.dumps(replacing.to_dict()))) == replacing
    with pytest.raises(TypeError, match="replacing_traces must be a bool"):
        SVICConfig(trace=0.8, replacing_traces=1)
