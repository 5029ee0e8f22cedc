"""The compiled kernels (`rl.cmac.kernels`): the fused Q-learning step, and each kernel
pinned to the pure rule it implements on seeded random inputs."""

import numpy as np
import pytest

from cmac_helpers import TD_CONFIG, td_batch, td_trained
from rl.cmac import CMAC, CMACConfig, hash_keys
from rl.cmac.kernels import address_kernel, predict_kernel
from rl.cmac.lms import sparse_lms
from rl.svic.rules import svic_td_error, trace_step

BOX = dict(lower=(-1.0, 0.0, 2.0), upper=(1.0, 5.0, 3.0), resolution=(4, 6, 3))
# Every way h_t maps onto the elements, shared and per-run hashes, both offsets, and
# storage small enough that one input's partitions share elements.
LAYOUTS = {
    "shift": CMACConfig(**BOX, num_storage=64),
    "fastrange": CMACConfig(**BOX, num_storage=37, hash_seed=5),
    "per run, uniform, crowded": CMACConfig(**BOX, num_storage=8, hash_per_run=True,
                                            offsets="uniform"),
    "collision-free": CMACConfig(**BOX, num_partitions=4, num_storage=4 * 5 * 7 * 4),
    "1-D, one element": CMACConfig((0.0,), (1.0,), 4, num_partitions=8, num_storage=1),
}


def inputs(config, shape, rng, margin=0.3):
    """Uniform inputs over the box widened by `margin` of its span: some clip."""
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    span = upper - lower
    return rng.uniform(lower - margin * span, upper + margin * span, shape + (config.num_dims,))


def documented_addresses(config, x, num_outputs):
    """φ_k(x) by `rl.cmac.core`'s steps 1 to 3 in numpy, without the address table:
    int64 (B, ..., K, P) for inputs x (B, ..., d)."""
    p, k = config.num_partitions, num_outputs or 1
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    top = p * np.asarray(config.resolution, dtype=float)
    q = np.floor(np.clip((x - lower) * (top / (upper - lower)), 0, top)).astype(np.int64)
    c = (q[..., None, :] + config.partition_offsets()) // p  # (B, ..., P, d)
    if config.collision_free:
        sizes = [r + 1 for r in config.resolution]
        regions = np.ravel_multi_index(tuple(np.moveaxis(c, -1, 0)), sizes)
        elements = np.arange(p) * int(np.prod(sizes)) + regions
        return np.repeat(elements[..., None, :], k, axis=-2)
    out = np.empty(x.shape[:-1] + (k, p), dtype=np.int64)
    m = config.num_storage.bit_length() - 1
    for run in range(x.shape[0]):
        for j in range(k):
            keys = hash_keys(config, run if config.hash_per_run else 0, j)  # (P, d+1)
            h = keys[:, 0] + (keys[:, 1:] * c[run].astype(np.uint64)).sum(axis=-1,
                                                                         dtype=np.uint64)
            if config.num_storage == 1 << m and 1 <= m <= 32:
                h = h >> np.uint64(64 - m)
            else:
                h = ((h >> np.uint64(32)) * np.uint64(config.num_storage)) >> np.uint64(32)
            out[run, ..., j, :] = h.astype(np.int64)
    return out


def summed(weights, addresses):
    """Σ_t w[φ_t(x)] · (1/P), summed over the partitions in order: (B, ..., K) from
    weights (B, K, M) and addresses (B, ..., K, P)."""
    runs = np.arange(weights.shape[0]).reshape((-1,) + (1,) * (addresses.ndim - 1))
    outputs = np.arange(weights.shape[1])[:, None]
    picked = weights[runs, outputs, addresses]
    total = 0.0
    for t in range(addresses.shape[-1]):
        total = total + picked[..., t]
    return total * (1.0 / addresses.shape[-1])


@pytest.mark.parametrize("outputs", [None, 3])
@pytest.mark.parametrize("layout", LAYOUTS)
def test_address_kernel_is_the_documented_addressing(layout, outputs):
    config, rng = LAYOUTS[layout], np.random.default_rng(31)
    cmac = CMAC(config, num_runs=4, num_outputs=outputs)
    for shape in [(4,), (4, 25), (4, 3, 5)]:
        x = inputs(config, shape, rng)
        expected = documented_addresses(config, x, outputs)
        addresses = cmac.addresses(x)
        np.testing.assert_array_equal(addresses, expected if outputs else expected[..., 0, :])


def test_kernels_take_the_address_table_named_or_plain():
    config = LAYOUTS["per run, uniform, crowded"]
    cmac = CMAC(config, num_runs=3, num_outputs=2)
    cmac.weights = np.random.default_rng(2).normal(size=cmac.weights.shape)
    rows = inputs(config, (6,), np.random.default_rng(3))
    runs = np.array([0, 1, 2, 2, 1, 0])
    named, plain = (np.empty((6, 2, config.num_partitions), dtype=np.int64) for _ in range(2))
    address_kernel(cmac.address_table, rows, runs, named)
    address_kernel(tuple(cmac.address_table), rows, runs, plain)
    np.testing.assert_array_equal(named, plain)
    values = np.empty((6, 2))
    predict_kernel(cmac.address_table, cmac.weights.reshape(-1), rows, runs, values)
    np.testing.assert_array_equal(values, summed(cmac.weights[runs], named[:, None])[:, 0])


@pytest.mark.parametrize("outputs", [None, 3])
@pytest.mark.parametrize("layout", LAYOUTS)
def test_predict_kernel_is_the_sum_of_the_addressed_weights(layout, outputs):
    config, rng = LAYOUTS[layout], np.random.default_rng(32)
    cmac = CMAC(config, num_runs=5, num_outputs=outputs)
    cmac.weights = rng.normal(size=cmac.weights.shape)
    weights = cmac.weights if outputs else cmac.weights[:, None]
    for shape in [(5,), (5, 40), (5, 2, 7)]:
        x = inputs(config, shape, rng)
        addresses = documented_addresses(config, x, outputs)
        expected = summed(weights, addresses)
        expected = expected if outputs else expected[..., 0]
        np.testing.assert_array_equal(cmac.predict(x), expected)
        mean = weights[np.arange(5).reshape((-1,) + (1,) * (addresses.ndim - 1)),
                       np.arange(weights.shape[1])[:, None], addresses].mean(axis=-1)
        np.testing.assert_allclose(cmac.predict(x), mean if outputs else mean[..., 0],
                                   rtol=1e-14, atol=1e-15)
        runs = [4, 1]
        np.testing.assert_array_equal(cmac.predict(x[runs], runs=runs), expected[runs])


@pytest.mark.parametrize("outputs", [None, 3])
@pytest.mark.parametrize("layout", LAYOUTS)
def test_lms_kernel_is_sparse_lms_sample_after_sample(layout, outputs):
    config, rng = LAYOUTS[layout], np.random.default_rng(33)
    num_runs, k = 4, outputs or 1
    cmac = CMAC(config, num_runs=num_runs, num_outputs=outputs)
    cmac.weights = rng.normal(size=cmac.weights.shape)
    reference = cmac.weights.reshape(num_runs * k, -1).copy()
    beta = np.array([0.3, 1.0, 0.0, 0.05])
    for shape in [(num_runs,), (num_runs, 9), (num_runs, 1)]:
        x = inputs(config, shape, rng)
        x[:, ::3] = x[:, :1]  # repeated inputs: later samples see the earlier steps
        target = rng.normal(size=shape)
        output = rng.integers(0, outputs, shape) if outputs else None
        addresses = documented_addresses(config, x, outputs)
        errors = cmac.update(x, target, beta, output=output)
        expected = np.empty(shape)
        for b in range(num_runs):
            for n in np.ndindex(shape[1:]):
                j = 0 if output is None else output[(b,) + n]
                elements, row = addresses[(b,) + n + (j,)], b * k + j
                error = target[(b,) + n] - summed(reference[row][None, None],
                                                   elements[None, None])[0, 0]
                expected[(b,) + n] = error
                reference = sparse_lms(reference, elements[None], np.array([error]), beta[b],
                                       rows=np.array([row]))
        np.testing.assert_array_equal(errors, expected)
        np.testing.assert_array_equal(cmac.weights.reshape(num_runs * k, -1), reference)


@pytest.mark.parametrize("traced", [False, True])
@pytest.mark.parametrize("layout", LAYOUTS)
def test_td_kernel_is_the_q_learning_rule(layout, traced):
    """`td_update` against `svic_td_error`, then `sparse_lms` of β δ on φ_k(x), or
    `trace_step`'s accumulating traces and w += β δ e, and q' again."""
    config, rng = LAYOUTS[layout], np.random.default_rng(34)
    num_runs, outputs = 6, 3
    cmac = CMAC(config, num_runs=num_runs, num_outputs=outputs)
    cmac.weights = rng.normal(size=cmac.weights.shape)
    weights = cmac.weights.copy()
    traces = np.zeros(weights.shape) if traced else None
    reference_traces = np.zeros(weights.shape)
    lower, upper = np.asarray(config.lower), np.asarray(config.upper)
    beta = rng.uniform(0, 1, num_runs)
    x = inputs(config, (num_runs,), rng)
    for step in range(12):
        x_next = inputs(config, (num_runs,), rng)
        k, reward = rng.integers(0, outputs, num_runs), rng.normal(size=num_runs)
        discount = rng.uniform(0.5, 1.0, num_runs) * (rng.random(num_runs) > 0.2)
        active = rng.random(num_runs) > 0.25
        decay = rng.uniform(0, 0.95, num_runs) * (rng.random(num_runs) > 0.2)
        at_x = documented_addresses(config, x, outputs)
        at_next = documented_addresses(config, x_next, outputs)
        delta = svic_td_error(summed(weights, at_x)[np.arange(num_runs), k], reward, discount,
                              summed(weights, at_next))
        runs = np.flatnonzero(active)
        if traced:
            stepped = reference_traces[runs]
            trace_step(stepped, decay[runs], at_x[runs], k[runs])
            reference_traces[runs] = stepped
            weights[runs] += (beta[runs] * delta[runs])[:, None, None] * stepped
        else:
            for b in runs:
                weights[b, k[b]] = sparse_lms(weights[b, k[b]][None], at_x[b, k[b]][None],
                                              delta[b:b + 1], beta[b])[0]
        error, q_next, clipped = cmac.td_update(
            x, k, reward, discount, x_next, beta, active=active, traces=traces,
            trace_decay=decay if traced else None)
        np.testing.assert_array_equal(error, np.where(active, delta, 0.0))
        np.testing.assert_array_equal(cmac.weights, weights)
        np.testing.assert_array_equal(q_next, np.where(active[:, None], summed(weights, at_next),
                                                       0.0))
        np.testing.assert_array_equal(
            clipped, active & ((x_next < lower) | (x_next > upper)).any(axis=1))
        if traced:
            np.testing.assert_array_equal(traces, reference_traces)
        x = x_next


def test_fused_step_equals_predict_update_predict_bit_for_bit():
    fused, plain = td_trained(), td_trained()
    for seed in range(20):
        x, k, r, discount, x_next = td_batch(seed)
        error, q_next, clipped = fused.td_update(x, k, r, discount, x_next, 0.1)
        target = r + discount * plain.predict(x_next).max(axis=1)
        expected = plain.update(x, target, 0.1, output=k)
        np.testing.assert_array_equal(error, expected)
        np.testing.assert_array_equal(q_next, plain.predict(x_next))
        np.testing.assert_array_equal(fused.weights, plain.weights)
        np.testing.assert_array_equal(
            clipped, (np.abs(x_next) > np.array([0.2, 2.0, 3.0])).any(axis=1))


def test_inactive_runs_are_left_alone():
    q = td_trained()
    before = q.weights.copy()
    x, k, r, discount, x_next = td_batch(0)
    active = np.array([True, False, True, False, False, True])
    error, q_next, _ = q.td_update(x, k, r, discount, x_next, 0.5, active=active)
    np.testing.assert_array_equal(q.weights[~active], before[~active])
    assert (q.weights[active] != before[active]).any()
    assert (error[~active] == 0).all() and (q_next[~active] == 0).all()


def test_traces_without_decay_are_the_one_step_rule():
    with_traces, plain = td_trained(), td_trained()
    traces = np.zeros(with_traces.weights.shape)
    for seed in range(10):
        x, k, r, discount, x_next = td_batch(seed)
        one, _, _ = with_traces.td_update(x, k, r, discount, x_next, 0.1, traces=traces,
                                          trace_decay=np.zeros(6))
        two, _, _ = plain.td_update(x, k, r, discount, x_next, 0.1)
        np.testing.assert_allclose(one, two, rtol=0, atol=1e-12)
    np.testing.assert_allclose(with_traces.weights, plain.weights, rtol=0, atol=1e-12)


def test_traces_carry_credit_back_along_a_path():
    q = CMAC(TD_CONFIG, num_runs=1, num_outputs=3)
    traces = np.zeros(q.weights.shape)
    path = [np.array([[0.01 * i, 0.0, 0.0]]) for i in range(-15, 15, 3)]
    for i, (x, x_next) in enumerate(zip(path, path[1:])):
        last = i == len(path) - 2
        q.td_update(x, [0], [-1.0 if last else 0.0], [0.0 if last else 1.0], x_next, 0.5,
                    traces=traces, trace_decay=[0.9 if i else 0.0])
    # the failure at the end moved the value of the path's start
    assert q.predict(path[0])[0, 0] < 0
