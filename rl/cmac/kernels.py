"""The CMAC's compiled loops (numba) and the address table they read; `rl.cmac.core` explains both.

`address_table` tabulates steps 1 and 3 of `rl.cmac.core` once per CMAC: per partition t,
the hash term a_{t,i}·c_{t,i}(q) for every quantized level q of every dimension i, beside
the constants that scale x to its levels and map h_t onto the M storage elements. That
`AddressTable` goes whole into every kernel beside the flat weights; a step's arrays come
grouped too (`Samples` for the LMS step, `Transition` for the Q-learning step).

A kernel takes each of these named tuples as it is or as a plain tuple of its fields in
order (`tuple(table)`), which is how `rl.cmac.CMAC` passes them: numba's dispatcher types a
plain tuple in compiled code at each call but a named one through Python, an overhead
every call would pay. Either way the kernel unpacks it by position at its top, outside
its loops, since reading a tuple's array inside a loop would count a reference to it at
every read.

Inside, `_locate` picks x's column in each dimension and `_element` sums the picked terms
into h_t and maps it onto an element. The kernels loop over runs and inputs with those
two: addresses, predictions, the LMS step (with the undo it needs) and the fused
Q-learning step. Each kernel that implements a rule names the pure function it agrees
with; tests/rl/cmac/test_cmac_kernels.py pins the two equal.
"""

from typing import NamedTuple

import numba
import numpy as np

_COLLISION_FREE, _SHIFT, _FASTRANGE = 0, 1, 2


class AddressTable(NamedTuple):
    """What addressing an input needs: steps 1 and 3 of `rl.cmac.core`, tabulated, and where
    each run's and output's storage lies in the flat weights.

    Fields:
      lower, upper: the box's corners, float64 (d,) each.
      scale, top: step 1's constants, float64 (d,) each: P·u_i = (x_i − lower_i)·scale_i,
        clipped to [0, top_i], top_i = P·resolution_i (`CMACConfig.quantization`).
      table: T, uint64 (P, columns): column columns[i, r, k] + q holds, for each
        partition t, the term a_{t,i}·c_{t,i}(q) of hash set r's and output k's hash.
      columns: int64 (d, H, K), H hash sets (one, or one per run with `hash_per_run`).
      mode, shift, storage: how h_t maps onto the M = storage elements (`_element`).
      base: int64 (B, K): where run b's output k's M elements start in the flat weights,
        float64 (B·K·M,), that the kernels take beside the table.
    """

    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray
    top: np.ndarray
    table: np.ndarray
    columns: np.ndarray
    mode: int
    shift: np.uint64
    storage: np.uint64
    base: np.ndarray


class Samples(NamedTuple):
    """N LMS samples of each of B runs (`lms_kernel`).

    Fields:
      x: inputs (B·N, d), float64, run by run; output: the output each updates, int64 (B·N,);
      target: float64 (B·N,); rate: β of each run, float64 (B,).
    """

    x: np.ndarray
    output: np.ndarray
    target: np.ndarray
    rate: np.ndarray


class Transition(NamedTuple):
    """One transition of each of B runs (`td_kernel`).

    Fields:
      x, x_next: x_t and x_{t+1}, float64 (B, d); output: k, the action taken, int64 (B,);
      reward: r, (B,); discount: γ·discount_t, (B,); rate: β, (B,);
      active: the runs that step, bool (B,).
    """

    x: np.ndarray
    output: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    x_next: np.ndarray
    rate: np.ndarray
    active: np.ndarray


def _mapping(config):
    """How `_element` maps h_t onto the M elements: (mode, shift).

    Collision-free, h_t is the element; for M = 2^m (m ≤ 32) it is h_t's top m
    bits, h_t >> (64 − m); otherwise ⌊(h_t >> 32)·M / 2^32⌋, shifting by 32.
    """
    m = config.num_storage.bit_length() - 1
    if config.collision_free:
        mode = _COLLISION_FREE
    elif config.num_storage == 1 << m and 1 <= m <= 32:
        mode = _SHIFT
    else:
        mode = _FASTRANGE
    return mode, np.uint64(64 - m if mode == _SHIFT else 32)


def _coordinates(config, dim):
    """c_{t,i}(q) for every quantized level q of dimension `dim`: int64 (P, Q_i)."""
    levels = np.arange(config.num_partitions * config.resolution[dim] + 1)
    return (levels + config.partition_offsets()[:, dim, None]) // config.num_partitions


def _terms(config, keys, k):
    """The table T (P, columns), uint64, and its column offsets (d, H, K), int64.

    From keys a (H, K, P, d+1), dimension i's columns hold a_{t,i}·c_{t,i}(q) (dimension
    0's also a_{t,0}), so summing the d columns that x's levels pick gives h_t(c).
    Collision-free, the terms number the regions instead, shared by all runs and
    outputs, and `keys` is None.
    """
    coordinates = [_coordinates(config, i) for i in range(config.num_dims)]  # (P, Q_i)
    widths = [c.shape[1] for c in coordinates]
    if config.collision_free:
        sizes = [r + 1 for r in config.resolution]
        strides = np.cumprod([1] + sizes[:0:-1])[::-1]
        terms = [c * stride for c, stride in zip(coordinates, strides)]
        terms[0] = terms[0] + (np.arange(config.num_partitions) * int(np.prod(sizes)))[:, None]
        table = np.concatenate(terms, axis=1).astype(np.uint64)
        starts = np.cumsum([0] + widths[:-1])
        return table, np.broadcast_to(starts[:, None, None], (config.num_dims, 1, k)).copy()
    hashes = keys.shape[0]
    blocks = []
    for i, c in enumerate(coordinates):
        term = keys[..., i + 1, None] * c.astype(np.uint64)  # (H, K, P, Q_i)
        if i == 0:
            term += keys[..., 0, None]
        blocks.append(term.transpose(2, 0, 1, 3).reshape(config.num_partitions, -1))
    table = np.ascontiguousarray(np.concatenate(blocks, axis=1))
    starts = np.cumsum([0] + [hashes * k * w for w in widths[:-1]])
    columns = (starts[:, None, None]
               + np.arange(hashes * k).reshape(1, hashes, k) * np.asarray(widths)[:, None, None])
    return table, columns


def address_table(config, keys, num_runs: int, num_outputs: int) -> AddressTable:
    """The `AddressTable` of a CMAC of `config` (a `rl.cmac.CMACConfig`) with `num_runs`
    runs and `num_outputs` outputs per run (1 without outputs), from its hash keys a
    (H, K, P, d+1), uint64 (`rl.cmac.hash_keys` of each hash set and output); None when
    collision-free. Its arrays are read-only."""
    table, columns = _terms(config, keys, num_outputs)
    lower, scale, top = config.quantization()
    base = ((np.arange(num_runs)[:, None] * num_outputs + np.arange(num_outputs))
            * config.num_storage)
    arrays = (lower, np.asarray(config.upper), scale, top, table, columns, base)
    for array in arrays:
        array.flags.writeable = False
    return AddressTable(*arrays[:6], *_mapping(config), np.uint64(config.num_storage), base)


@numba.njit(cache=True, inline="always")
def _locate(x, lower, scale, top, columns, r, k, column):
    """Fills column[i] with the table column of x's level q_i = ⌊P·u_i⌋ (clipped)."""
    for i in range(x.shape[0]):
        u = min(max((x[i] - lower[i]) * scale[i], 0.0), top[i])
        column[i] = columns[i, r, k] + np.int64(u)  # truncation is the floor: u >= 0


@numba.njit(cache=True, inline="always")
def _element(table, column, t, mode, shift, storage):
    """Partition t's element: h_t = Σ_i T[t, column_i], then ⌊(h_t >> 32)·M / 2^32⌋.

    For M = 2^m that is h_t >> (64 − m); collision-free, h_t is the region's number.
    """
    h = table[t, column[0]]
    for i in range(1, column.shape[0]):
        h += table[t, column[i]]
    if mode == _SHIFT:
        h >>= shift
    elif mode == _FASTRANGE:
        h = ((h >> shift) * storage) >> shift
    return np.int64(h)


@numba.njit(cache=True, inline="always")
def _average(weights, start, table, column, mode, shift, storage):
    """The average of the P elements from `start` that `column` addresses, summed in
    partition order: CMAC_k(x) = Σ_t w[φ_t(x)] · (1/P)."""
    total = 0.0
    for t in range(table.shape[0]):
        total += weights[start + _element(table, column, t, mode, shift, storage)]
    return total * (1.0 / table.shape[0])


@numba.njit(cache=True)
def address_kernel(addresses, x, runs, out):
    """out[n, k, t]: the element partition t of output k addresses for x[n] of run runs[n],
    `rl.cmac.core`'s steps 1 to 3 (scale and quantize, offset, hash) through the table."""
    lower, _, scale, top, table, columns, mode, shift, storage, _ = addresses
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            for t in range(out.shape[2]):
                out[n, k, t] = _element(table, column, t, mode, shift, storage)


@numba.njit(cache=True)
def predict_kernel(addresses, weights, x, runs, out):
    """out[n, k]: the average of the P elements output k of run runs[n] addresses for x[n]:
    the weights at `address_kernel`'s elements summed in partition order, times 1/P."""
    lower, _, scale, top, table, columns, mode, shift, storage, base = addresses
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        r = runs[n] if per_run else 0
        for k in range(out.shape[1]):
            _locate(x[n], lower, scale, top, columns, r, k, column)
            out[n, k] = _average(weights, base[runs[n], k], table, column, mode, shift, storage)


@numba.njit(cache=True)
def lms_kernel(addresses, weights, samples, error, saved, limit):
    """`CMAC.update` on N samples of each of B runs, run by run: per run b, sample after
    sample, ε = target − prediction, then each addressed element += β_b ε.

    The rule is `rl.cmac.lms.sparse_lms` on the sample's addresses, with ε from
    `predict_kernel`'s prediction: the elements move one partition after another, their
    values before sample n saved at saved[n·P:(n+1)·P]. If ε or a moved element
    leaves [−limit, limit], every sample so far is undone and the kernel returns the
    sample's index; otherwise −1.
    """
    lower, _, scale, top, table, columns, mode, shift, storage, base = addresses
    x, output, target, rate = samples
    num_samples = x.shape[0] // rate.shape[0]
    num_partitions = table.shape[0]
    column = np.empty(x.shape[1], np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    for n in range(x.shape[0]):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            value = weights[element[t]]
            saved[n * num_partitions + t] = value
            total += value
        e = target[n] - total * inverse
        error[n] = e
        step = rate[b] * e
        for t in range(num_partitions):
            weights[element[t]] += step
        bad = not np.isfinite(e)
        for t in range(num_partitions):
            bad |= not abs(weights[element[t]]) <= limit
        if bad:
            restore_kernel(addresses, weights, samples, saved, n + 1)
            return n
    return -1


@numba.njit(cache=True)
def restore_kernel(addresses, weights, samples, saved, count):
    """Undoes samples count − 1, …, 0 of `lms_kernel`, last first, from `saved`."""
    lower, _, scale, top, table, columns, mode, shift, storage, base = addresses
    x, output, _, rate = samples
    num_samples = x.shape[0] // rate.shape[0]
    num_partitions = table.shape[0]
    column = np.empty(x.shape[1], np.int64)
    per_run = columns.shape[1] > 1
    for n in range(count - 1, -1, -1):
        b = n // num_samples
        k = output[n]
        _locate(x[n], lower, scale, top, columns, b if per_run else 0, k, column)
        start = base[b, k]
        for t in range(num_partitions - 1, -1, -1):
            weights[start + _element(table, column, t, mode, shift, storage)] = \
                saved[n * num_partitions + t]


@numba.njit(cache=True)
def td_kernel(addresses, weights, step, traces, decay, error, q_next, clipped):
    """`CMAC.td_update` on a `Transition` `step`: per active run, q' at x', δ, the step on
    output k at x, q' again.

    The rules are `rl.svic.rules.svic_td_error` for δ = r + discount·max_i q'_i − CMAC_k(x)
    (each value `predict_kernel`'s); without traces (`traces` empty) `rl.cmac.lms.sparse_lms`
    of β δ on φ_k(x); with them `rl.svic.rules.trace_step`'s accumulating traces (e ← decay·e,
    e_k[φ_k(x)] += 1, decay (B,)) and w += β δ e over the run's storage.
    """
    lower, upper, scale, top, table, columns, mode, shift, storage, base = addresses
    x, output, reward, discount, x_next, rate, active = step
    num_dims = x.shape[1]
    num_outputs = q_next.shape[1]
    num_partitions = table.shape[0]
    column = np.empty(num_dims, np.int64)
    element = np.empty(num_partitions, np.int64)
    inverse = 1.0 / num_partitions
    per_run = columns.shape[1] > 1
    span = weights.shape[0] // x.shape[0]  # K·M elements per run
    for b in range(x.shape[0]):
        if not active[b]:
            continue
        r = b if per_run else 0
        outside = False
        for i in range(num_dims):
            if x_next[b, i] < lower[i] or x_next[b, i] > upper[i]:
                outside = True
        clipped[b] = outside
        best = -np.inf
        for k in range(num_outputs):
            _locate(x_next[b], lower, scale, top, columns, r, k, column)
            v = _average(weights, base[b, k], table, column, mode, shift, storage)
            if v > best:
                best = v
        k = output[b]
        _locate(x[b], lower, scale, top, columns, r, k, column)
        start = base[b, k]
        total = 0.0
        for t in range(num_partitions):
            element[t] = start + _element(table, column, t, mode, shift, storage)
            total += weights[element[t]]
        delta = reward[b] + discount[b] * best - total * inverse
        error[b] = delta
        change = rate[b] * delta
        if traces.shape[0] > 0:
            first = b * span
            for m in range(first, first + span):
                traces[m] *= decay[b]
            for t in range(num_partitions):
                traces[element[t]] += 1.0
            for m in range(first, first + span):
                weights[m] += change * traces[m]
        else:
            for t in range(num_partitions):
                weights[element[t]] += change
        for k in range(num_outputs):
            _locate(x_next[b], lower, scale, top, columns, r, k, column)
            q_next[b, k] = _average(weights, base[b, k], table, column, mode, shift, storage)
