"""Multiresolution CMAC: configuration, residual learning, schedules, drift, persistence."""

import json

import numpy as np
import pytest

from rl.cmac import CMAC, CMACConfig
from rl.common.io import save_bundle
from rl.cmac.multiresolution import MultiresolutionCMAC, MultiresolutionConfig, Parallel, Staged


def stack(num_levels=4, **fields):
    return MultiresolutionConfig.geometric((0.0,), (1.0,), 2, num_levels,
                                           **{"num_partitions": 4, "num_storage": 128, **fields})


def test_geometric_levels_go_coarse_to_fine():
    config = MultiresolutionConfig.geometric((0.0, -1.0), (1.0, 1.0), (2, 3), 3, factor=2,
                                             num_storage=64, hash_seed=5)
    assert [level.resolution for level in config.levels] == [(2, 3), (4, 6), (8, 12)]
    assert [level.hash_seed for level in config.levels] == [5, 6, 7]
    assert all(level.num_storage == 64 for level in config.levels)


@pytest.mark.parametrize("levels, message", [
    ((), "non-empty"),
    ((CMACConfig((0.0,), (1.0,), 4), CMACConfig((0.0,), (1.0,), 2)), "coarse to fine"),
    ((CMACConfig((0.0,), (1.0,), 2), CMACConfig((0.0,), (2.0,), 4)), "same box"),
])
def test_config_rejects_bad_stacks(levels, message):
    with pytest.raises(ValueError, match=message):
        MultiresolutionConfig(levels)
    with pytest.raises(TypeError):
        MultiresolutionConfig(("not a config",))


def test_geometric_requires_integer_resolutions():
    for coarsest in (2.7, (2, 2.5), "2"):
        with pytest.raises(TypeError, match="coarsest"):
            MultiresolutionConfig.geometric((0.0, 0.0), (1.0, 1.0), coarsest, 2)


def test_config_round_trips_through_json():
    config = stack(hash_per_run=True)
    assert MultiresolutionConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config


def test_prediction_is_the_sum_of_the_levels():
    model = MultiresolutionCMAC(stack(), num_runs=3, num_outputs=2)
    rng = np.random.default_rng(0)
    for level in model.levels:
        level.weights = rng.normal(size=level.weights.shape)
    x = rng.random((3, 10, 1))
    np.testing.assert_allclose(model.predict(x), sum(level.predict(x) for level in model.levels))
    np.testing.assert_array_equal(model.predict(x[[2]], runs=[2]), model.predict(x)[[2]])


def test_each_level_learns_the_residual_of_the_coarser_ones():
    model = MultiresolutionCMAC(stack(3), num_runs=2)
    rng = np.random.default_rng(1)
    for level in model.levels:
        level.weights = rng.normal(size=level.weights.shape)
    x, target = rng.random((2, 1)), np.array([1.5, -0.5])
    values = [level.predict(x) for level in model.levels]
    copies = [CMAC(level.config, 2) for level in model.levels]
    for copy, level in zip(copies, model.levels):
        copy.weights = level.weights
    rates = np.array([0.5, 0.25, 0.125])
    error = model.update(x, target, rates)
    np.testing.assert_allclose(error, target - sum(values))
    # Level l's own update: toward y − Σ_{j<l} f_j(x), with its rate.
    for index, (copy, level) in enumerate(zip(copies, model.levels)):
        copy.update(x, target - sum(values[:index]), rates[index])
        np.testing.assert_array_equal(level.weights, copy.weights)


def test_per_run_rates_and_outputs():
    model = MultiresolutionCMAC(stack(2), num_runs=2, num_outputs=3)
    x = np.array([[0.2], [0.7]])
    model.update(x, np.array([1.0, 1.0]), np.array([[0.5, 0.5], [0.0, 0.0]]),
                 output=np.array([2, 0]))
    values = model.predict(x)
    assert values[0, 2] > 0 and np.all(values[0, :2] == 0) and np.all(values[1] == 0)


def test_n_samples_per_call_equal_n_successive_calls():
    config = stack(3, hash_per_run=True, num_storage=8)  # hashed: samples share elements
    at_once, successive = (MultiresolutionCMAC(config, num_runs=2, num_outputs=2)
                           for _ in range(2))
    rng = np.random.default_rng(4)
    x = rng.random((2, 30, 1))
    target = rng.normal(size=(2, 30))
    output = rng.integers(0, 2, size=(2, 30))
    rates = np.array([[0.5, 0.25, 0.125], [0.3, 0.0, 0.2]])
    errors = at_once.update(x, target, rates, output=output)
    for n in range(30):
        error = successive.update(x[:, n], target[:, n], rates, output=output[:, n])
        np.testing.assert_array_equal(errors[:, n], error)
    for a, b in zip(at_once.levels, successive.levels):
        np.testing.assert_array_equal(a.weights, b.weights)


def test_staged_schedule():
    schedule = Staged(steps_per_level=10, initial_learning_rate=0.4)
    np.testing.assert_allclose(schedule.rates(0, 3), [0.4, 0, 0])
    np.testing.assert_allclose(schedule.rates(5, 3), [0.2, 0, 0])
    np.testing.assert_allclose(schedule.rates(9, 3), [0.04, 0, 0])
    np.testing.assert_allclose(schedule.rates(10, 3), [0, 0.4, 0])
    np.testing.assert_allclose(schedule.rates(29, 3), [0, 0, 0.04])
    np.testing.assert_array_equal(schedule.rates(30, 3), 0)
    np.testing.assert_array_equal(schedule.rates(10**6, 3), 0)


def test_parallel_schedule():
    schedule = Parallel(initial_learning_rate=0.4, ratio=0.5)
    np.testing.assert_allclose(schedule.rates(0, 3), [0.4, 0.2, 0.1])
    np.testing.assert_array_equal(schedule.rates(12345, 3), schedule.rates(0, 3))


@pytest.mark.parametrize("make, error", [
    (lambda: Staged(steps_per_level=0), ValueError),
    (lambda: Staged(steps_per_level=2.5), TypeError),
    (lambda: Staged(initial_learning_rate=0.0), ValueError),
    (lambda: Staged(initial_learning_rate=1.5), ValueError),
    (lambda: Staged(initial_learning_rate=True), TypeError),
    (lambda: Parallel(ratio=0.0), ValueError),
    (lambda: Parallel(ratio=1.0), ValueError),  # finer levels must learn slower
    (lambda: Parallel(ratio=2.0), ValueError),
    (lambda: Parallel(ratio=True), TypeError),
    (lambda: Parallel(initial_learning_rate=-1.0), ValueError),
    (lambda: Parallel(initial_learning_rate="0.5"), TypeError),
])
def test_schedules_reject_bad_settings(make, error):
    with pytest.raises(error):
        make()


@pytest.mark.parametrize("schedule", [Staged(10), Parallel()])
@pytest.mark.parametrize("step, num_levels, error", [
    (-1, 3, ValueError), (1.5, 3, TypeError), (True, 3, TypeError),
    (0, 0, ValueError), (0, 2.0, TypeError),
])
def test_schedules_reject_bad_steps(schedule, step, num_levels, error):
    with pytest.raises(error):
        schedule.rates(step, num_levels)


def test_update_rejects_bad_rates_and_changes_nothing():
    model = MultiresolutionCMAC(stack(2), num_runs=2)
    x, target = np.array([[0.2], [0.7]]), np.ones(2)
    for rates in (np.ones(3), np.array([0.1, -0.1]), np.array([0.1, np.nan]), np.ones((3, 2))):
        with pytest.raises(ValueError):
            model.update(x, target, rates)
    with pytest.raises(ValueError):
        model.update(np.array([[np.nan], [0.1]]), target, np.ones(2))
    assert all(np.all(level.weights == 0) for level in model.levels)


def _drift_errors(schedule, steps=16_000, runs=3):
    """RMSE against the current target of y = sin(2π(x − t/100000)) at the end."""
    model = MultiresolutionCMAC(stack(), num_runs=runs)
    grid = np.repeat(np.linspace(0, 1, 101)[None, :, None], runs, axis=0)
    rng = np.random.default_rng(2)
    rmse = {}
    for t in range(steps):
        x = rng.random((runs, 1))
        model.update(x, np.sin(2 * np.pi * (x[:, 0] - t / 100_000)), schedule.rates(t, 4))
        if t + 1 in (6000, steps):
            now = np.sin(2 * np.pi * (grid[..., 0] - t / 100_000))
            rmse[t + 1] = np.sqrt(np.mean((model.predict(grid) - now) ** 2, axis=1))
    return rmse


def test_parallel_keeps_adapting_to_a_drifting_target_and_staged_does_not():
    staged = _drift_errors(Staged(steps_per_level=1500, initial_learning_rate=0.5))
    parallel = _drift_errors(Parallel(initial_learning_rate=0.2, ratio=0.5))
    # When its stages end (6000 steps) the staged stack fits the target well...
    assert np.all(staged[6000] < 0.1)
    # ...then it is frozen while the target moves on; the parallel one follows.
    assert np.all(staged[16_000] > 0.3)
    assert np.all(parallel[16_000] < 0.15)
    assert np.all(parallel[16_000] < staged[16_000] / 3)


def test_save_and_load_round_trip(tmp_path):
    model = MultiresolutionCMAC(stack(3, hash_per_run=True), num_runs=2, num_outputs=2)
    rng = np.random.default_rng(3)
    for _ in range(100):
        model.update(rng.random((2, 1)), rng.normal(size=2), np.array([0.3, 0.2, 0.1]),
                     output=rng.integers(0, 2, 2))
    model.save(tmp_path / "stack")
    loaded = MultiresolutionCMAC.load(tmp_path / "stack")
    assert loaded.config == model.config
    x = rng.random((2, 30, 1))
    np.testing.assert_array_equal(loaded.predict(x), model.predict(x))
    with pytest.raises(ValueError, match="MultiresolutionCMAC"):
        CMAC.load(tmp_path / "stack")


@pytest.mark.parametrize("arrays, match", [
    (lambda w: {"level_0": w[0]}, "level_1"),
    (lambda w: {"level_0": w[0], "level_1": w[0][:, :, :3]}, "level_1"),
    (lambda w: {"level_0": w[0], "level_1": w[1] * 1j}, "complex"),
    (lambda w: {"level_0": w[0], "level_1": np.full(w[1].shape, np.inf)}, "finite"),
])
def test_load_refuses_files_that_do_not_fit(tmp_path, arrays, match):
    model = MultiresolutionCMAC(stack(2), num_runs=2, num_outputs=2)
    weights = [level.weights for level in model.levels]
    save_bundle(tmp_path / "stack", model.to_dict(), arrays(weights))
    with pytest.raises(ValueError, match=match) as error:
        MultiresolutionCMAC.load(tmp_path / "stack")
    assert str(tmp_path / "stack.json") in str(error.value)


def test_names_with_dots_keep_them(tmp_path):
    models = {}
    for name, target in (("stack_beta0.1", 1.0), ("stack_beta0.2", 2.0)):
        models[name] = MultiresolutionCMAC(stack(2), num_runs=1)
        models[name].update(np.array([[0.3]]), np.array([target]), np.ones(2) / 2)
        json_path, npz_path = models[name].save(tmp_path / name)
        assert json_path.name == f"{name}.json" and npz_path.name.startswith(f"{name}.")
    x = np.linspace(0, 1, 11).reshape(1, -1, 1)
    for name, model in models.items():
        np.testing.assert_array_equal(MultiresolutionCMAC.load(tmp_path / name).predict(x),
                                      model.predict(x))


@pytest.mark.parametrize("target, rates", [
    (1.7e308, [1.0, 1.0, 1.0]), (-1e308, [0.5, 0.5, 0.5]),
    (4e307, [1.0, 1e3, 0.1]),        # the first level fits; a finer one overflows
    (4e307, [0.0, 0.0, 1e6]),
])
def test_update_that_overflows_at_any_level_changes_no_level(target, rates):
    model = MultiresolutionCMAC(stack(3), num_runs=2)
    rng = np.random.default_rng(2)
    for _ in range(20):
        model.update(rng.random((2, 1)), rng.normal(size=2), np.array([0.3, 0.2, 0.1]))
    before = [level.weights.copy() for level in model.levels]
    with pytest.raises(ValueError, match="nothing was changed"):
        model.update(rng.random((2, 5, 1)), np.full((2, 5), target), np.array(rates))
    for level, weights in zip(model.levels, before):
        np.testing.assert_array_equal(level.weights, weights)
