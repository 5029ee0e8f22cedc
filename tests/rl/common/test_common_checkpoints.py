"""`rl.common.checkpoints.open_checkpoint`: a checkpoint's kind, fields, config and seeds
checked before a learner is built for it, each fault naming the file and the field."""

import dataclasses
import json

import numpy as np
import pytest

from rl.common.checkpoints import open_checkpoint
from rl.common.fields import known_fields
from rl.common.io import save_bundle


@dataclasses.dataclass(frozen=True)
class Settings:
    rate: float = 0.5
    size: int = 3

    def __post_init__(self):
        if self.size < 1:
            raise ValueError(f"size must be >= 1, got {self.size}")

    @classmethod
    def from_dict(cls, data):
        return cls(**known_fields(cls, data))


class Learner:
    def __init__(self, settings, seeds):
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct, got {seeds}")
        self.settings, self.seeds = settings, list(seeds)


def saved(tmp_path, **metadata):
    fields = {"kind": "Toy", "config": {"rate": 0.5, "size": 3}, "seeds": [1, 2], **metadata}
    json_path, _ = save_bundle(tmp_path / "ckpt", fields, {"w": np.arange(3.0)})
    return json_path


def opened(path, **kwargs):
    return open_checkpoint(path, "Toy", Settings, ("config", "seeds"), Learner, **kwargs)


def test_a_checkpoint_opens_into_a_new_learner_with_its_arrays(tmp_path):
    learner, metadata, arrays = opened(saved(tmp_path), config=Settings(), seeds=[1, 2])
    assert learner.settings == Settings() and learner.seeds == [1, 2]
    assert metadata["kind"] == "Toy"
    np.testing.assert_array_equal(arrays["w"], [0.0, 1.0, 2.0])


@pytest.mark.parametrize("metadata, kwargs, message", [
    ({"kind": "SVIC"}, {}, "field 'kind' must be 'Toy', got 'SVIC'"),
    ({"config": {"rate": 0.5, "colour": 1}}, {}, "field 'config' is not a valid Settings: unknown"),
    ({"config": {"size": 0}}, {}, "field 'config' is not a valid Settings: size must be >= 1"),
    ({}, {"config": Settings(rate=0.2)}, r"field 'config' differs from this run's in \['rate'\]"),
    ({}, {"seeds": [2, 1]}, r"field 'seeds' is \[1, 2\], this run's \[2, 1\]"),
    ({"seeds": [4, 4]}, {}, "field 'seeds': seeds must be distinct"),
])
def test_what_does_not_fit_is_named(tmp_path, metadata, kwargs, message):
    path = saved(tmp_path, **metadata)
    with pytest.raises(ValueError, match=message) as error:
        opened(path, **kwargs)
    assert str(path) in str(error.value)


def test_a_missing_field_is_named(tmp_path):
    path = saved(tmp_path)
    data = json.loads(path.read_text())
    del data["seeds"]
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="field 'seeds' is missing"):
        opened(path)
