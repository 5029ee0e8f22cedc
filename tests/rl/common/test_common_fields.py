"""The check every config's `from_dict` makes (`rl.common.fields.known_fields`): one clear
line naming a misspelt key and the fields there are."""

import dataclasses

import pytest

from rl.common.fields import known_fields


@dataclasses.dataclass(frozen=True)
class Settings:
    rate: float = 0.1
    steps: int = 10


def test_a_dict_of_fields_is_returned_as_it_is():
    data = {"rate": 0.5}
    assert known_fields(Settings, data) is data
    assert known_fields(Settings, {}) == {}


def test_an_unknown_key_is_named_with_the_fields_there_are():
    with pytest.raises(ValueError) as error:
        known_fields(Settings, {"rate": 0.5, "stpes": 3, "extra": 1})
    assert str(error.value) == ("unknown Settings fields ['extra', 'stpes']; fields are "
                                "['rate', 'steps']")


def test_anything_but_a_dict_is_a_type_error_naming_the_config():
    with pytest.raises(TypeError, match="Settings data must be a dict, got list"):
        known_fields(Settings, [("rate", 0.5)])
