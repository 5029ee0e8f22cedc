"""The checks of `CMACConfig`'s fields and of `CMAC`'s arguments (`rl.cmac.checks`): bad
values raise, naming them, and change nothing."""

import numpy as np
import pytest

from cmac_helpers import TD_CONFIG, hashed, td_batch, td_trained, uniform_inputs
from rl.cmac import CMAC, CMACConfig, check_size


@pytest.mark.parametrize("fields, error", [
    ({"lower": (0.0, 1.0), "upper": (1.0,)}, ValueError),
    ({"lower": (0.0,), "upper": (0.0,)}, ValueError),
    ({"lower": (float("nan"),), "upper": (1.0,)}, ValueError),
    ({"lower": ("a",), "upper": (1.0,)}, TypeError),
    ({"resolution": 0}, ValueError),
    ({"resolution": 2.5}, TypeError),
    ({"resolution": (2, 3)}, ValueError),
    ({"num_partitions": 0}, ValueError),
    ({"num_partitions": True}, TypeError),
    ({"num_storage": 0}, ValueError),
    ({"num_storage": 2**40}, ValueError),
    ({"offsets": "random"}, ValueError),
    ({"hash_seed": -1}, ValueError),
    ({"hash_per_run": 1}, TypeError),
    ({"lower": (-1e308,), "upper": (1e308,)}, ValueError),  # upper − lower overflows
    ({"lower": (0.0,), "upper": (5e-324,)}, ValueError),  # too narrow to quantize
])


def test_config_rejects_bad_fields(fields, error):
    with pytest.raises(error):
        CMACConfig(**{"lower": (0.0,), "upper": (1.0,), "resolution": 4, **fields})


def test_bad_inputs_raise_and_change_nothing():
    config = hashed()
    cmac = CMAC(config, 2, num_outputs=2)
    cmac.weights = np.random.default_rng(9).normal(size=cmac.weights.shape)
    before = cmac.weights.copy()
    x = uniform_inputs(config, (2,))
    good = dict(target=np.zeros(2), learning_rate=0.1, output=np.array([0, 1]))
    bad_calls = [
        ({"x": np.full((2, 3), np.nan)}, ValueError),
        ({"x": np.full((2, 3), np.inf)}, ValueError),
        ({"x": np.zeros((3, 3))}, ValueError),
        ({"x": np.zeros((2, 2))}, ValueError),
        ({"x": np.zeros((2, 4, 1, 3))}, ValueError),
        ({"x": np.zeros((2, 4, 3))}, ValueError),  # N samples a run need (2, 4) targets
        ({"x": np.zeros((2, 4, 3)), "target": np.zeros((2, 4))}, ValueError),  # and outputs
        ({"x": np.array([["a"] * 3] * 2)}, TypeError),
        ({"target": np.zeros(3)}, ValueError),
        ({"target": np.array([0.0, np.nan])}, ValueError),
        ({"learning_rate": -0.1}, ValueError),
        ({"learning_rate": np.array([0.1, np.inf])}, ValueError),
        ({"output": np.array([0, 2])}, ValueError),
        ({"output": np.array([0.0, 1.0])}, TypeError),
        ({"output": None}, ValueError),
    ]
    for change, error in bad_calls:
        arguments = {"x": x, **good, **change}
        with pytest.raises(error):
            cmac.update(**arguments)
    np.testing.assert_array_equal(cmac.weights, before)
    for x_bad in (np.full((2, 3), np.nan), np.zeros((2, 2)), np.zeros(3)):
        with pytest.raises(ValueError):
            cmac.predict(x_bad)
    with pytest.raises(ValueError, match="no outputs"):
        CMAC(config, 2).update(x, np.zeros(2), 0.1, output=np.array([0, 0]))
    with pytest.raises(TypeError):
        CMAC({"lower": (0,)})
    with pytest.raises(ValueError):
        CMAC(config, num_runs=0)
    for initial_value, error in ((True, TypeError), ("0.5", TypeError), (np.nan, ValueError)):
        with pytest.raises(error, match="initial_value"):
            CMAC(config, initial_value=initial_value)


@pytest.mark.parametrize("value", [np.ones(64) + 1j, np.array(["a"] * 64), [None] * 64,
                                   np.ones(64, dtype=bool), [[1.0] * 64, [1.0]]])


def test_weights_refuse_non_real_arrays(value):
    cmac = CMAC(hashed())
    with pytest.raises(TypeError, match="weights"):
        cmac.weights = value
    assert np.all(cmac.weights == 0)


@pytest.mark.parametrize("change, match", [
    ({"x": np.zeros((6, 2))}, "shape"),
    ({"output": np.full(6, 3)}, "output"),
    ({"reward": np.full(6, np.nan)}, "reward"),
    ({"discount": np.full(6, 1.5)}, "discount"),
    ({"learning_rate": -0.1}, "learning_rate"),
    ({"active": np.ones(6)}, "active"),
    ({"traces": np.zeros((6, 3, 32))}, "traces"),
    ({"trace_decay": np.zeros(6)}, "trace_decay needs traces"),
])


def test_td_update_validates_and_changes_nothing(change, match):
    q = td_trained()
    before = q.weights.copy()
    x, k, r, discount, x_next = td_batch(3)
    arguments = {**dict(x=x, output=k, reward=r, discount=discount, x_next=x_next,
                        learning_rate=0.1), **change}
    if "traces" in change:
        arguments["trace_decay"] = np.zeros(6)
    with pytest.raises((ValueError, TypeError), match=match):
        q.td_update(**arguments)
    np.testing.assert_array_equal(q.weights, before)
    with pytest.raises(ValueError, match="outputs"):
        CMAC(TD_CONFIG, num_runs=6).td_update(x, k, r, discount, x_next, 0.1)


def test_check_size_refuses_tables_and_weights_too_big_and_counts_hash_sets():
    assert check_size(hashed(), 5) == 1
    assert check_size(hashed(hash_per_run=True), 5, 3) == 5
    dense = CMACConfig((0.0,), (1.0,), 4, num_storage=64, hash_per_run=True)
    assert dense.collision_free and check_size(dense, 5) == 1
    per_run = CMACConfig((0.0,) * 2, (1.0,) * 2, 100, num_partitions=16, hash_per_run=True)
    assert check_size(per_run, 100) == 100
    with pytest.raises(ValueError, match="address tables would take"):
        check_size(per_run, 1000)
    with pytest.raises(ValueError, match="address tables would take"):
        CMAC(per_run, 1000)
    with pytest.raises(ValueError, match="weights would take"):
        check_size(hashed(num_storage=2**31), 4)
