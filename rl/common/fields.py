"""The check every config's `from_dict` makes of the dict it is given."""

import dataclasses


def known_fields(cls, data):
    """`data` after checking it is a dict whose keys are all fields of the dataclass `cls`.

    Raises TypeError for anything but a dict and ValueError naming the unknown keys and
    the fields there are, so a misspelt key in a config file is one clear line."""
    if not isinstance(data, dict):
        raise TypeError(f"{cls.__name__} data must be a dict, got {type(data).__name__}")
    names = {field.name for field in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} fields {unknown}; fields are {sorted(names)}")
    return data
