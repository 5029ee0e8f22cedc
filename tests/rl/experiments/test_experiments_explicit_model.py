"""The explicit-model approach against SVI (`rl.experiments.explicit_model`): value losses
against the optimum at tiny sizes, written, and a config that names the field at fault."""

import csv

import numpy as np
import pytest

from rl.experiments import explicit_model, summary


EXPLICIT = explicit_model.ExplicitModelConfig(runs=3, steps=400, checkpoints=3)


@pytest.fixture(scope="module")
def explicit_results():
    done = []
    results = explicit_model.run(EXPLICIT, progress=done.append)
    assert done == list(results["checkpoints"]) == [10, 63, 400]
    return results


def test_explicit_model_losses_are_against_the_optimum(explicit_results):
    for name in ("svi", "model"):
        loss = explicit_results["curves"][f"{name}_loss"]
        optimal = explicit_results["curves"][f"{name}_optimal"]
        assert loss.shape == optimal.shape == (3, EXPLICIT.runs)
        assert np.all(loss >= -1e-9)                  # nothing beats V*
        np.testing.assert_allclose(loss[optimal], 0, atol=1e-9)
        assert np.all(loss[~optimal] > 0)


def test_explicit_model_write(explicit_results, tmp_path):
    assert explicit_model.write(explicit_results, tmp_path) == tmp_path
    assert {p.name for p in tmp_path.iterdir()} == {"curves.csv", "explicit_model.png",
                                                    "summary.json", "report.md"}
    (row,) = summary.read(tmp_path)
    assert row["seeds"] == explicit_results["config"].runs and row["trials"] is None
    assert row["claim"].startswith("Explicit model against SVI") and "SVI" in row["reference"]
    with open(tmp_path / "curves.csv") as f:
        assert [int(row["transitions"]) for row in csv.DictReader(f)] == [10, 63, 400]
    assert "## Explicit model against SVI" in (tmp_path / "report.md").read_text()


@pytest.mark.parametrize("config_type, field, value", [
    (explicit_model.ExplicitModelConfig, "greedy_probability", 1.5),
    (explicit_model.ExplicitModelConfig, "checkpoints", 1),
    (explicit_model.ExplicitModelConfig, "seed", -1),
])
def test_a_bad_field_is_named(config_type, field, value):
    with pytest.raises(ValueError, match=field):
        config_type(**{field: value})


def test_run_refuses_another_config():
    with pytest.raises(TypeError, match="config must be"):
        explicit_model.run({"grid": 10})
