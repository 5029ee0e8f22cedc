"""Vanilla CMAC: addressing, generalization, batching, collisions, clipping, the undo."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from cmac_helpers import CONFIGS, TD_CONFIG, dense, hashed, level_centres, uniform_inputs
from rl.cmac import CMAC, CMACConfig
from rl.cmac.lms import sparse_lms


@pytest.mark.parametrize("name", CONFIGS)
def test_addresses_are_in_range_with_one_per_partition(name):
    config, outputs = CONFIGS[name]
    cmac = CMAC(config, num_runs=4, num_outputs=outputs)
    x = uniform_inputs(config, (4, 300), margin=0.5)  # half of them outside the box
    addresses = cmac.addresses(x)
    expected = (4, 300) + ((outputs,) if outputs else ()) + (config.num_partitions,)
    assert addresses.shape == expected
    assert addresses.dtype == np.int64
    assert addresses.min() >= 0 and addresses.max() < config.num_storage
    # One run's single input gives the same addresses as inside a batch of inputs.
    assert np.array_equal(cmac.addresses(x[:, 7]), addresses[:, 7])


@pytest.mark.parametrize("shape", [(1, 1), (3, 1), (1, 3), (2, 5, 3)])
def test_calls_leave_their_arguments_alone(shape):
    d = shape[-1]
    config = CMACConfig((0.0,) * d, (1.0,) * d, 4, num_storage=32)
    cmac = CMAC(config, shape[0])
    x = np.full(shape, 0.3)
    target = np.ones(shape[:-1])
    for call in (cmac.addresses, cmac.predict):
        call(x)
        np.testing.assert_array_equal(x, 0.3)
    cmac.update(x, target, 0.5)
    np.testing.assert_array_equal(x, 0.3)
    np.testing.assert_array_equal(target, 1.0)


def test_inputs_outside_the_box_clip_to_it():
    config = hashed()
    cmac = CMAC(config, 2)
    x = uniform_inputs(config, (2, 50), margin=2.0)
    clipped = np.clip(x, config.lower, config.upper)
    assert np.array_equal(cmac.addresses(x), cmac.addresses(clipped))
    assert np.array_equal(cmac.predict(x), cmac.predict(clipped))


def test_collision_free_partitions_own_one_element_per_region():
    config = dense()
    cmac = CMAC(config)
    grid = np.stack(np.meshgrid(*[np.arange(config.num_partitions * r + 1)
                                  for r in config.resolution], indexing="ij"), -1).reshape(-1, 2)
    addresses = cmac.addresses(level_centres(config, grid)[None])[0]  # (G, P)
    offsets = config.partition_offsets()
    regions_per_partition = int(np.prod([r + 1 for r in config.resolution]))
    used = [set(addresses[:, t]) for t in range(config.num_partitions)]
    for t in range(config.num_partitions):
        # Region of each input in partition t, by the documented rule c = ⌊(q + k_t) / P⌋.
        regions = (grid + offsets[t]) // config.num_partitions
        ids = regions[:, 0] * 100 + regions[:, 1]
        # A region has one element, and distinct regions have distinct elements.
        assert len(set(zip(ids, addresses[:, t]))) == len(set(ids)) == len(used[t])
        assert len(used[t]) == regions_per_partition
        for other in range(t):
            assert not used[t] & used[other]


@pytest.mark.parametrize("offsets", ["asymmetric", "uniform"])
def test_nearby_inputs_share_elements_and_distant_ones_do_not(offsets):
    config = dense(offsets=offsets)
    cmac = CMAC(config)
    p = config.num_partitions
    start = np.array([17, 25])  # equal mod P: uniform partitions' corners lie on its diagonal
    for m in range(p + 3):
        for axis in range(2):
            moved = start.copy()
            moved[axis] += m
            a, b = cmac.addresses(level_centres(config, np.stack([start, moved]))[None])[0]
            # Moving m quanta (1/P of a region) along one axis leaves P - m partitions
            # in the same region; a region's width or more apart, none.
            assert len(set(a) & set(b)) == max(p - m, 0)
    a, b = cmac.addresses(level_centres(config, np.stack([start, start + 1]))[None])[0]
    # One quantum along that diagonal: uniform offsets put both axes' boundaries in
    # one partition, so generalization stretches along the diagonal; asymmetric
    # offsets put them in two.
    assert len(set(a) & set(b)) == (p - 2 if offsets == "asymmetric" else p - 1)


def test_partition_offsets_follow_tiles3():
    config = hashed()
    k = config.partition_offsets()
    t = np.arange(8)[:, None]
    assert np.array_equal(k, t * np.array([1, 3, 5]) % 8)
    for column in k.T:  # odd multipliers of a power of two: every displacement once
        assert sorted(column) == list(range(8))
    assert np.array_equal(hashed(offsets="uniform").partition_offsets(), np.repeat(t, 3, axis=1))


def test_addresses_are_the_same_in_another_process():
    config = hashed(hash_seed=12345, hash_per_run=True, num_storage=1000)
    x = uniform_inputs(config, (3, 20), seed=5)
    here = CMAC(config, 3, num_outputs=2).addresses(x)
    code = (
        "import json, sys, numpy as np\n"
        "from rl.cmac import CMAC, CMACConfig\n"
        "data = json.load(sys.stdin)\n"
        "cmac = CMAC(CMACConfig.from_dict(data['config']), 3, num_outputs=2)\n"
        "print(json.dumps(cmac.addresses(np.array(data['x'])).tolist()))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        input=json.dumps({"config": config.to_dict(), "x": x.tolist()}),
        capture_output=True, text=True, check=True, env={**os.environ, "PYTHONHASHSEED": "999"},
    )
    assert np.array_equal(np.array(json.loads(result.stdout)), here)


def test_addresses_are_pinned():
    # A change of hash, keys or quantization shows here: saved weights depend on them.
    config = CMACConfig((0.0, 0.0), (1.0, 1.0), (5, 7), num_partitions=4, num_storage=100,
                        hash_seed=3)
    addresses = CMAC(config).addresses(np.array([[[0.1, 0.2], [0.9, 0.35]]]))
    assert addresses.tolist() == [[[50, 93, 25, 88], [11, 18, 8, 6]]]


def test_hash_functions_are_drawn_per_run_or_shared():
    x = uniform_inputs(hashed(), (1, 200), seed=1)
    shared = CMAC(hashed(), 3).addresses(np.repeat(x, 3, axis=0))
    assert all(np.array_equal(shared[0], shared[r]) for r in range(3))
    per_run = CMAC(hashed(hash_per_run=True), 5).addresses(np.repeat(x, 5, axis=0))
    assert not np.array_equal(per_run[0], per_run[1])
    # Run r's hash functions do not depend on the batch size.
    smaller = CMAC(hashed(hash_per_run=True), 3).addresses(np.repeat(x, 3, axis=0))
    assert np.array_equal(smaller, per_run[:3])
    collisions = CMAC(hashed(hash_per_run=True, num_storage=1000), 5).collisions()
    assert len(set(collisions.tolist())) > 1


def test_each_output_has_its_own_hash_and_storage():
    config = hashed()
    cmac = CMAC(config, 2, num_outputs=3)
    x = uniform_inputs(config, (2, 100), seed=2)
    addresses = cmac.addresses(x)
    assert not np.array_equal(addresses[..., 0, :], addresses[..., 1, :])
    before = cmac.predict(x)
    cmac.update(x[:, 0], np.array([5.0, -5.0]), 0.5, output=np.array([1, 1]))
    after = cmac.predict(x)
    assert np.array_equal(after[..., [0, 2]], before[..., [0, 2]])
    assert not np.array_equal(after[..., 1], before[..., 1])


def test_predict_is_the_average_of_the_addressed_elements():
    config, outputs = CONFIGS["hashed per run, with outputs"]
    cmac = CMAC(config, 4, num_outputs=outputs)
    cmac.weights = np.random.default_rng(3).normal(size=cmac.weights.shape)
    x = uniform_inputs(config, (4, 30), seed=4)
    addresses = cmac.addresses(x)  # (B, N, K, P)
    runs = np.arange(4)[:, None, None, None]
    outputs_axis = np.arange(outputs)[None, None, :, None]
    expected = cmac.weights[runs, outputs_axis, addresses].mean(axis=-1)
    np.testing.assert_allclose(cmac.predict(x), expected, rtol=0, atol=1e-15)


def test_predict_of_some_runs_is_theirs_of_every_run():
    config, outputs = CONFIGS["hashed per run, with outputs"]
    cmac = CMAC(config, 5, num_outputs=outputs)
    cmac.weights = np.random.default_rng(3).normal(size=cmac.weights.shape)
    x = uniform_inputs(config, (5, 7), seed=4)
    runs = [3, 0]
    np.testing.assert_array_equal(cmac.predict(x[runs], runs=runs), cmac.predict(x)[runs])
    for bad, error in (([], ValueError), ([0, 0], ValueError), ([5], ValueError),
                       ([-1], ValueError), ([[1]], TypeError), ([0.0], TypeError)):
        with pytest.raises(error, match="runs must"):
            cmac.predict(x[:1], runs=bad)
    with pytest.raises(ValueError, match=r"x must have shape \(B=2"):
        cmac.predict(x, runs=runs)


@pytest.mark.parametrize("name", CONFIGS)
def test_update_is_sparse_lms_on_the_addresses(name):
    config, outputs = CONFIGS[name]
    num_runs = 6
    cmac = CMAC(config, num_runs, num_outputs=outputs)
    rng = np.random.default_rng(5)
    reference = rng.normal(size=cmac.weights.shape)
    cmac.weights = reference
    for _ in range(20):
        x = uniform_inputs(config, (num_runs,), seed=int(rng.integers(1 << 30)), margin=0.2)
        target = rng.normal(size=num_runs)
        beta = rng.uniform(0, 1, size=num_runs)
        output = rng.integers(0, outputs, size=num_runs) if outputs else None
        k = outputs or 1
        rows = np.arange(num_runs) * k + (output if outputs else 0)
        addresses = cmac.addresses(x)
        chosen = addresses[np.arange(num_runs), output] if outputs else addresses
        prediction = cmac.predict(x)
        if outputs:
            prediction = prediction[np.arange(num_runs), output]
        error = cmac.update(x, target, beta, output=output)
        np.testing.assert_array_equal(error, target - prediction)
        reference = sparse_lms(reference.reshape(num_runs * k, -1), chosen, error, beta,
                               rows=rows).reshape(reference.shape)
        np.testing.assert_array_equal(cmac.weights, reference)


def test_batched_updates_equal_sequential_ones():
    config = hashed(hash_per_run=True, num_storage=16)  # many collisions within an input
    num_runs = 5
    batched = CMAC(config, num_runs, num_outputs=2)
    one_at_a_time = CMAC(config, num_runs, num_outputs=2)
    rng = np.random.default_rng(6)
    for _ in range(30):
        x = uniform_inputs(config, (num_runs,), seed=int(rng.integers(1 << 30)))
        target = rng.normal(size=num_runs)
        output = rng.integers(0, 2, size=num_runs)
        errors = batched.update(x, target, 0.3, output=output)
        for run in range(num_runs):
            beta = np.where(np.arange(num_runs) == run, 0.3, 0.0)
            error = one_at_a_time.update(x, target, beta, output=output)
            assert error[run] == errors[run]
    np.testing.assert_array_equal(batched.weights, one_at_a_time.weights)


@pytest.mark.parametrize("name", CONFIGS)
def test_n_samples_per_call_equal_n_successive_calls(name):
    config, outputs = CONFIGS[name]
    num_runs, num_samples = 3, 40
    rng = np.random.default_rng(12)
    x = uniform_inputs(config, (num_runs, num_samples), seed=13, margin=0.2)
    x[:, 1::4] = x[:, ::4]  # repeated samples: they address the same elements
    target = rng.normal(size=(num_runs, num_samples))
    beta = np.array([0.7, 0.3, 0.0])
    output = rng.integers(0, outputs, size=(num_runs, num_samples)) if outputs else None
    at_once, successive = (CMAC(config, num_runs, num_outputs=outputs) for _ in range(2))
    at_once.weights = successive.weights = rng.normal(size=at_once.weights.shape)
    errors = at_once.update(x, target, beta, output=output)
    assert errors.shape == (num_runs, num_samples)
    for n in range(num_samples):
        error = successive.update(x[:, n], target[:, n], beta,
                                  output=None if output is None else output[:, n])
        np.testing.assert_array_equal(errors[:, n], error)
    np.testing.assert_array_equal(at_once.weights, successive.weights)


def test_updates_hitting_one_element_accumulate():
    config = CMACConfig((0.0,), (1.0,), 4, num_partitions=8, num_storage=1)
    cmac = CMAC(config, 2)
    cmac.update(np.array([[0.3], [0.8]]), np.array([1.0, -2.0]), 0.25)
    # All 8 partitions address the single element: it moves 8 times β ε.
    np.testing.assert_allclose(cmac.weights[:, 0], [8 * 0.25 * 1.0, 8 * 0.25 * -2.0])


def test_unit_learning_rate_fits_a_sample_without_self_collisions():
    config = dense()
    cmac = CMAC(config, 3, initial_value=0.7)
    x = uniform_inputs(config, (3,), seed=7)
    target = np.array([1.0, -4.0, 2.5])
    np.testing.assert_allclose(cmac.predict(x), 0.7)
    error = cmac.update(x, target, 1.0)
    np.testing.assert_allclose(error, target - 0.7)
    np.testing.assert_allclose(cmac.predict(x), target, atol=1e-12)


def test_learns_a_smooth_function_to_a_stated_error():
    config = CMACConfig((0.0, 0.0), (1.0, 1.0), 10, num_partitions=8, num_storage=2048)
    num_runs = 2
    cmac = CMAC(config, num_runs)

    def target(x):
        return np.sin(2 * np.pi * x[..., 0]) * np.cos(np.pi * x[..., 1])

    rng = np.random.default_rng(8)
    for _ in range(20_000):
        x = rng.random((num_runs, 2))
        cmac.update(x, target(x), 0.2)
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41)), -1).reshape(1, -1, 2)
    grid = np.repeat(grid, num_runs, axis=0)
    rmse = np.sqrt(np.mean((cmac.predict(grid) - target(grid)) ** 2, axis=1))
    assert np.all(rmse < 0.05), rmse


def test_collision_count_matches_a_brute_force_count():
    config = CMACConfig((0.0, 0.0), (1.0, 1.0), (4, 3), num_partitions=4, num_storage=40,
                        hash_per_run=True)
    num_runs, outputs = 3, 2
    cmac = CMAC(config, num_runs, num_outputs=outputs)
    grid = np.stack(np.meshgrid(*[np.arange(config.num_partitions * r + 1)
                                  for r in config.resolution], indexing="ij"), -1).reshape(-1, 2)
    addresses = cmac.addresses(np.repeat(level_centres(config, grid)[None], num_runs, 0))
    offsets = config.partition_offsets()
    expected = np.zeros((num_runs, outputs), dtype=int)
    for r in range(num_runs):
        for k in range(outputs):
            element_of = {}
            for t in range(config.num_partitions):
                for q, element in zip(grid, addresses[r, :, k, t]):
                    region = (t,) + tuple((q + offsets[t]) // config.num_partitions)
                    assert element_of.setdefault(region, element) == element
            elements = np.array(list(element_of.values()))
            counts = np.bincount(elements, minlength=config.num_storage)
            expected[r, k] = counts[counts > 1].sum()
    assert len(element_of) == config.num_regions
    np.testing.assert_array_equal(cmac.collisions(), expected)
    assert np.all(expected >= config.num_regions - config.num_storage)


def test_with_enough_storage_there_are_no_collisions():
    small = CMACConfig((0.0,), (1.0,), 15, num_partitions=4, num_storage=63)
    enough = CMACConfig((0.0,), (1.0,), 15, num_partitions=4, num_storage=64)
    assert small.num_regions == enough.num_regions == 64
    assert not small.collision_free and enough.collision_free
    assert np.all(CMAC(small, 2).collisions() > 0)
    assert np.all(CMAC(enough, 2, num_outputs=3).collisions() == 0)


def test_config_round_trips_through_json():
    config = hashed(offsets="uniform", hash_seed=9, hash_per_run=True)
    assert CMACConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ValueError, match="unknown"):
        CMACConfig.from_dict({**config.to_dict(), "tilings": 3})


def test_asymmetric_offsets_fit_3d_plane_waves_slightly_better_early():
    # What the demo measures, small: noisy samples of sin 2π(k·x) in random
    # directions, 1000 per run, collision-free. The gain is small but consistent,
    # so the test asks asymmetric offsets to win most pairs, not all.
    runs, samples, rng = 8, 1000, np.random.default_rng(14)
    grid = np.stack(np.meshgrid(*[np.linspace(0, 1, 21)] * 3, indexing="ij"), -1)
    grid = np.repeat(grid.reshape(1, -1, 3), runs, axis=0)
    rmse = {"asymmetric": [], "uniform": []}
    for _ in range(8):
        k = rng.standard_normal(3)
        k *= 1.5 / np.linalg.norm(k)
        x = rng.random((runs, samples, 3))
        y = np.sin(2 * np.pi * x @ k) + 0.1 * rng.standard_normal((runs, samples))
        for offsets, errors in rmse.items():
            config = CMACConfig((0.0,) * 3, (1.0,) * 3, 8, num_partitions=8,
                                num_storage=8 * 9**3, offsets=offsets)
            assert config.collision_free
            cmac = CMAC(config, runs)
            cmac.update(x, y, 0.5)
            errors.append(np.sqrt(np.mean((cmac.predict(grid) - np.sin(2 * np.pi * grid @ k)) ** 2,
                                          axis=1)))
    asymmetric, uniform = np.array(rmse["asymmetric"]), np.array(rmse["uniform"])
    assert (asymmetric < uniform).mean() >= 0.75
    assert np.mean(1 - asymmetric / uniform) > 0


@pytest.mark.parametrize("target, rate", [
    (lambda y: y.fill(1.7e308), 1.0),                            # every sample
    (lambda y: y.__setitem__((1, 7), -1.7e308), 1.0),            # one sample late in run 1
    (lambda y: y.__setitem__((0, 19), 1e308), 0.5),              # the very last sample
    (lambda y: y.__setitem__((1, 0), 4.4e307), 1e3),             # a rate that overshoots
])


def test_update_that_overflows_is_refused_and_changes_nothing(target, rate):
    cmac = CMAC(hashed(hash_per_run=True), 2, num_outputs=2)
    rng = np.random.default_rng(1)
    cmac.update(uniform_inputs(cmac.config, (2, 50), seed=3), rng.normal(size=(2, 50)), 0.3,
                output=rng.integers(0, 2, (2, 50)))
    before = cmac.weights.copy()
    x = uniform_inputs(cmac.config, (2, 20), seed=4)
    y = rng.normal(size=(2, 20))
    target(y)
    with pytest.raises(ValueError, match="nothing was changed"):
        cmac.update(x, y, rate, output=rng.integers(0, 2, (2, 20)))
    np.testing.assert_array_equal(cmac.weights, before)
    assert np.isfinite(cmac.predict(x)).all()


def test_weights_at_the_limit_still_predict_finitely():
    cmac = CMAC(hashed())
    limit = np.finfo(float).max / cmac.config.num_partitions
    cmac.weights = np.full((1, 64), limit)
    assert np.isfinite(cmac.predict(uniform_inputs(cmac.config, (1, 30), seed=0))).all()
    for value in (np.full((1, 64), limit * 1.01), np.full((1, 64), -np.inf)):
        with pytest.raises(ValueError, match="finite"):
            cmac.weights = value
    with pytest.raises(ValueError, match="initial_value"):
        CMAC(hashed(), initial_value=1e308)


def test_count_clipped():
    q = CMAC(TD_CONFIG, num_runs=2, num_outputs=3)
    x = np.array([[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.0, -3.5]],
                  [[0.2, 2.0, 3.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    np.testing.assert_array_equal(q.count_clipped(x), [2, 0])


def test_quantization_is_step_one():
    config = hashed()
    lower, scale, top = config.quantization()
    x = uniform_inputs(config, (50,), seed=3)
    u = (x - np.asarray(config.lower)) / (np.asarray(config.upper) - np.asarray(config.lower))
    np.testing.assert_allclose((x - lower) * scale, 8 * u * np.array([4, 6, 3]), rtol=1e-12)
    np.testing.assert_array_equal(top, 8.0 * np.array([4, 6, 3]))


@pytest.mark.parametrize("name", CONFIGS)
def test_address_table_is_public_and_read_only(name):
    config, outputs = CONFIGS[name]
    cmac = CMAC(config, num_runs=3, num_outputs=outputs)
    table, k = cmac.address_table, outputs or 1
    hashes = 3 if config.hash_per_run and not config.collision_free else 1
    assert table.table.shape[0] == config.num_partitions and table.table.dtype == np.uint64
    assert table.columns.shape == (config.num_dims, hashes, k)
    np.testing.assert_array_equal(table.base, np.arange(3 * k).reshape(3, k) * config.num_storage)
    np.testing.assert_array_equal(table.lower, config.lower)
    np.testing.assert_array_equal(table.upper, config.upper)
    assert table.storage == config.num_storage
    for array in (table.lower, table.upper, table.scale, table.top, table.table, table.columns,
                  table.base):
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0


def test_undo_update_restores_the_weights_before_the_last_update():
    cmac = CMAC(hashed(hash_per_run=True, num_storage=16), 3, num_outputs=2)
    rng = np.random.default_rng(4)
    cmac.weights = rng.normal(size=cmac.weights.shape)
    x = uniform_inputs(cmac.config, (3, 20), seed=5)
    cmac.update(x[:, :5], rng.normal(size=(3, 5)), 0.5, output=rng.integers(0, 2, (3, 5)))
    before = cmac.weights.copy()
    cmac.update(x, rng.normal(size=(3, 20)), np.array([0.5, 1.0, 0.0]),
                output=rng.integers(0, 2, (3, 20)))
    assert not np.array_equal(cmac.weights, before)
    cmac.undo_update()
    np.testing.assert_array_equal(cmac.weights, before)
    with pytest.raises(ValueError, match="no update to undo"):
        cmac.undo_update()
    with pytest.raises(ValueError, match="nothing was changed"):
        cmac.update(x[:, 0], np.full(3, 1.7e308), 1.0, output=np.zeros(3, dtype=int))
    with pytest.raises(ValueError, match="no update to undo"):
        cmac.undo_update()
