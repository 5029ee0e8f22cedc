"""Saving a CMAC and reading it back (`rl.cmac.files`): round trips, names, and the files
`CMAC.load` refuses, naming them."""

import json
import re

import numpy as np
import pytest

from cmac_helpers import hashed, uniform_inputs
from rl.cmac import CMAC, CMACConfig
from rl.cmac.files import load_model
from rl.common.io import save_bundle


def test_save_and_load_round_trip(tmp_path):
    config = hashed(hash_per_run=True, hash_seed=4)
    cmac = CMAC(config, 3, num_outputs=2)
    rng = np.random.default_rng(10)
    for _ in range(50):
        cmac.update(uniform_inputs(config, (3,), seed=int(rng.integers(1 << 30))),
                    rng.normal(size=3), 0.5, output=rng.integers(0, 2, 3))
    json_path, npz_path = cmac.save(tmp_path / "q")
    assert json_path.name == "q.json" and re.fullmatch(r"q\.[0-9a-f]{16}\.npz", npz_path.name)
    loaded = CMAC.load(tmp_path / "q.npz")
    assert loaded.config == config and loaded.num_outputs == 2
    x = uniform_inputs(config, (3, 40), seed=11)
    np.testing.assert_array_equal(loaded.predict(x), cmac.predict(x))
    # A second save replaces the first and leaves no stale arrays file behind.
    cmac.update(x[:, 0], np.ones(3), 0.5, output=np.zeros(3, dtype=int))
    assert cmac.save(tmp_path / "q")[1] != npz_path and not npz_path.exists()
    assert len([p for p in tmp_path.iterdir() if p.suffix == ".npz"]) == 1
    np.testing.assert_array_equal(CMAC.load(tmp_path / "q").weights, cmac.weights)


def _hostile(cmac):
    """(description, metadata changes, arrays) for files CMAC.load must refuse."""
    good = cmac.to_dict()
    weights = cmac.weights
    return [
        ("shape", {}, {"weights": np.zeros(weights.shape[:-1] + (65,))}),
        ("arrays must be", {}, {"other": weights}),
        ("arrays must be", {}, {"weights": weights, "extra": weights}),
        ("dtype complex", {}, {"weights": weights + 1j}),
        ("dtype <U", {}, {"weights": np.full(weights.shape, "a")}),
        ("finite", {}, {"weights": np.full(weights.shape, np.nan)}),
        ("describe a CMAC", {"kind": "Something"}, {"weights": weights}),
        ("describe a CMAC", {"kind": "MultiresolutionCMAC"}, {"weights": weights}),
        ("must be a dict", {"config": [1, 2]}, {"weights": weights}),
        ("unknown CMACConfig fields", {"config": {**good["config"], "x": 1}},
         {"weights": weights}),
        ("num_storage", {"config": {**good["config"], "num_storage": 10**400}},
         {"weights": weights}),
        ("num_runs", {"num_runs": "3"}, {"weights": weights}),
        ("num_runs", {"num_runs": True}, {"weights": weights}),
        ("shape", {"num_runs": 10**400}, {"weights": weights}),
        ("num_outputs", {"num_outputs": -2}, {"weights": weights}),
    ]


@pytest.mark.parametrize("case", range(15))
def test_load_refuses_hostile_files_naming_them(tmp_path, case):
    cmac = CMAC(hashed(), 3, num_outputs=2)
    match, changes, arrays = _hostile(cmac)[case]
    save_bundle(tmp_path / "q", {**cmac.to_dict(), **changes}, arrays)
    with pytest.raises(ValueError, match=re.escape(str(tmp_path))) as error:
        CMAC.load(tmp_path / "q")
    assert match in str(error.value)


def _truncate(path):
    path.write_bytes(path.read_bytes()[:100])


@pytest.mark.parametrize("damage, match", [
    (lambda json_path, npz_path: _truncate(npz_path), "does not match the digest"),
    (lambda json_path, npz_path: npz_path.write_bytes(b"PK\x03\x04garbage"), "digest"),
    (lambda json_path, npz_path: npz_path.unlink(), "cannot be read"),
    (lambda json_path, npz_path: json_path.unlink(), "cannot be read"),
    (lambda json_path, npz_path: json_path.write_text("{not json"), "not valid JSON"),
    (lambda json_path, npz_path: json_path.write_text("[" * 100_000), "not valid JSON"),
    (lambda json_path, npz_path: json_path.write_bytes(b"\xff\xfe"), "cannot be read"),
    (lambda json_path, npz_path: json_path.write_text("[]"), "arrays file"),
    (lambda json_path, npz_path: json_path.write_text(
        json.dumps({"kind": "CMAC", "arrays": {"file": "../q.npz", "sha256": "0"}})),
     "arrays file"),
])


def test_load_refuses_damaged_files_naming_them(tmp_path, damage, match):
    cmac = CMAC(hashed(), 2)
    damage(*cmac.save(tmp_path / "q"))
    with pytest.raises(ValueError, match=match) as error:
        CMAC.load(tmp_path / "q")
    assert str(tmp_path) in str(error.value)


def test_names_with_dots_keep_them(tmp_path):
    config = hashed()
    runs = {}
    for name, value in (("run_beta0.1", 1.0), ("run_beta0.2", 2.0)):
        runs[name] = CMAC(config, initial_value=value)
        json_path, npz_path = runs[name].save(tmp_path / name)
        assert json_path.name == f"{name}.json" and npz_path.name.startswith(f"{name}.")
    for name, cmac in runs.items():
        for given in (name, f"{name}.json", f"{name}.npz"):
            np.testing.assert_array_equal(CMAC.load(tmp_path / given).weights, cmac.weights)


def test_load_model_checks_each_named_array_against_its_level(tmp_path):
    config = hashed()
    save_bundle(tmp_path / "pair", {"kind": "Pair", "config": config.to_dict(), "num_runs": 2,
                                    "num_outputs": None},
                {"a": np.zeros((2, 64)), "b": np.ones((2, 64))})

    def build(config, num_runs, num_outputs, arrays):
        return config, num_runs, num_outputs, sorted(arrays)

    assert load_model(tmp_path / "pair.json", "Pair", CMACConfig.from_dict,
                      lambda c: {"a": c, "b": c}, build) == (config, 2, None, ["a", "b"])
    for levels, match in ((lambda c: {"a": c}, "arrays must be"),
                          (lambda c: {"a": c, "b": hashed(num_storage=32)}, "'b' must have shape")):
        with pytest.raises(ValueError, match=match) as error:
            load_model(tmp_path / "pair", "Pair", CMACConfig.from_dict, levels, build)
        assert str(tmp_path / "pair.json") in str(error.value)
    with pytest.raises(ValueError, match="must describe a CMAC"):
        load_model(tmp_path / "pair", "CMAC", CMACConfig.from_dict, lambda c: {"a": c}, build)
