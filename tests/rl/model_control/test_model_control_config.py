"""The explicit-model controller's settings (`rl.model_control.config.ModelControlConfig`):
checks that name the field, and its dict."""

import math

import pytest

from rl.model_control import ModelControlConfig


@pytest.mark.parametrize("field, value", [
    ("controller", "mpc"), ("horizon", 0), ("ridge", 0.0), ("ridge", math.inf),
    ("action_weight", -1.0), ("failure_cost", -1.0), ("state_weights", (1.0, 1.0, 1.0)),
    ("state_weights", (1.0, 0.0, 1.0, 1.0)), ("warmup_transitions", 0), ("refit_interval", -1),
    ("max_trials", 0), ("force", 0.0), ("num_actions", 4), ("time_limit", -1.0),
    ("track_limit", 0.0), ("integrator", "verlet")])
def test_bad_config_fields_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ModelControlConfig(**{field: value})


def test_a_lookahead_past_its_sequences_is_refused():
    with pytest.raises(ValueError, match="horizon"):
        ModelControlConfig(controller="lookahead", horizon=8, num_actions=3)
    ModelControlConfig(controller="lookahead", horizon=8, num_actions=2)


@pytest.mark.parametrize("field, value", [("horizon", 1.5), ("ridge", "1"),
                                          ("include_cart_position", 1)])
def test_config_fields_of_the_wrong_type_raise_type_errors(field, value):
    with pytest.raises(TypeError, match=field):
        ModelControlConfig(**{field: value})


def test_the_config_round_trips_through_its_dict():
    config = ModelControlConfig(controller="lookahead", horizon=3, state_weights=(1, 2, 3, 4))
    assert ModelControlConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="unknown"):
        ModelControlConfig.from_dict({"nonsense": 1})
